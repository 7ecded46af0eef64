"""Steady flight of the F-18/HARV against elevator: continuation, and a flight on each side of each bifurcation.

The continuation runs at 20 000 ft with the throttle of the level trim at Mach 0.4 (0.794), so that
the post-stall descents flown from its equilibria (up to 130 ft/s) stay well above the ground; the
same folds and Hopf points, at the same angles of attack (table breakpoints), are found at the
book's Trim State 1 (2110 ft, throttle 0.768: `sortie elevator-continuation f18-harv --mach 0.206
--altitude-ft 2110`, the table in docs/validation/f18-harv.md). Each flight starts at an equilibrium
of the branch (JSBSim's initial condition, no trim) with a small perturbation or an elevator step
across a fold.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.flight_equilibria import (
    FlightEquilibriumModel,
    elevator_continuation_study,
    equilibrium_scenario_text,
)

pytestmark = [pytest.mark.jsbsim, pytest.mark.slow]  # the continuation takes about 20 s


@pytest.fixture(scope="module")
def study():
    return elevator_continuation_study("f18-harv", 0.4, 20000.0)


def special(study, kind, alpha_deg, tol_deg):
    found = [p for p in study.special_points() if p["kind"] == kind and abs(p["alpha_deg"] - alpha_deg) < tol_deg]
    assert len(found) == 1, (kind, alpha_deg, study.special_points())
    return found[0]


def test_branch_spans_the_elevator_from_low_alpha_through_stall(study):
    alphas = np.degrees(np.concatenate([b.states[:, 1] for b in study.branches]))
    elevators = np.degrees(np.concatenate([b.params for b in study.branches]))
    assert elevators.min() == pytest.approx(-25.0, abs=1e-3)  # to full trailing edge up
    assert alphas.min() < 1.0 and alphas.max() > 55.0  # from low alpha to post-stall


def test_folds_and_hopf_points(study):
    # two S-shaped pairs of folds where the table's Cm rises with alpha between breakpoints
    for alpha in (10.0, 14.0, 34.0, 38.0):
        special(study, "fold", alpha, 0.01)
    lower, upper = special(study, "fold", 34.0, 0.01), special(study, "fold", 38.0, 0.01)
    assert lower["elevator_deg"] == pytest.approx(-7.507, abs=2e-3)
    assert upper["elevator_deg"] == pytest.approx(-7.486, abs=2e-3)  # hysteresis 0.02 deg
    # the phugoid loses stability at alpha 22 deg and regains it near 26 deg
    assert special(study, "hopf", 22.0, 0.05)["omega_rad_s"] == pytest.approx(0.146, abs=0.01)
    assert special(study, "hopf", 26.3, 0.6)["omega_rad_s"] == pytest.approx(0.16, abs=0.02)
    # past the stall, on asymmetric equilibria (sideslip from the left/right stabilator terms):
    slow, dutch = special(study, "hopf", 44.04, 0.05), special(study, "hopf", 45.1, 0.05)
    assert slow["omega_rad_s"] == pytest.approx(0.69, abs=0.02) and slow["beta_deg"] < -0.1
    assert dutch["omega_rad_s"] == pytest.approx(1.37, abs=0.02)  # the Dutch roll: wing-rock onset


def test_eigenvalues_at_the_start_match_the_pulse_fit():
    # at Trim State 1 the model's Jacobian has the modes fitted from the book's pulses (docs/validation/f18-harv.md):
    # short period 1.005 rad/s, Dutch roll 1.514 rad/s, roll 1.78 s, spiral 37.5 s (density frozen here)
    from sortie.analysis.continuation import correct_equilibrium, jacobian

    model = FlightEquilibriumModel("f18-harv", 2110.0, 0.768469)
    elevator = math.radians(-3.1029)
    x0 = [2.28314, math.radians(17.185), 0, 0, 0, 0, 0, math.radians(17.185)]
    x = correct_equilibrium(model.derivatives, x0, elevator, tol=1e-9)
    eigenvalues = np.linalg.eigvals(jacobian(model.derivatives, x, elevator))
    real = np.sort(eigenvalues[np.abs(eigenvalues.imag) < 1e-9].real)
    assert real == pytest.approx([-0.5644, -0.02667], abs=2e-3)
    frequencies = sorted(abs(e) for e in eigenvalues if e.imag > 1e-9)
    assert frequencies == pytest.approx([0.191, 1.043, 1.514], abs=5e-3)


def test_derivatives_match_jsbsim_accelerations():
    model = FlightEquilibriumModel("f18-harv", 8000.0, 0.6)
    x = [3.0, math.radians(25.0), math.radians(3.0), 0.3, 0.1, -0.2, math.radians(20.0), math.radians(10.0)]
    d = model.derivatives(x, math.radians(-8.0))
    fdm = model.fdm
    # JSBSim's own angular accelerations include Earth-rotation terms (~1e-4 rad/s^2) the flat Earth leaves out
    assert d[3:6] == pytest.approx([fdm[f"accelerations/{a}dot-rad_sec2"] for a in "pqr"], abs=1e-3)
    assert d[1] == pytest.approx(fdm["aero/alphadot-rad_sec"], abs=2e-3)
    assert d[2] == pytest.approx(fdm["aero/betadot-rad_sec"], abs=2e-3)
    assert d[6] == pytest.approx(fdm["velocities/phidot-rad_sec"], abs=1e-6)
    assert d[7] == pytest.approx(fdm["velocities/thetadot-rad_sec"], abs=1e-6)


def point_at(study, alpha_deg):
    """The computed equilibrium nearest ``alpha_deg``: (elevator [rad], state, stable)."""
    candidates = [(abs(math.degrees(x[1]) - alpha_deg), p, x, s)
                  for b in study.branches for p, x, s in zip(b.params, b.states, b.stable)]
    distance, elevator, x, stable = min(candidates, key=lambda c: c[0])
    assert distance < 0.4, (alpha_deg, distance)  # the branch has a point there
    return elevator, x, bool(stable)


def fly(study, tmp_path, alpha_deg, duration_s, **perturbation):
    elevator, x, stable = point_at(study, alpha_deg)
    text = equilibrium_scenario_text("f18-harv", study.altitude_ft, study.throttle_norm, elevator, x,
                                     f"harv-equilibrium-{alpha_deg:g}", duration_s, "flown check", **perturbation)
    result = run_scenario(parse_scenario(text), tmp_path)
    assert result.record.status == "completed", result.record.stop_reason
    return result.trace, stable, math.degrees(elevator)


def ptp(trace, column, start_s, end_s):
    t = trace["time_s"]
    return float(np.ptp(trace[column][(t >= start_s) & (t < end_s)]))


# (alpha of the start [deg], predicted stable, the perturbation, the signal whose oscillation is watched)
HOPF_SIDES = [
    pytest.param(21.3, True, {"alpha_offset_deg": 0.5}, "aero/alpha-deg", 200.0, id="phugoid-hopf-22-below"),
    pytest.param(23.9, False, {"alpha_offset_deg": 0.5}, "aero/alpha-deg", 200.0, id="phugoid-hopf-22-26-between"),
    pytest.param(29.0, True, {"alpha_offset_deg": 0.5}, "aero/alpha-deg", 200.0, id="phugoid-hopf-26-above"),
    pytest.param(43.3, True, {"beta_offset_deg": 0.5}, "aero/alpha-deg", 60.0, id="hopf-44-below"),
    pytest.param(44.9, False, {"beta_offset_deg": 0.5}, "aero/alpha-deg", 60.0, id="hopf-44-above"),
    pytest.param(44.9, True, {"beta_offset_deg": 0.5}, "aero/beta-deg", 60.0, id="dutch-roll-hopf-45-below"),
    pytest.param(45.6, False, {"beta_offset_deg": 0.5}, "aero/beta-deg", 60.0, id="dutch-roll-hopf-45-above"),
]


@pytest.mark.parametrize(("alpha_deg", "stable", "perturbation", "signal", "duration_s"), HOPF_SIDES)
def test_flight_beside_a_hopf_point(study, tmp_path, alpha_deg, stable, perturbation, signal, duration_s):
    trace, predicted_stable, _ = fly(study, tmp_path, alpha_deg, duration_s, **perturbation)
    if signal == "aero/alpha-deg":  # the equilibrium's own prediction (all its modes)
        assert predicted_stable == stable
    first, last = ptp(trace, signal, 0, duration_s / 8), ptp(trace, signal, duration_s * 7 / 8, duration_s)
    if stable:
        assert last < 0.5 * first  # the perturbation dies out
    else:
        assert last > 2.0 * first  # it grows: the oscillation of the pair that crossed
    # measured: phugoid 0.84 -> <0.001 deg below, 1.25 -> 5.4 deg between; alpha 0.13 -> 0.04 at 43.3 deg,
    # 0.15 -> 0.56 at 44.9 deg; sideslip 0.99 -> 0.60 deg at 44.9 (Dutch roll still stable), 1.2 -> 7.8 deg at 45.6


@pytest.mark.parametrize(("start_alpha_deg", "fold_alphas", "crosses"), [
    pytest.param(33.5, (34.0, 38.0), True, id="stall-fold-34-jump-up"),
    pytest.param(33.5, (34.0, 38.0), False, id="stall-fold-34-short-of-it"),
    pytest.param(38.8, (38.0, 34.0), True, id="stall-fold-38-drop-back"),
    pytest.param(9.85, (10.0, 14.0), True, id="fold-10-jump-up"),
    pytest.param(9.85, (10.0, 14.0), False, id="fold-10-short-of-it"),
    pytest.param(14.6, (14.0, 10.0), True, id="fold-14-drop-back"),
])
def test_flight_across_a_fold(study, tmp_path, start_alpha_deg, fold_alphas, crosses):
    """An elevator step just past the fold (or just short of it) from the branch before it."""
    near, far = fold_alphas
    fold = special(study, "fold", near, 0.01)
    start_elevator, _, start_stable = point_at(study, start_alpha_deg)
    start_elevator = math.degrees(start_elevator)
    assert start_stable or start_alpha_deg < 10  # (at 9.85 deg a slow real root, 0.0057 1/s, is unstable)
    beyond = fold["elevator_deg"] + math.copysign(0.1, fold["elevator_deg"] - start_elevator)
    short = start_elevator + 0.5 * (fold["elevator_deg"] - start_elevator)
    step = (beyond if crosses else short) - start_elevator
    trace, _, _ = fly(study, tmp_path, start_alpha_deg, 60.0, elevator_step_deg=step)
    final = float(np.mean(trace["aero/alpha-deg"][trace["time_s"] > 50]))
    going_up = far > near
    if crosses:  # no equilibrium left on this side: alpha settles beyond the far fold
        assert (final > far) if going_up else (final < far), final
    else:  # still on its own branch
        assert (final < near) if going_up else (final > near), final


def test_cli_prints_the_points_and_writes_json_and_plot(study, tmp_path, capsys, monkeypatch):
    import json

    from sortie.runner.cli import main
    from sortie.runner.cli.status import EXIT_OK
    from sortie.runner.studies import flight_equilibria

    calls = []

    def computed(aircraft, mach, altitude_ft):  # the module's study, not computed again
        calls.append((aircraft, mach, altitude_ft))
        return study

    monkeypatch.setattr(flight_equilibria, "elevator_continuation_study", computed)
    argv = ["elevator-continuation", "f18-harv", "--mach", "0.4", "--altitude-ft", "20000", "--out", str(tmp_path)]
    assert main(argv) == EXIT_OK
    assert calls == [("f18-harv", 0.4, 20000.0)]
    out = capsys.readouterr().out
    assert "throttle 0.7940" in out and out.count("fold") >= 6 and out.count("hopf") >= 5
    saved = json.loads((tmp_path / "elevator-continuation.json").read_text())
    assert len(saved["branches"]) == 2 and saved["branches"][0]["param_name"] == "elevator_rad"
    assert (tmp_path / "elevator-continuation.png").stat().st_size > 10_000


def test_flight_path_angle_of_a_banked_sideslipping_state():
    from sortie.runner.studies.flight_equilibria import flight_path_angle_rad

    # wings level, no sideslip: gamma = theta - alpha
    assert flight_path_angle_rad([2, 0.3, 0, 0, 0, 0, 0, 0.1]) == pytest.approx(-0.2, abs=1e-12)
    # banked 90 deg with 10 deg of sideslip: the sideslip tilts the velocity, alpha only shortens u
    beta, theta = math.radians(10.0), math.radians(5.0)
    expected = math.asin(math.cos(0.3) * math.cos(beta) * math.sin(theta) - math.sin(beta) * math.cos(theta))
    assert flight_path_angle_rad([2, 0.3, beta, 0, 0, 0, math.pi / 2, theta]) == pytest.approx(expected, abs=1e-12)
