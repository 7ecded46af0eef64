"""The error bars on the F-18 elevator pulse scaled down (2, 1, 0.5, 0.25, 0.1 deg): do they cover
the real error against the linearization, and how wide are they? Records the series, with and
without the amplitude check (each run flown again at half its input, `sortie modes --amplitude-check`)."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import pytest
import tomli_w

from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.mode_analysis import analyse_run

pytestmark = [pytest.mark.jsbsim, pytest.mark.slow]

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "f18-elevator-pulse.toml"
AMPLITUDES_DEG = (2.0, 1.0, 0.5, 0.25, 0.1)
QUANTITIES = (("omega_n_rad_s", "omega_n_std_rad_s"), ("zeta", "zeta_std"))


@pytest.fixture(scope="module")
def series(tmp_path_factory):
    """(amplitude, mode, quantity) -> dict: the error against the linearization, the single-trace bar and
    its structure part, and with the amplitude check its bar, the comparison's bar (response_gap added)
    and the bias b. Ten flights of about a second each (the halves)."""
    out = tmp_path_factory.mktemp("amplitudes")
    data = tomllib.loads(SCENARIO.read_text())
    found = {}
    for amplitude in AMPLITUDES_DEG:
        data["inputs"][0]["amplitude_deg"] = amplitude
        data["scenario"]["name"] = f"f18-elevator-pulse-{amplitude}"
        run = run_scenario(parse_scenario(tomli_w.dumps(data), str(SCENARIO)), out)
        analysis = analyse_run(run.run_dir, amplitude_check=True)
        (estimate,) = analysis.estimates
        for mode in estimate.modes:
            assert not mode.flags, (amplitude, mode.name, mode.flags)
            for quantity, std in QUANTITIES:
                row = analysis.comparison.row(mode.name, quantity)
                checked = analysis.amplitude_check.row(mode.name, quantity)
                assert row.compared_with == "linearization" and checked.bar_std == row.fitted_std
                found[(amplitude, mode.name, quantity)] = {
                    "error": getattr(mode, quantity) - row.linearized, "single": getattr(mode, std),
                    "structure": mode.structure_std[quantity], "checked": checked.bar_std,
                    "compared": math.hypot(checked.bar_std, row.response_gap), "bias": checked.bias}
    return found


def test_the_single_trace_bars_cover_the_error_and_say_which_part_is_structure(series):
    for key, found in series.items():
        assert found["single"] >= abs(found["error"]), key
        assert 0.0 < found["structure"] <= found["single"], key  # the noise-free simulation's bar is almost all structure


def test_the_short_period_converges_linearly_in_amplitude(series):
    # +1.49 % at 2 deg down to +0.15 % at 0.1 deg (measured): the nonlinearity, not the fit
    errors = [series[(a, "short period", "omega_n_rad_s")]["error"] for a in AMPLITUDES_DEG]
    assert errors == sorted(errors, reverse=True) and 0 < errors[-1] < 0.2 * errors[0]


def test_the_amplitude_bias_has_the_short_periods_sign_and_size(series):
    # the short period's error is the amplitude's: b has its sign and 0.45-1.1 of its size (measured)
    for amplitude in AMPLITUDES_DEG:
        for quantity, _ in QUANTITIES:
            found = series[(amplitude, "short period", quantity)]
            assert 0.4 * found["error"] <= found["bias"] <= 1.2 * found["error"], (amplitude, quantity, found)


def test_with_the_amplitude_check_the_comparison_covers_every_error(series):
    # hypot(noise of q0, 2.4 |b|, structure floor, response_gap): 1.1-27x on this series (measured)
    for key, found in series.items():
        assert found["compared"] >= abs(found["error"]), (key, found)


def test_with_the_amplitude_check_the_short_period_and_phugoid_zeta_bars_are_within_three_times_the_error(series):
    # hypot(noise of q0, 2.4 |b|, structure floor): short period 1.1-2.9x, phugoid zeta 1.9-3.0x
    # (measured: 3.00 at 0.1 deg, at the limit); the single-trace bars were 1.6-3.4x and 5-20x
    for (amplitude, mode, quantity), found in series.items():
        if mode == "short period" or quantity == "zeta":
            assert abs(found["error"]) <= found["checked"] <= 3.0 * abs(found["error"]), (amplitude, quantity, found)


@pytest.mark.xfail(strict=True, reason="issue 28 item 3 not met for the phugoid's omega_n: its error is 0.002-0.02 %, "
                                       "below the fit's noise part alone (0.007-0.07 %), so its bars stay 6-27x "
                                       "with the amplitude check (docs/identification.md, the amplitude check)")
def test_with_the_amplitude_check_the_phugoid_omega_n_bars_are_within_three_times_the_error(series):
    ratios = {key: found["compared"] / abs(found["error"]) for key, found in series.items()
              if key[1] == "phugoid" and key[2] == "omega_n_rad_s"}
    assert max(ratios.values()) <= 3.0, ratios
