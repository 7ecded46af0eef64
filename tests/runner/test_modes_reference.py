"""The linearization checked against the flight: the linear model flown with the trace's inputs
(does it describe the flight, and why not), and an aircraft that settles somewhere else."""

from __future__ import annotations

import json
import shutil
import warnings

import pytest

from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_OK
from sortie.runner.run import fly_baseline, run_scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.mode_analysis import analyse_run

pytestmark = pytest.mark.jsbsim

PULSE = """[scenario]
name = "{name}"
description = "reference check"
aircraft = "{aircraft}"
duration_s = {duration}
rate_hz = 480.0
integrators = {{ rotational = "adams-bashforth-4", translational = "adams-bashforth-4", rotational_position = "adams-bashforth-4", translational_position = "adams-bashforth-4" }}

[initial]
altitude_ft = {altitude}
airspeed_kts = {airspeed}

[[inputs]]
channel = "{channel}"
shape = "pulse"
start_s = 1.0
duration_s = {width}
amplitude_norm = {amplitude}

[log]
rate_hz = 60.0
"""


def _fly(tmp_path, **values):
    text = PULSE.format(**values)
    return run_scenario(parse_scenario(text, values["name"]), tmp_path).run_dir


def _elevator_pulse_with_baseline(tmp_path, speed, **values):
    """A 200-s elevator pulse (0.02 for 1 s) flown with its baseline companion (``speed``: the [initial]
    speed line), and its modes analysed."""
    text = (PULSE.replace("airspeed_kts = {airspeed}", speed)
            .replace('description = "reference check"', 'description = "reference check"\nbaseline_run = true')
            .format(duration=200.0, channel="elevator", width=1.0, amplitude=0.02, **values))
    run = run_scenario(parse_scenario(text, f"{values['name']}.toml"), tmp_path, after=(fly_baseline,))
    return run, analyse_run(run.run_dir).to_dict()


def test_the_shipped_c172p_pulse_is_described_by_its_linearization(flown_scenario, tmp_path):
    result = analyse_run(flown_scenario("c172p-elevator-pulse", copy_to=tmp_path).run_dir).to_dict()
    check = result["reference_check"]
    assert check["reference"] == "linearization"
    assert min(check["replay"]["fit_fraction"].values()) > 0.99  # measured 0.991 (alpha) to 0.9995
    for row in result["comparison"]["rows"]:
        assert row["reference_describes_flight"] is True
        # JSBSim's linearization determines these modes here: its phugoid zeta lies 4.3 % off its stepped
        # trims' line and moves little with its columns differentiated again (half the limit: 5 %)
        assert row["reference_reliable"] is True, row
        # the linear model's own response fitted as the trace was gives its modes back
        assert row["linear_response_fitted"] == pytest.approx(row["linearized"], rel=0.02), row


def test_a_light_aircraft_whose_linearization_does_not_describe_the_flight_is_said_so(tmp_path, capsys):
    # the stock pa28: JSBSim's linear model holds an unstable propeller-speed state (+0.53 1/s), and its
    # "phugoid" (10.7 s) is not the flight's (22 s)
    run_dir = _fly(tmp_path, name="pa28-elevator", aircraft="pa28", duration=120.0, altitude=3000.0,
                   airspeed=90.0, channel="elevator", width=1.0, amplitude=0.02)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # numpy's warnings are counted into notes, never shown
        result = analyse_run(run_dir).to_dict()
    check = result["reference_check"]
    assert check["replay"]["describes_flight"] is False
    assert max(check["replay"]["fit_fraction"].values()) < 0.0  # the linear response diverges
    assert any("Rpm0 state" in r and "unstable eigenvalue" in r for r in check["replay"]["reasons"])
    # with the engine speed frozen the linear model reproduces the flight and becomes the reference, said so
    assert check["frozen_replay"]["describes_flight"] is True
    assert check["reference"] == "linearization with Rpm0 frozen"
    assert any(n.startswith("compared with the linearization with Rpm0 frozen") for n in result["notes"])
    assert main(["linearize", str(run_dir), "--json"]) == EXIT_OK
    printed = json.loads(capsys.readouterr().out)
    assert printed["reference_check"]["replay"]["describes_flight"] is False
    # the reference's reliability checks are printed with it: its rigid-body columns differentiated again
    # (the airspeed's by 0.1 ft/s), and its modes at trims with the airspeed stepped
    assert printed["redifferentiated_columns"]["steps"]["velocities/vt-fps"] == 0.1
    assert printed["smoothness"]["fractions"] == [0.0, -0.005, -0.0025, 0.0025, 0.005]
    assert result["redifferentiated_columns"] is not None and result["smoothness"] is not None


def test_a_steady_turn_after_an_aileron_pulse_flags_the_lateral_modes(tmp_path):
    # the stock c172x: aileron actuator hysteresis (0.005 rad) leaves the surface 0.14 deg off trim
    run_dir = _fly(tmp_path, name="c172x-aileron", aircraft="c172x", duration=120.0, altitude=5000.0,
                   airspeed=100.0, channel="aileron", width=2.0, amplitude=0.05)
    (estimate,) = analyse_run(run_dir, linearize=False).estimates
    equilibrium = estimate.equilibrium
    assert equilibrium.moved and equilibrium.steady["phi"]
    (surface,) = equilibrium.surfaces
    assert surface.kind == "offset" and 0.1 < abs(surface.offset_deg) < 0.3  # half the 0.29-deg band
    assert not estimate.feedback  # the offset is not reported as feedback
    for mode in estimate.modes:
        assert any(f.startswith("another equilibrium") for f in mode.flags), mode.name


