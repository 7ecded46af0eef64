"""Flying a linear model with a trace's inputs: does it describe the flight, and why not."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import signal

from sortie.analysis.linear_model import LinearModel
from sortie.analysis.linear_replay import (
    DESCRIBES_FRACTION,
    LEFT_THE_TRIM,
    check_linear_model,
    departure_cause,
    mean_drift_share,
    replay_linear_model,
)

OUTPUTS = {"alpha": "rad", "q": "rad_sec"}
STATES = ("aero/alpha-rad", "velocities/q-rad_sec")
TRIM = {"aero/alpha-rad": 0.05, "velocities/q-rad_sec": 0.0}


def _short_period(omega_rad_s, zeta=0.5, extra=None, coupling=1e-3):
    """A short-period model (alpha, q) driven by the elevator command; ``extra``: an added state
    (name, eigenvalue) coupled into q, like JSBSim's engine speed."""
    # trace -2 zeta omega, determinant omega^2
    a = np.array([[-1.0, 1.0], [-(omega_rad_s**2) + 2 * zeta * omega_rad_s - 1.0, 1.0 - 2 * zeta * omega_rad_s]])
    b = np.array([[-0.1], [-5.0]])
    names, trim = STATES, dict(TRIM)
    if extra is not None:
        name, eigenvalue = extra
        a = np.block([[a, np.zeros((2, 1))], [np.zeros((1, 2)), np.array([[eigenvalue]])]])
        a[1, 2] = coupling
        b = np.vstack([b, [[1.0]]])
        names, trim = names + (name,), trim | {name: 2000.0}
    n = len(names)
    return LinearModel(a, b, np.eye(n), np.zeros((n, 1)), names, ("fcs/elevator-cmd-norm",), names,
                       {"x0": trim})


def _trace(model, duration_s=20.0, dt=0.01):
    time_s = np.arange(0.0, duration_s, dt)
    u = np.where((time_s > 1.0) & (time_s < 2.0), 0.05, 0.0)
    _, y, _ = signal.lsim((model.A, model.B, model.C, model.D), u, time_s)
    columns = {"time_s": time_s, "fcs/elevator-cmd-norm": u}
    for j, name in enumerate(model.output_names):
        columns[name] = y[:, j] + model.condition["x0"][name]
    return pd.DataFrame(columns)


def test_the_model_that_made_the_trace_describes_it():
    model = _short_period(4.0)
    replay = replay_linear_model(model, _trace(model), OUTPUTS)
    assert replay.describes_flight and not replay.reasons
    assert min(replay.fit_fraction.values()) > 0.9999  # the same model, the same first-order hold: only sampling
    assert replay.start_offsets == pytest.approx({name: 0.0 for name in STATES}, abs=1e-12)


def test_another_model_does_not_and_says_so():
    replay = replay_linear_model(_short_period(2.5), _trace(_short_period(4.0)), OUTPUTS)
    assert not replay.describes_flight
    assert min(replay.fit_fraction.values()) < DESCRIBES_FRACTION
    assert "explains only" in replay.reasons[0]


def test_a_trace_that_starts_away_from_the_trim_is_named():
    model = _short_period(4.0)
    trace = _trace(_short_period(2.5))
    trace["aero/alpha-rad"] += 0.01  # half a degree away from the model's trim
    reasons = replay_linear_model(model, trace, OUTPUTS).reasons
    assert any("starts away from the linearization's trim: aero/alpha-rad +0.573 deg" in r for r in reasons)


def test_an_unstable_extra_state_is_the_reason_and_freezing_it_describes_the_flight():
    flown = _short_period(4.0)
    linear = _short_period(4.0, extra=("Rpm0", 0.5))  # the engine speed diverges in the linear model only
    check = check_linear_model(linear, _trace(flown), OUTPUTS)
    assert not check.replay.describes_flight
    assert any("Rpm0 state" in r and "unstable eigenvalue +0.5 1/s" in r for r in check.replay.reasons)
    assert check.frozen_replay.describes_flight
    assert check.reference is not None and check.reference.state_names == STATES
    assert check.reference_name == "linearization with Rpm0 frozen"
    assert check.to_dict()["replay"]["extra_states"] == ["Rpm0"]


