"""Factoring characteristic quartics into modes: the lab manual's worked examples and the
classification rules (complex pairs apart from real roots first, never by magnitude order)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sortie.analysis.quartic import factor_lateral_quartic, factor_longitudinal_quartic, split_roots
from sortie.errors import AnalysisError

LONGITUDINAL = [1.0, 4.5898, 21.653584, 0.251526, 0.18792]  # manual, experiment 11
LATERAL = [1.0, 102.0, 202.0, 201.0, 100.0]  # manual, experiment 12: (s+100)(s+1)(s²+s+1)


def test_longitudinal_worked_example_matches_the_quoted_modes():
    modes = factor_longitudinal_quartic(LONGITUDINAL)
    # quoted to 3-4 significant figures: 1e-3 relative
    assert_allclose([modes.short_period.omega_n, modes.short_period.zeta], [4.648, 0.493], rtol=1e-3)
    assert_allclose([modes.phugoid.omega_n, modes.phugoid.zeta], [0.0933, 0.0525], rtol=1e-3)
    assert modes.short_period.oscillatory and modes.phugoid.oscillatory


def test_longitudinal_factors_multiply_back_to_the_quartic():
    modes = factor_longitudinal_quartic(LONGITUDINAL)
    product = np.polymul(modes.short_period.quadratic, modes.phugoid.quadratic)
    assert_allclose(product, LONGITUDINAL, rtol=1e-12, atol=1e-14)


def test_longitudinal_roots_equal_python_control_poles():
    import control

    modes = factor_longitudinal_quartic(LONGITUDINAL)
    poles = np.sort_complex(control.tf([1.0], LONGITUDINAL).poles())
    ours = np.sort_complex(np.array(modes.short_period.roots + modes.phugoid.roots))
    assert_allclose(ours, poles, rtol=1e-9)


def test_lateral_worked_example_is_exact():
    modes = factor_lateral_quartic(LATERAL)
    # the quartic factors exactly; 1e-9 leaves room only for rounding in np.roots
    assert_allclose(modes.dutch_roll.omega_n, 1.0, rtol=1e-9)
    assert_allclose(modes.dutch_roll.zeta, 0.5, rtol=1e-9)
    assert_allclose(modes.roll.root, -100.0, rtol=1e-9)
    assert_allclose(modes.spiral.root, -1.0, rtol=1e-9)
    assert_allclose([modes.roll.time_constant, modes.spiral.time_constant], [0.01, 1.0], rtol=1e-9)
    assert modes.roll.stable and modes.spiral.stable
    assert_allclose(modes.dutch_roll.period, 2 * math.pi / math.sqrt(0.75), rtol=1e-9)


def test_lateral_spiral_is_not_confused_with_dutch_roll_of_equal_magnitude():
    # |λ_spiral| = |λ_DR| = 1: a magnitude ordering would pair the spiral with a DR root
    modes = factor_lateral_quartic(LATERAL)
    assert modes.spiral.root == pytest.approx(-1.0)
    assert abs(modes.dutch_roll.roots[0].imag) == pytest.approx(math.sqrt(3) / 2)


def test_leading_coefficient_is_normalised():
    scaled = factor_lateral_quartic([3.0 * c for c in LATERAL])
    assert_allclose(scaled.dutch_roll.omega_n, 1.0, rtol=1e-9)
    assert_allclose(scaled.roll.root, -100.0, rtol=1e-9)


def test_divergent_spiral_reports_time_to_double():
    # (s + 4)(s - 0.05)(s² + 0.6 s + 4): spiral unstable
    coefficients = np.polymul(np.polymul([1, 4], [1, -0.05]), [1, 0.6, 4])
    modes = factor_lateral_quartic(coefficients)
    assert not modes.spiral.stable
    assert_allclose(modes.spiral.root, 0.05, rtol=1e-9)
    assert_allclose(modes.spiral.time_to_double, math.log(2) / 0.05, rtol=1e-9)
    assert modes.to_dict()["spiral"]["time_to_half"] is None


def test_short_period_split_into_two_real_roots_is_an_overdamped_mode():
    # (s + 2)(s + 5) short period, phugoid s² + 0.01 s + 0.01
    coefficients = np.polymul(np.polymul([1, 2], [1, 5]), [1, 0.01, 0.01])
    modes = factor_longitudinal_quartic(coefficients)
    assert not modes.short_period.oscillatory
    assert_allclose(modes.short_period.omega_n, math.sqrt(10.0), rtol=1e-9)
    assert_allclose(modes.short_period.zeta, 7.0 / (2 * math.sqrt(10.0)), rtol=1e-9)
    assert modes.short_period.zeta > 1
    assert_allclose([modes.phugoid.omega_n, modes.phugoid.zeta], [0.1, 0.05], rtol=1e-9)


def test_manual_case_2_moves_the_short_period_only():
    modes = factor_longitudinal_quartic([1.0, 8.2, 21.653584, 0.251526, 0.18792])
    assert modes.short_period.zeta > factor_longitudinal_quartic(LONGITUDINAL).short_period.zeta
    assert_allclose(modes.phugoid.omega_n, 0.0933, rtol=2e-3)


@pytest.mark.parametrize("coefficients, found", [
    pytest.param(LONGITUDINAL, "2 complex pair", id="longitudinal-quartic-as-lateral"),
    pytest.param(list(np.poly([-1, -2, -3, -4])), "4 real root", id="four-real-roots"),
])
def test_lateral_quartic_that_does_not_fit_is_refused(coefficients, found):
    with pytest.raises(AnalysisError, match=found):
        factor_lateral_quartic(coefficients)


def test_longitudinal_quartic_with_four_real_roots_is_refused():
    with pytest.raises(AnalysisError, match="4 real root"):
        factor_longitudinal_quartic(list(np.poly([-1, -2, -3, -4])))


@pytest.mark.parametrize("coefficients", [
    pytest.param([0, 1, 2, 3, 4], id="zero-leading"),
    pytest.param([1, 2, 3, 4], id="cubic"),
    pytest.param([1, 2, float("nan"), 3, 4], id="nan"),
])
def test_bad_coefficients_are_analysis_errors(coefficients):
    with pytest.raises(AnalysisError):
        factor_longitudinal_quartic(coefficients)


def test_double_real_root_is_not_taken_for_a_complex_pair():
    pairs, reals = split_roots(np.roots(np.poly([-2, -2, -0.5, -0.5])))
    assert pairs == [] and len(reals) == 4


def test_to_dict_is_json_serialisable():
    import json

    text = json.dumps(factor_longitudinal_quartic(LONGITUDINAL).to_dict(), allow_nan=False)
    assert '"short_period"' in text