def test_the_replay_is_compared_with_the_trace_less_its_baseline_drift(tmp_path):
    """The stock B747 drifts without inputs (1 ft/s of airspeed over 200 s at 12 500 ft, Mach 0.566): the
    linear model answers the elevator pulse alone, so with a baseline run it is compared with the trace
    less that drift, as the fit is (compared with the raw trace it explained 90 % of the airspeed and
    the reference was refused)."""
    run, result = _elevator_pulse_with_baseline(tmp_path, "mach = 0.5658", name="b747-elevator-pulse", aircraft="B747",
                                                altitude=12500.0)
    assert "baseline companion run subtracted" in result["notes"]
    replay = result["reference_check"]["replay"]
    assert min(replay["fit_fraction"].values()) > 0.99, replay["fit_fraction"]
    assert result["reference_check"]["reference"] == "linearization"
    rows = {(r["mode"], r["quantity"]): r for r in result["comparison"]["rows"]}
    assert all(r["reference_describes_flight"] for r in rows.values())
    assert rows[("short period", "omega_n_rad_s")]["difference_in_std"] < 3
    assert not any("no baseline companion" in n for n in result["notes"])
    shutil.rmtree(run.run_dir / "baseline")  # the same run without its companion: refused, and why
    without = analyse_run(run.run_dir).to_dict()
    assert without["reference_check"]["reference"].startswith("none: the linear model does not describe")
    assert any("no baseline companion" in n and "baseline_run = true" in n for n in without["notes"]), without["notes"]


def test_a_flight_that_leaves_its_trim_without_inputs_is_compared_with_no_reference(tmp_path):
    """The stock DHC6 at 2800 ft, 124 kt (survey seed 61): without any input it banks 29 deg and gains
    21 ft/s in 200 s, so its elevator pulse's phugoid (zeta 0.095) is not the trim's (0.129, -26 %,
    3.1 SE, once counted wrong) however well the replay fits (97 %): no reference, and why. It leaves
    within 1.35 s (measured), before the short period's response to the pulse at 1 s is over."""
    _, result = _elevator_pulse_with_baseline(tmp_path, "airspeed_kts = 124.0", name="dhc6-elevator-pulse",
                                              aircraft="DHC6", altitude=2800.0)
    check = result["reference_check"]
    assert check["replay"]["describes_flight"] is True  # the replay alone would have let it through
    assert check["reference"].startswith("linearization until ") and check["departs_at_s"] < 2.0
    assert "attitude/phi-rad" in check["departed"] and check["baseline_departure"]["attitude/phi-rad"] > 0.3
    assert any(n.startswith("the flight without inputs (the baseline companion) leaves the trim by more than a "
                            "small perturbation from ") for n in result["notes"])
    assert all(r["reference_describes_flight"] is False and r["left_the_trim"] for r in result["comparison"]["rows"])
    # and why: from the first frame (-0.74 ft/s^2 of airspeed, -0.63 deg/s^2 of roll, measured), where the
    # trim's residuals are 1e-5, and its linearization's spiral doubles in 35 s
    cause = check["departure_cause"]
    assert cause.startswith("it leaves from the first frame (velocities/vt-fps -0.") and "spiral (time to double" in cause
    assert any(n.endswith("why: " + cause) for n in result["notes"])


def test_a_flight_that_leaves_its_trim_slowly_with_a_stable_linearization_is_said_to_leave_out_the_cause(tmp_path):
    """The stock t6texan2 at 2400 ft, 217.6 kt (survey seed 73) banks 12 deg in 200 s without inputs, from no
    rate at the start, while every mode of its linearization is stable: what takes it away is not in the model.
    It goes beyond 1 deg at 34 s (measured): the short period's response to the pulse is over by then and is
    compared with the trim's linearization (+0.16 %, 0.85 SE), the phugoid's lasts past it and is not."""
    _, result = _elevator_pulse_with_baseline(tmp_path, "airspeed_kts = 217.6", name="t6texan2-elevator-pulse",
                                              aircraft="t6texan2", altitude=2400.0)
    check = result["reference_check"]
    assert check["departed"] == ["attitude/phi-rad"] and 20.0 < check["departs_at_s"] < 60.0
    assert check["departure_cause"].startswith("it has no rate of leaving at the start and the linearization no "
                                               "unstable mode within the record")
    for row in result["comparison"]["rows"]:
        fast = row["mode"] == "short period"
        assert row["left_the_trim"] is not fast and row["reference_describes_flight"] is fast, row
        assert not fast or (not row["flags"] and row["difference_in_std"] < 3.0), row
    assert any(n.startswith("phugoid: the response lasts past 34 s") for n in result["comparison"]["notes"])


def test_a_flight_that_drifts_without_inputs_moves_the_reference_by_the_stepped_trims_slope(tmp_path):
    """The stock 737 at 28000 ft, 649.7 ft/s (survey seed 71) slows by 3.8 ft/s in 200 s without inputs
    (0.58 %, within a small perturbation): its elevator pulse's phugoid omega_n comes out +0.24 % off the
    trim's, as the trims stepped in airspeed say it moves at the mean airspeed flown (-0.29 %)."""
    _, result = _elevator_pulse_with_baseline(tmp_path, "vt_fps = 649.7", name="737-elevator-pulse", aircraft="737",
                                              altitude=28000.0)
    assert result["reference_check"]["reference"] == "linearization"
    phugoid = next(r for r in result["comparison"]["rows"] if (r["mode"], r["quantity"]) == ("phugoid", "omega_n_rad_s"))
    difference = phugoid["fitted"] - phugoid["linearized"]
    assert difference > 0.0015 * phugoid["linearized"]  # measured +0.24 %
    assert phugoid["drift_shift"] == pytest.approx(difference, rel=0.3)  # measured +0.26 %
    assert phugoid["comparison_std"] >= phugoid["drift_shift"]