def test_an_extra_state_the_rigid_body_does_not_feel_is_named_decoupled():
    # the stock c172p's linearization: its propeller speed (Rpm0) acts on no rigid-body state
    # (2e-11 to 3e-10 per rpm), where the flight's thrust changes 0.26 lbf per rpm
    flown = _short_period(4.0)
    coupled = replay_linear_model(_short_period(4.0, extra=("Rpm0", -0.4)), _trace(flown), OUTPUTS)
    assert coupled.extra_states == ("Rpm0",) and coupled.decoupled_states == ()
    left_out = replay_linear_model(_short_period(4.0, extra=("Rpm0", -0.4), coupling=1e-11), _trace(flown), OUTPUTS)
    assert left_out.describes_flight  # the replay fits: only the structure says the coupling is missing
    assert left_out.decoupled_states == ("Rpm0",)
    assert left_out.to_dict()["decoupled_states"] == ["Rpm0"]


def _trace_from(model, initial, noise_rad=0.0, duration_s=20.0, dt=0.01):
    """``_trace`` started from the perturbation ``initial`` (per state), with white noise on the outputs."""
    time_s = np.arange(0.0, duration_s, dt)
    u = np.where((time_s > 1.0) & (time_s < 2.0), 0.05, 0.0)
    x0 = [initial.get(name, 0.0) for name in model.state_names]
    _, y, _ = signal.lsim((model.A, model.B, model.C, model.D), u, time_s, X0=x0)
    y = y + np.random.default_rng(3).normal(0.0, noise_rad, y.shape)
    columns = {"time_s": time_s, "fcs/elevator-cmd-norm": u}
    for j, name in enumerate(model.output_names):
        columns[name] = y[:, j] + model.condition["x0"][name]
    return pd.DataFrame(columns)


def test_a_small_initial_perturbation_is_recovered_and_not_named():
    model = _short_period(4.0)
    replay = replay_linear_model(model, _trace_from(model, {"aero/alpha-rad": 0.005}), OUTPUTS)
    # the penalty (a tenth of an output's spread over the record per degree) biases 0.29 deg little
    assert replay.initial_state["aero/alpha-rad"] == pytest.approx(0.005, rel=0.05)
    assert replay.large_initial_states == {} and not replay.reasons


def test_a_state_the_outputs_barely_see_is_not_driven_far_to_fit_noise():
    # an extra slow state that moves q by 1e-6 rad/s per unit: unpenalised, the noise alone sets it
    # to hundreds of units (the stock c172p's airspeed: -309 ft/s)
    model = _short_period(4.0, extra=("Rpm0", -0.01), coupling=1e-6)
    replay = replay_linear_model(model, _trace_from(model, {}, noise_rad=1e-4), OUTPUTS)
    assert abs(replay.initial_state["Rpm0"]) < 0.2 * 0.01 * 2000.0  # well inside its scale, 1 % of the trim
    assert replay.large_initial_states == {}


def test_a_trace_that_starts_far_from_the_trim_is_said_to():
    model = _short_period(4.0)
    replay = replay_linear_model(model, _trace_from(model, {"aero/alpha-rad": 0.1}), OUTPUTS)  # 5.7 deg
    assert replay.large_initial_states["aero/alpha-rad"] == pytest.approx(0.1, rel=0.05)
    assert any(r.startswith("the trace does not start at the trim") and "aero/alpha-rad" in r
               for r in replay.reasons)
    assert replay.to_dict()["large_initial_states"] == replay.large_initial_states


def _baseline(model, alpha_drift_rad=0.0, duration_s=20.0, dt=0.01):
    """The flight without inputs: the trim, with the angle of attack drifting linearly by ``alpha_drift_rad``."""
    time_s = np.arange(0.0, duration_s, dt)
    return pd.DataFrame({"time_s": time_s, "fcs/elevator-cmd-norm": np.zeros_like(time_s),
                         "aero/alpha-rad": TRIM["aero/alpha-rad"] + alpha_drift_rad * time_s / time_s[-1],
                         "velocities/q-rad_sec": np.zeros_like(time_s)})


