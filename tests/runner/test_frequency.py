"""Frequency responses identified from the shipped chirps against JSBSim's linearization, LOES
fits against the linearization's modes, and the `sortie freq` command."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sortie.analysis.linear_modes import classify_modes
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_OK
from sortie.runner.flight.linearize import linearize_scenario
from sortie.runner.scenario.parse import load_scenario
from sortie.runner.studies.frequency_analysis import analyse_frequency

pytestmark = pytest.mark.jsbsim
SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

CHIRPS = ("f18-pitch-chirp", "f18-roll-chirp", "f18-yaw-chirp", "c172p-pitch-chirp")
# Where the coherence is at least 0.6 (0.5-14 rad/s on these sweeps), every output's identified
# response against the linearization's. Measured (jsbsim 1.3.3): RMS gain differences 0.12-0.73 dB,
# RMS phase 1.5-9.0 deg; the largest single points 2.3 dB (c172p theta) and 33.1 deg (F-18 r to rudder,
# at the low end of the band).
RMS_GAIN_DB, RMS_PHASE_DEG, MAX_GAIN_DB, MAX_PHASE_DEG = 1.0, 10.0, 2.5, 35.0


@pytest.fixture(scope="module")
def analysed(flown_scenario):
    results = {}
    for name in CHIRPS:
        run = flown_scenario(name)
        linear = linearize_scenario(load_scenario(SCENARIOS / f"{name}.toml"))
        results[name] = (analyse_frequency(run.trace, linear), classify_modes(linear))
    return results


@pytest.mark.parametrize("name", CHIRPS)
def test_identified_frequency_responses_match_the_linearization(analysed, name):
    analysis, _ = analysed[name]
    assert len(analysis.comparisons) == 4
    for c in analysis.comparisons:
        assert c.points >= 40 and c.band_rad_s[0] < 0.7 and c.band_rad_s[1] > 9.0, c
        assert c.rms_gain_difference_db <= RMS_GAIN_DB and c.rms_phase_difference_deg <= RMS_PHASE_DEG, c
        assert c.max_gain_difference_db <= MAX_GAIN_DB and c.max_phase_difference_deg <= MAX_PHASE_DEG, c


def test_short_period_loes_of_the_c172p_and_the_f18(analysed):
    for name, omega_tolerance in (("c172p-pitch-chirp", 0.02), ("f18-pitch-chirp", 0.05)):
        analysis, linear = analysed[name]
        (fit,) = analysis.equivalent_systems
        sp = linear.by_name("short period")
        # measured: c172p 6.558 rad/s, zeta 0.571 (linearization 6.542, 0.598); F-18 1.082, 0.461 (1.047, 0.478)
        assert fit.parameters["omega_sp_rad_s"] == pytest.approx(sp.omega_n_rad_s, rel=omega_tolerance), name
        assert fit.parameters["zeta_sp"] == pytest.approx(sp.zeta, rel=0.10), name
        assert fit.mismatch_cost["q"] < 10.0 and 0.0 <= fit.parameters["tau_theta_s"] < 0.05
    criteria = {c.criterion: c for c in analysed["c172p-pitch-chirp"][0].flying_qualities.criteria}
    assert criteria["LOES short-period damping"].level == 1 and criteria["LOES pitch time delay tau_theta [s]"].level == 1
    assert 0.28 <= criteria["LOES CAP [1/(g s^2)]"].value <= 3.6  # Level 1, category A (measured 3.0)


def test_roll_and_dutch_roll_loes_of_the_f18(analysed):
    roll_fit, = analysed["f18-roll-chirp"][0].equivalent_systems
    dutch_fit, = analysed["f18-yaw-chirp"][0].equivalent_systems
    linear = analysed["f18-roll-chirp"][1]
    roll, dutch = linear.by_name("roll"), linear.by_name("dutch roll")
    # measured: T_R 0.433 s (linearization 0.438); Dutch roll 0.961 rad/s, zeta 0.144 (0.961, 0.146)
    assert 1.0 / roll_fit.parameters["inv_T_R"] == pytest.approx(-1.0 / roll.eigenvalue.real, rel=0.05)
    assert roll_fit.mismatch_cost["p"] < 10.0
    assert dutch_fit.parameters["omega_d_rad_s"] == pytest.approx(dutch.omega_n_rad_s, rel=0.02)
    assert dutch_fit.parameters["zeta_d"] == pytest.approx(dutch.zeta, rel=0.10)
    assert dutch_fit.mismatch_cost["beta"] < 10.0


def test_cli_freq_writes_json_and_bode_plots(flown_scenario, tmp_path, capsys):
    run = flown_scenario("c172p-pitch-chirp", copy_to=tmp_path)
    assert main(["freq", str(run.run_dir), "--json"]) == EXIT_OK
    result = json.loads(capsys.readouterr().out)
    assert {c["output"] for c in result["comparisons"]} == {"q", "alpha", "theta", "n_z"}
    assert result["equivalent_systems"][0]["name"] == "short period"
    assert (run.run_dir / "frequency.json").is_file() and (run.run_dir / "freq-elevator.png").is_file()
    assert main(["freq", str(run.run_dir), "--no-plots", "--no-linearize"]) == EXIT_OK
    out = capsys.readouterr().out
    assert "LOES short period" in out and "mismatch cost" in out and "Level" in out


def test_a_pulse_is_said_to_be_no_sweep(flown_scenario):
    pulse = analyse_frequency(flown_scenario("737-rudder-pulse").trace, None)
    sweep = analyse_frequency(flown_scenario("f18-yaw-chirp").trace, None)
    assert any("a sweep (a chirp input) is what this analysis is for" in n for n in pulse.notes)
    assert not any("chirp input" in n for n in sweep.notes)
