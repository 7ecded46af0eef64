"""Steady rolls from JSBSim: the right-hand side, the critical roll rates, the continuation, and
their consistency with the rapid-roll scenarios flown in 6-DOF."""

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sortie.analysis.roll_coupling import sweep_steady_rolls
from sortie.runner.cli import roll as roll_cli
from sortie.runner.studies.steady_roll import SteadyRollModel, reference_at_alpha, roll_continuation_study
from sortie.units import FT, G0

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.fixture(scope="module")
def continuation():
    return roll_continuation_study("pss", 25000.0, 0.6, aileron_max_deg=6.0)


@pytest.mark.jsbsim
def test_moments_match_jsbsim_accelerations():
    model = SteadyRollModel("pss", 25000.0, 600.0)
    d = model.derivatives([0.1, 0.05, 2.0, 0.3, 0.2], [0.01, -0.02, 0.02])
    jsbsim_rates = [model.fdm[f"accelerations/{a}dot-rad_sec2"] for a in "pqr"]
    # JSBSim adds Earth-rotation terms (~1e-4 rad/s²) that the flat-Earth equations leave out
    assert_allclose(d[2:], jsbsim_rates, atol=1e-3)
    # beta' is kinematics + side force, gravity-free: JSBSim's includes gravity only via phi = 0 here
    assert d[1] == pytest.approx(model.fdm["aero/betadot-rad_sec"], abs=1e-6)


@pytest.mark.jsbsim
def test_reference_is_an_equilibrium_with_lift_equal_weight():
    model, ref = reference_at_alpha("pss", 25000.0, 4.0)
    d = model.derivatives([ref.alpha_rad, 0, 0, ref.q_rad_s, 0], [0, ref.elevator_rad, 0])
    assert_allclose(d, 0.0, atol=1e-9)
    assert ref.q_rad_s == pytest.approx(G0 / FT / ref.vt_fps)  # a 1-g pull-up: q = g / V


@pytest.mark.jsbsim
def test_velocity_axis_rolls_sustain_larger_rates_than_body_axis_rolls():
    model, ref = reference_at_alpha("pss", 25000.0, 4.0)
    body, velocity = (sweep_steady_rolls(model.derivatives, axis, 7.0, ref.elevator_rad, ref.alpha_rad, ref.q_rad_s)
                      for axis in ("body", "velocity"))
    assert body.eigenvalues[0].real.max() < 0  # stable at p = 0
    # the thesis's trend (Table 4.2): the velocity-axis roll stays stable to larger roll rates
    assert body.critical_p_rad_s < velocity.critical_p_rad_s
    # measured values (docs/roll-coupling.md): body 0.187, velocity 2.007 (fold) rad/s
    assert body.critical_p_rad_s == pytest.approx(0.187, abs=0.005)
    assert velocity.critical_p_rad_s == pytest.approx(2.007, abs=0.01)
    assert velocity.stopped and "folds" in velocity.stopped
    assert_allclose(velocity.states[:, 4], velocity.p_rad_s * np.tan(velocity.states[:, 0]), atol=1e-12)
    assert_allclose(body.states[:, 4], 0.0)


@pytest.mark.jsbsim
def test_continuation_shows_hopf_and_folds(continuation):
    kinds = sorted(j.kind for j in continuation.jumps)
    assert kinds.count("fold") == 2 and kinds.count("hopf") >= 1
    first_hopf = max((j for j in continuation.jumps if j.kind == "hopf"), key=lambda j: j.aileron_rad)
    assert math.degrees(first_hopf.aileron_rad) == pytest.approx(-2.83, abs=0.02)
    assert first_hopf.stable_p_rad_s and first_hopf.stable_p_rad_s[0] > 4.0  # the jump target


@pytest.mark.jsbsim
@pytest.mark.parametrize("aileron_deg", [1, 2, 3], ids=lambda a: f"{a}deg")
def test_rapid_roll_matches_steady_roll_prediction(aileron_deg, continuation, flown_scenario):
    trace = flown_scenario(f"pss-rapid-roll-{aileron_deg}deg").trace
    held = (trace["time_s"] > 4.0) & (trace["time_s"] < 6.0)  # 3-5 s into the 5-s step
    p_flown = trace.loc[held, "velocities/p-rad_sec"].mean()
    predicted = continuation.predicted_roll_rate(math.radians(-aileron_deg))
    # 3 deg is past the low branch's Hopf point: the only stable steady roll is the high-rate one,
    # and the airplane jumps to it
    assert len(predicted) == 1
    # 10 %: the 6-DOF run keeps gravity and lets the speed change (about ±2 %), the prediction
    # does not; at 2 deg, near the Hopf point, p oscillates about the steady value
    assert p_flown == pytest.approx(predicted[0], rel=0.10)
    beta_max = trace.loc[trace["time_s"] < 6.5, "aero/beta-deg"].abs().max()
    assert (beta_max > 5.0) == (aileron_deg == 2)  # the large beta excursion near the Hopf point


def test_cli_bifurcation_example_json(capsys):
    parser = argparse.ArgumentParser()
    roll_cli.add_commands(parser.add_subparsers())
    args = parser.parse_args(["bifurcation-example", "--c1", "-3", "--json"])
    assert args.handler(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert_allclose(sorted(f["param"] for f in out["folds"]), [-2.0, 2.0], atol=1e-6)


@pytest.mark.jsbsim
def test_cli_steady_roll_scenario_writes_plot(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    roll_cli.add_commands(parser.add_subparsers())
    args = parser.parse_args(["steady-roll", str(SCENARIOS / "pss-rapid-roll-1deg.toml"), "--p-max", "4",
                              "--out", str(tmp_path)])
    assert args.handler(args) == 0
    assert "velocity axis" in capsys.readouterr().out
    assert list(tmp_path.glob("root-locus-*.png"))
    table = json.loads((tmp_path / "steady-roll.json").read_text())["table"]
    assert table[0]["critical_p_body_rad_s"] < table[0]["critical_p_velocity_rad_s"]


def test_cli_axis_choices_and_default_roll_rate_are_the_studys():
    from sortie.analysis.roll_coupling import AXES
    from sortie.runner.studies.steady_roll import P_MAX_RAD_S

    assert roll_cli.AXIS_CHOICES == AXES and roll_cli.P_MAX_DEFAULT_RAD_S == P_MAX_RAD_S