def test_a_flight_that_leaves_its_trim_without_inputs_has_a_reference_only_until_it_does():
    model = _short_period(4.0)
    trace = _trace(model)
    # a drift within a small perturbation (1 deg) leaves the model the reference, its departure recorded
    steady = check_linear_model(model, trace, OUTPUTS, _baseline(model, np.radians(0.5)))
    assert steady.reference is model and steady.departed == () and steady.departs_at_s is None
    assert steady.baseline_departure["aero/alpha-rad"] == pytest.approx(np.radians(0.5))
    assert steady.reference_name == "linearization"
    # beyond it the aircraft does not hold the trim: from the time it goes beyond (2 deg over 20 s: 1 deg at
    # 10 s) the model does not describe the condition the pulse was flown about, and the reason says by how much
    away = check_linear_model(model, trace, OUTPUTS, _baseline(model, np.radians(2.0)))
    assert away.replay.describes_flight and away.reference is model
    assert away.departed == ("aero/alpha-rad",) and away.departs_at_s == pytest.approx(10.0, abs=0.02)
    assert away.reference_name == "linearization until 10 s, where the flight without inputs leaves the trim"
    assert "aero/alpha-rad 2 deg" in away.replay.reasons[-1] and "from 10 s" in away.replay.reasons[-1]
    assert away.to_dict()["departed"] == ["aero/alpha-rad"] and away.to_dict()["departs_at_s"] == away.departs_at_s
    # where no model describes the flight either, the departure names the reference
    broken = check_linear_model(_short_period(9.0), trace, OUTPUTS, _baseline(model, np.radians(2.0)))
    assert broken.reference is None and broken.reference_name == LEFT_THE_TRIM


def _baseline_of(alpha_offset_rad):
    """The flight without inputs over 20 s with the angle of attack off its trim by ``alpha_offset_rad(t)``."""
    time_s = np.arange(0.0, 20.0, 0.01)
    return pd.DataFrame({"time_s": time_s, "aero/alpha-rad": TRIM["aero/alpha-rad"] + alpha_offset_rad(time_s),
                         "velocities/q-rad_sec": np.zeros_like(time_s)})


def test_why_a_flight_leaves_its_trim_is_told_from_its_start_and_the_models_modes():
    stable = _short_period(4.0)
    # 2 deg at a steady rate from t = 0: the trim is not the flight's start
    steady_rate = _baseline_of(lambda t: np.radians(2.0) * t / 20.0)
    cause = departure_cause(stable, steady_rate, ("aero/alpha-rad",))
    assert cause.startswith("it leaves from the first frame (aero/alpha-rad +0.1 deg/s")
    assert "time to double" not in cause
    # 2 deg grown from 1e-4 rad by a mode doubling in 2.3 s, which the model has: its rate at the start is
    # 3e-5 rad/s, 0.03 deg in the record
    growing = _baseline_of(lambda t: 1e-4 * np.expm1(0.3 * t))
    unstable = _short_period(4.0, extra=("propulsion/engine/thrust-lbs", 0.3))
    cause = departure_cause(unstable, growing, ("aero/alpha-rad",))
    assert "first frame" not in cause and "double within the record" in cause and "time to double 2.31 s" in cause
    # the same departure with every mode of the model stable, and no rate at the start: the model leaves it out
    cause = departure_cause(stable, growing, ("aero/alpha-rad",))
    assert cause.startswith("it has no rate of leaving at the start") and "leaves out" in cause
    # and the check says it beside the departure
    away = check_linear_model(stable, _trace(stable), OUTPUTS, steady_rate)
    assert away.departure_cause.startswith("it leaves from the first frame")
    assert away.replay.reasons[-1].endswith("why: " + away.departure_cause)
    assert away.to_dict()["departure_cause"] == away.departure_cause


def test_the_mean_drift_of_a_flight_without_inputs_is_a_share_of_its_start():
    baseline = pd.DataFrame({"time_s": np.arange(5.0), "velocities/vt-fps": [600.0, 599.0, 598.0, 597.0, 596.0]})
    assert mean_drift_share(baseline, "velocities/vt-fps") == pytest.approx(-2.0 / 600.0)
    assert mean_drift_share(baseline, "velocities/mach") is None  # not logged
