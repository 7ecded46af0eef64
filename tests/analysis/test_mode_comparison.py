"""Fitted modes against the reference: the linear model's own fitted response decides what a row is compared with."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from sortie.analysis.identification import ModeEstimate, ModeFit
from sortie.analysis.mode_comparison import RESPONSE_TIME_CONSTANTS, compare_modes, response_ends_s
from sortie.analysis.mode_names import ModeName


def _estimate(time_constant_s, flags=()):
    roll = ModeFit(name=ModeName.ROLL, kind="real", eigenvalue_real=-1.0 / time_constant_s, eigenvalue_imag=0.0,
                   time_constant_s=time_constant_s, time_constant_std_s=0.01, flags=flags)
    return ModeEstimate(axis="lateral", modes=(roll,), inputs=("aileron",), outputs=("p",), window_s=(0.0, 10.0),
                        sample_rate_hz=60.0, residual_rms={}, fit_fraction={}, diagnostics=())


def test_a_mode_the_models_own_response_refuses_is_flagged():
    refused = _estimate(0.12, flags=("model structure: the dutch roll came out as a double real pole",))
    (row,) = compare_modes([_estimate(0.85)], None, [refused]).rows
    assert row.flags and "refuses the roll" in row.flags[0] and row.fitted_std is None


def test_where_the_response_does_not_show_the_eigenvalue_the_row_is_compared_with_the_response():
    class Linear:  # a ModeSet's by_name, enough for the comparison
        @staticmethod
        def by_name(name):
            return ModeFit(name=ModeName.ROLL, kind="real", eigenvalue_real=-1 / 0.5, eigenvalue_imag=0.0,
                           time_constant_s=0.5)

    (row,) = compare_modes([_estimate(0.80)], Linear, [_estimate(0.81)]).rows
    assert row.compared_with == "linear response fitted" and not row.flags
    assert abs(row.difference_percent - 100 * (0.80 - 0.81) / 0.81) < 1e-9
    # two estimates compared: each bar counts (0.01 each), and the fit's own miss on the linear
    # response (0.31 from the eigenvalue), as against the linearization
    assert abs(row.response_gap - 0.31) < 1e-12
    assert abs(row.difference_in_std - 0.01 / math.hypot(0.01, 0.01, 0.31)) < 1e-9
    (agrees,) = compare_modes([_estimate(0.80)], Linear, [_estimate(0.52)]).rows
    assert agrees.compared_with == "linearization" and agrees.linear_response_fitted == 0.52


def test_the_fits_own_error_on_the_linear_response_widens_the_bar():
    # the stock F-15's short period (seed 5): fitted 2.908 +- 0.039 against 3.030; the linear model's own
    # response, fitted as the trace was, gives 2.959: the fit misses by 0.071 on exact linear data
    class Linear:
        @staticmethod
        def by_name(name):
            return ModeFit(name=ModeName.ROLL, kind="real", eigenvalue_real=-1 / 0.5, eigenvalue_imag=0.0,
                           time_constant_s=0.5)

    (row,) = compare_modes([_estimate(0.52)], Linear, [_estimate(0.515)]).rows  # std 0.01, response gap 0.015
    assert row.compared_with == "linearization" and abs(row.response_gap - 0.015) < 1e-12
    assert abs(row.difference_in_std - 0.02 / math.hypot(0.01, 0.015)) < 1e-9  # 1.1, not 2.0
    (alone,) = compare_modes([_estimate(0.52)], Linear).rows  # no fitted response: the fit's bar alone
    assert alone.response_gap is None and abs(alone.difference_in_std - 2.0) < 1e-9


def test_a_mode_whose_response_is_over_before_the_flight_leaves_its_trim_is_compared_and_a_slower_one_not():
    # the input at 2 s; a 0.5-s roll is over by 2 + 4.2 x 0.5 = 4.1 s (99 % of what the fit learns of its rate),
    # a 50-s one not: with the flight without inputs leaving the trim at 30 s, only the first is compared
    fast, slow = (replace(_estimate(tau), input_start_s=2.0) for tau in (0.5, 50.0))
    assert response_ends_s(fast, fast.modes[0]) == pytest.approx(2.0 + RESPONSE_TIME_CONSTANTS * 0.5)
    (compared,) = compare_modes([fast], None, describes_flight=True, departs_at_s=30.0).rows
    (left,) = (comparison := compare_modes([slow], None, describes_flight=True, departs_at_s=30.0)).rows
    assert compared.reference_describes_flight is True and compared.left_the_trim is False
    assert left.reference_describes_flight is False and left.left_the_trim is True
    assert any(n.startswith("roll: the response lasts past 30 s") for n in comparison.notes)
    # a mode that does not decay lasts the record; with no departure, or no check at all, nothing is left
    growing = replace(slow, modes=(replace(slow.modes[0], eigenvalue_real=0.02),))
    assert response_ends_s(growing, growing.modes[0]) == math.inf
    assert compare_modes([slow], None, describes_flight=True).rows[0].left_the_trim is False
    assert compare_modes([slow], None, departs_at_s=30.0).rows[0].left_the_trim is None
