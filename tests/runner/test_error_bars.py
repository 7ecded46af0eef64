"""The error bars on the F-18 elevator pulse scaled down (2, 1, 0.5, 0.25, 0.1 deg): do they cover
the real error against the linearization, and how wide are they? Records the series."""

from __future__ import annotations

from pathlib import Path

import pytest

from sortie.analysis.identification import identify_modes
from sortie.analysis.linear_modes import classify_modes
from sortie.runner.flight.linearize import linearize_scenario
from sortie.runner.record.trace_writer import read_trace
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import parse_scenario

pytestmark = [pytest.mark.jsbsim, pytest.mark.slow]

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "f18-elevator-pulse.toml"
AMPLITUDES_DEG = (2.0, 1.0, 0.5, 0.25, 0.1)
QUANTITIES = (("omega_n_rad_s", "omega_n_std_rad_s"), ("zeta", "zeta_std"))


@pytest.fixture(scope="module")
def series(tmp_path_factory):
    """(amplitude, mode, quantity) -> (error against the linearization, the reported standard error)."""
    out = tmp_path_factory.mktemp("amplitudes")
    text = SCENARIO.read_text()
    linear = classify_modes(linearize_scenario(parse_scenario(text, str(SCENARIO))))
    found = {}
    for amplitude in AMPLITUDES_DEG:
        scaled = text.replace("amplitude_deg = 2.0", f"amplitude_deg = {amplitude}").replace(
            'name = "f18-elevator-pulse"', f'name = "f18-elevator-pulse-{amplitude}"')
        run = run_scenario(parse_scenario(scaled, str(SCENARIO)), out)
        (estimate,) = identify_modes(read_trace(run.run_dir))
        for mode in estimate.modes:
            assert not mode.flags, (amplitude, mode.name, mode.flags)
            for quantity, std in QUANTITIES:
                error = getattr(mode, quantity) - getattr(linear.by_name(mode.name), quantity)
                found[(amplitude, mode.name, quantity)] = (error, getattr(mode, std), mode.structure_std[quantity])
    return found


def test_the_bars_cover_the_error_and_say_which_part_is_structure(series):
    for key, (error, std, structure) in series.items():
        assert std >= abs(error), key
        assert 0.0 < structure <= std, key  # the noise-free simulation's bar is almost all structure


def test_the_short_period_converges_linearly_in_amplitude(series):
    # +1.49 % at 2 deg down to +0.15 % at 0.1 deg (measured): the nonlinearity, not the fit
    errors = [series[(a, "short period", "omega_n_rad_s")][0] for a in AMPLITUDES_DEG]
    assert errors == sorted(errors, reverse=True) and 0 < errors[-1] < 0.2 * errors[0]


@pytest.mark.xfail(strict=True, reason="issue 28 item 3 not met: short-period bars 1.6-3.4x the error, phugoid "
                                       "5-108x; per-window bounds and estimated-bias fits tried and not kept "
                                       "(docs/identification.md, error bars)")
def test_the_bars_are_within_three_times_the_error(series):
    ratios = {key: std / abs(error) for key, (error, std, _) in series.items()}
    assert max(ratios.values()) <= 3.0, ratios
