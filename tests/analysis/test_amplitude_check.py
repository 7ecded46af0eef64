"""The amplitude check's arithmetic (analysis/amplitude_check.py): the bias to first order from the
same manoeuvre at half amplitude, on a system whose bias is known, and what it refuses."""

from __future__ import annotations

from dataclasses import replace

import pytest

from sortie.analysis.amplitude_check import AMPLITUDE_BAR_FACTOR, apply_amplitude_check, check_amplitude
from sortie.analysis.identification import identify_modes
from sortie.analysis.linear_modes import Mode, ModeSet
from sortie.analysis.mode_comparison import compare_modes
from tests.analysis.test_structure_bound import SHORT_PERIOD, modulated_trace

AMPLITUDE = 0.04  # the synthetic short period is -5.5 % off its small-amplitude limit here (measured)


@pytest.fixture(scope="module")
def pair():
    """The modulated system (short-period frequency following the phugoid state) fitted at AMPLITUDE and half of it."""
    return identify_modes(modulated_trace(AMPLITUDE)), identify_modes(modulated_trace(AMPLITUDE / 2))


def test_the_bias_has_the_errors_sign_and_size_and_the_bar_covers_it(pair):
    full, half = pair
    row = check_amplitude(full, half).row("short period", "omega_n_rad_s")
    error = row.fitted - SHORT_PERIOD[0]
    single = full[0].mode("short period").omega_n_std_rad_s
    assert single < 0.2 * abs(error)  # the single-trace bar cannot see this bias (test_structure_bound)
    assert row.bias == pytest.approx(2 * (row.fitted - row.fitted_smaller))
    assert row.small_amplitude_value == pytest.approx(2 * row.fitted_smaller - row.fitted)
    # the error is the amplitude's (it shrinks nearly in proportion): b has its sign and most of its size
    assert row.bias < 0 and 0.6 * abs(error) <= abs(row.bias) <= 1.2 * abs(error), (row.bias, error)
    assert abs(error) <= row.bar_std <= 3 * abs(error)
    assert row.amplitude_std == pytest.approx(AMPLITUDE_BAR_FACTOR * abs(row.bias))
    # the small-amplitude value is much nearer the limit than the fit at the amplitude flown
    assert abs(row.small_amplitude_value - SHORT_PERIOD[0]) < 0.3 * abs(error)


def test_the_comparison_takes_the_checked_bar(pair):
    full, half = pair
    check = check_amplitude(full, half)
    omega_n, zeta = SHORT_PERIOD
    pole = complex(-zeta * omega_n, omega_n * (1 - zeta**2) ** 0.5)
    linear = ModeSet(modes=(Mode("short period", pole, (pole, pole.conjugate()), omega_n, zeta, None, None, None,
                                 {}, {}, ()),), state_groups={})
    comparison = apply_amplitude_check(compare_modes(list(full), linear), check)
    row = comparison.row("short period", "omega_n_rad_s")
    assert row.fitted_std == check.row("short period", "omega_n_rad_s").bar_std
    assert row.difference_in_std == pytest.approx(abs(row.fitted - SHORT_PERIOD[0]) / row.fitted_std)
    assert row.difference_in_std <= 1.0


def test_a_mode_flagged_or_not_excited_at_half_amplitude_gets_no_bias(pair):
    full, half = pair
    flagged = [replace(half[0], modes=tuple(replace(m, flags=("poorly fitted",)) if m.name == "short period" else m
                                            for m in half[0].modes))]
    row = check_amplitude(full, flagged).row("short period", "zeta")
    assert row.bias is None and row.bar_std is None and "flagged at the smaller amplitude" in row.note
    quiet = [replace(half[0], modes=tuple(replace(m, excited=False) for m in half[0].modes))]
    assert "not excited" in check_amplitude(full, quiet).row("phugoid", "omega_n_rad_s").note
    comparison = apply_amplitude_check(compare_modes(list(full), None), check_amplitude(full, quiet))
    assert comparison.row("phugoid", "zeta").fitted_std == full[0].mode("phugoid").zeta_std  # kept, and said so
    assert any("amplitude check: no bias" in note and "phugoid zeta (not excited" in note for note in comparison.notes)


def test_the_checked_bar_keeps_what_the_comparison_added(pair):
    """A row's comparison_std adds the fit's own error on the linear response (response_gap) and, against
    that fitted response, its bar: the check replaces only the single-trace part."""
    full, half = pair
    check = check_amplitude(full, half)
    compared = compare_modes(list(full), None)
    row = compared.row("short period", "omega_n_rad_s")
    gap, spread = 0.05, 0.03
    widened = replace(row, compared_with="linear response fitted", linear_response_fitted=SHORT_PERIOD[0],
                      response_gap=gap, comparison_std=(row.fitted_std**2 + gap**2 + spread**2) ** 0.5)
    checked = apply_amplitude_check(replace(compared, rows=(widened,)), check).rows[0]
    bar = check.row("short period", "omega_n_rad_s").bar_std
    assert checked.comparison_std == pytest.approx((bar**2 + gap**2 + spread**2) ** 0.5)
    assert checked.difference_in_std == pytest.approx(abs(row.fitted - SHORT_PERIOD[0]) / checked.comparison_std)
