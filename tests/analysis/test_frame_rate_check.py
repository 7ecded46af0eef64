"""The frame-rate check's arithmetic (analysis/frame_rate_check.py): the bias to first order from the
same flight at twice the frame rate, where it goes in the comparison, and what it refuses."""

from __future__ import annotations

from dataclasses import replace

import pytest

from sortie.analysis.frame_rate_check import apply_frame_rate_check, check_frame_rate
from sortie.analysis.identification import identify_modes
from sortie.analysis.linear_modes import Mode, ModeSet
from sortie.analysis.mode_comparison import BEYOND_THREE_STD, compare_modes
from tests.analysis.test_structure_bound import SHORT_PERIOD, modulated_trace

SHIFT = 0.01  # the short period's omega_n at the finer rate, as a fraction closer to the reference


def _shifted(estimates, name, quantity, delta, **changes):
    """The estimates with one mode's quantity moved by ``delta`` (and other fields changed)."""
    return [replace(e, modes=tuple(replace(m, **{quantity: getattr(m, quantity) + delta}, **changes)
                                   if m.name == name else m for m in e.modes)) for e in estimates]


@pytest.fixture(scope="module")
def fitted():
    return identify_modes(modulated_trace(0.01))


def _linear_at(omega_n, zeta):
    pole = complex(-zeta * omega_n, omega_n * (1 - zeta**2) ** 0.5)
    return ModeSet(modes=(Mode("short period", pole, (pole, pole.conjugate()), omega_n, zeta, None, None, None,
                               {}, {}, ()),), state_groups={})


def test_the_bias_is_twice_the_change_and_widens_only_the_comparisons_bar(fitted):
    row_fit = fitted[0].mode("short period")
    # a reference the fit misses by many bars; the finer flight lands half-way to it (a first-order error)
    reference = row_fit.omega_n_rad_s * (1 + 2 * SHIFT)
    finer = _shifted(fitted, "short period", "omega_n_rad_s", SHIFT * row_fit.omega_n_rad_s)
    check = check_frame_rate(fitted, finer, 480.0)
    assert (check.rate_hz, check.finer_rate_hz) == (480.0, 960.0)
    row = check.row("short period", "omega_n_rad_s")
    assert row.bias == pytest.approx(-2 * SHIFT * row_fit.omega_n_rad_s)
    assert row.continuous_value == pytest.approx(reference)
    assert check.row("short period", "zeta").bias == pytest.approx(0.0, abs=1e-12)

    before = compare_modes(list(fitted), _linear_at(reference, SHORT_PERIOD[1]))
    plain = before.row("short period", "omega_n_rad_s")
    assert plain.difference_in_std > 3 and any(n.startswith(BEYOND_THREE_STD) for n in before.notes)
    after = apply_frame_rate_check(before, check)
    checked = after.row("short period", "omega_n_rad_s")
    assert checked.fitted_std == plain.fitted_std  # the fit's own bar is not the frame rate's
    assert checked.comparison_std == pytest.approx((plain.comparison_std**2 + row.bias**2) ** 0.5)
    assert checked.difference_in_std == pytest.approx(abs(plain.fitted - reference) / checked.comparison_std)
    assert checked.difference_in_std < 1.0
    # the note listing differences beyond three standard errors is said again from the checked rows
    assert not any(n.startswith(BEYOND_THREE_STD) and "short period omega_n" in n for n in after.notes), after.notes


def test_a_mode_flagged_or_not_excited_at_the_finer_rate_gets_no_bias_and_keeps_its_bar(fitted):
    flagged = _shifted(fitted, "short period", "omega_n_rad_s", 0.0, flags=("poorly fitted",))
    check = check_frame_rate(fitted, flagged, 120.0)
    row = check.row("short period", "zeta")
    assert row.bias is None and row.note == "flagged at 240 Hz: poorly fitted"
    quiet = _shifted(fitted, "phugoid", "omega_n_rad_s", 0.0, excited=False)
    assert check_frame_rate(fitted, quiet, 120.0).row("phugoid", "zeta").note == "not excited at 240 Hz"
    before = compare_modes(list(fitted), None)
    after = apply_frame_rate_check(before, check)
    assert after.row("short period", "zeta") == before.row("short period", "zeta")
    assert any(n.startswith("frame-rate check: no bias for") and "short period zeta (flagged at 240 Hz" in n
               for n in after.notes), after.notes
