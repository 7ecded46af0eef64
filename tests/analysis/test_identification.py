"""Mode identification from traces: analytic (known modes), noise (Cramér–Rao consistency),
self-checks, and the JSBSim cross-check against the linearization."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from scipy import signal
from scipy.linalg import block_diag

from sortie.analysis.identification import identify_modes
from sortie.errors import AnalysisError

LONGITUDINAL_COLUMNS = ["aero/alpha-rad", "velocities/q-rad_sec", "attitude/theta-rad", "velocities/vt-fps"]
LATERAL_COLUMNS = ["aero/beta-rad", "velocities/p-rad_sec", "velocities/r-rad_sec", "attitude/phi-rad"]


def modal_system(complex_modes, real_poles=(), seed=0):
    """A random-output linear system with the given modes (omega_n [rad/s], zeta) and real poles."""
    blocks = [np.array([[-z * w, w * np.sqrt(1 - z * z)], [-w * np.sqrt(1 - z * z), -z * w]]) for w, z in complex_modes]
    blocks += [np.array([[p]]) for p in real_poles]
    a = block_diag(*blocks)
    rng = np.random.default_rng(seed)
    return a, rng.normal(size=(a.shape[0], 1)), rng.normal(size=(4, a.shape[0]))


def synthetic_trace(system, columns, input_column, duration_s=300.0, rate_hz=50.0, pulse=(1.0, 1.0, 0.02),
                    noise=0.0, noise_seed=0):
    """Linear response to a surface pulse with ramps (rate-limited, like JSBSim's actuators)."""
    a, b, c = system
    time_s = np.arange(0.0, duration_s + 1e-9, 1.0 / rate_hz)
    start, width, amplitude = pulse
    ramp = 0.1
    u = amplitude * np.clip(np.minimum((time_s - start) / ramp, (start + width + ramp - time_s) / ramp), 0.0, 1.0)
    _, y, _ = signal.lsim((a, b, c, np.zeros((4, 1))), u, time_s, interp=True)
    if noise:
        y = y + noise * np.std(y, axis=0) * np.random.default_rng(noise_seed).normal(size=y.shape)
    trace = pd.DataFrame(y, columns=columns)
    trace.insert(0, "time_s", time_s)
    trace[input_column] = u
    return trace


SHORT_PERIOD, PHUGOID = (3.0, 0.4), (0.07, 0.05)  # the reference's 4-state example


def test_clean_longitudinal_data_recovers_the_modes_exactly():
    trace = synthetic_trace(modal_system([SHORT_PERIOD, PHUGOID]), LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad")
    (estimate,) = identify_modes(trace)
    assert estimate.axis == "longitudinal"
    for name, (omega_n, zeta) in (("short period", SHORT_PERIOD), ("phugoid", PHUGOID)):
        mode = estimate.mode(name)
        # the model structure is exact: anything above 1e-6 % is a bug (measured: ~1e-10 %)
        np.testing.assert_allclose(mode.omega_n_rad_s, omega_n, rtol=1e-8)
        np.testing.assert_allclose(mode.zeta, zeta, rtol=1e-8)


def test_clean_lateral_data_recovers_dutch_roll_roll_and_spiral():
    system = modal_system([(1.2, 0.15)], real_poles=(-2.5, -0.01), seed=3)
    trace = synthetic_trace(system, LATERAL_COLUMNS, "fcs/aileron-pos-rad", duration_s=200.0)
    (estimate,) = identify_modes(trace)
    assert estimate.axis == "lateral"
    np.testing.assert_allclose(estimate.mode("dutch roll").omega_n_rad_s, 1.2, rtol=1e-8)
    np.testing.assert_allclose(estimate.mode("dutch roll").zeta, 0.15, rtol=1e-8)
    np.testing.assert_allclose(estimate.mode("roll").time_constant_s, 1 / 2.5, rtol=1e-8)
    np.testing.assert_allclose(estimate.mode("spiral").time_constant_s, 100.0, rtol=1e-8)


@pytest.mark.slow
def test_noise_errors_are_consistent_with_the_reported_standard_errors():
    """1 % noise, 20 noise realisations of one system: the scatter of the estimates matches the
    Cramér–Rao bounds (ratio of RMS error to mean reported standard error near 1)."""
    system = modal_system([SHORT_PERIOD, PHUGOID])
    errors, stds = [], []
    for seed in range(20):
        trace = synthetic_trace(system, LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad", noise=0.01, noise_seed=seed)
        (estimate,) = identify_modes(trace)
        sp, ph = estimate.mode("short period"), estimate.mode("phugoid")
        errors.append([sp.omega_n_rad_s - 3.0, sp.zeta - 0.4, ph.omega_n_rad_s - 0.07, ph.zeta - 0.05])
        stds.append([sp.omega_n_std_rad_s, sp.zeta_std, ph.omega_n_std_rad_s, ph.zeta_std])
    ratio = np.sqrt(np.mean(np.square(errors), axis=0)) / np.mean(stds, axis=0)
    # with 20 samples the RMS of a unit-variance error has a ~16 % standard deviation: 0.6..1.5
    # is about +-3 sigma (measured: 1.02, 0.96, 1.22, 0.77)
    assert np.all((ratio > 0.6) & (ratio < 1.5)), ratio
    assert np.all(np.abs(np.mean(errors, axis=0)) < 3 * np.mean(stds, axis=0) / np.sqrt(20) * 1.5)


def test_self_checks_are_reported():
    system = modal_system([SHORT_PERIOD, PHUGOID])
    short = synthetic_trace(system, LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad", duration_s=40.0)
    (estimate,) = identify_modes(short)
    assert any("phugoid: trace too short" in d for d in estimate.diagnostics)

    step = synthetic_trace(system, LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad", pulse=(1.0, 1e6, 0.02))
    (estimate,) = identify_modes(step)
    assert any("surface not back at trim" in d for d in estimate.diagnostics)

    drifting = synthetic_trace(system, LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad", pulse=(10.0, 1.0, 0.02))
    drifting["velocities/vt-fps"] += 3.0 * np.std(drifting["velocities/vt-fps"]) * drifting["time_s"] / 300.0
    (estimate,) = identify_modes(drifting)
    assert any("not in trim before the input" in d for d in estimate.diagnostics)

    late = synthetic_trace(system, LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad", duration_s=60.0, pulse=(57.0, 1.0, 0.02))
    (estimate,) = identify_modes(late)
    assert any("forcing still active" in d for d in estimate.diagnostics)


def test_a_mode_not_in_the_outputs_is_reported_not_excited():
    a, b, c = modal_system([SHORT_PERIOD, PHUGOID])
    c[:, 2:] = 0.0  # the phugoid does not reach any output
    trace = synthetic_trace((a, b, c), LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad", noise=0.01)
    (estimate,) = identify_modes(trace)
    assert not estimate.mode("phugoid").excited
    assert estimate.mode("short period").excited
    assert any("phugoid: not excited" in d for d in estimate.diagnostics)


def test_baseline_drift_is_removed():
    system = modal_system([SHORT_PERIOD, PHUGOID])
    clean = synthetic_trace(system, LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad")
    drift = 0.3 * np.sin(2 * np.pi * clean["time_s"] / 900.0)
    baseline = clean.copy()
    baseline[LONGITUDINAL_COLUMNS] = 0.0
    baseline["fcs/elevator-pos-rad"] = 0.0
    for frame in (clean, baseline):
        frame["velocities/vt-fps"] += drift
    (estimate,) = identify_modes(clean, baseline=baseline)
    np.testing.assert_allclose(estimate.mode("phugoid").zeta, 0.05, rtol=1e-6)


def test_bad_traces_are_clear_errors():
    trace = synthetic_trace(modal_system([SHORT_PERIOD, PHUGOID]), LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad")
    with pytest.raises(AnalysisError, match="no control surface moved"):
        identify_modes(trace.assign(**{"fcs/elevator-pos-rad": 0.0}))
    with pytest.raises(AnalysisError, match="lacks the q signal"):
        identify_modes(trace.drop(columns=["velocities/q-rad_sec"]))
    with pytest.raises(AnalysisError, match="trace too short"):
        identify_modes(trace[trace["time_s"] < 2.5])
    with pytest.raises(AnalysisError, match="not uniformly sampled"):
        identify_modes(trace.drop(index=[100, 101]).reset_index(drop=True))


@pytest.mark.parametrize("rows", [0, 1], ids=["zero-rows", "one-row"])
def test_a_trace_without_samples_is_a_clear_error(rows):
    trace = synthetic_trace(modal_system([SHORT_PERIOD, PHUGOID]), LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad")
    with pytest.raises(AnalysisError, match=f"trace has {rows} samples"):
        identify_modes(trace.iloc[:rows])


@pytest.mark.parametrize("value", [np.inf, -np.inf, np.nan], ids=["inf", "-inf", "nan"])
def test_non_finite_samples_are_a_clear_error(value):
    trace = synthetic_trace(modal_system([SHORT_PERIOD, PHUGOID]), LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad")
    trace.loc[500, "velocities/q-rad_sec"] = value
    with pytest.raises(AnalysisError, match=r"signal 'q': value -?(inf|nan) at sample 500 is not finite"):
        identify_modes(trace)


def test_data_from_outside_the_simulator(tmp_path):
    """A flight-test style CSV (degrees, knots, another rate) goes through the same API."""
    trace = synthetic_trace(modal_system([SHORT_PERIOD, PHUGOID]), LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad",
                            rate_hz=25.0)
    flight_test = pd.DataFrame({
        "time_s": trace["time_s"],
        "fcs/elevator-pos-deg": np.degrees(trace["fcs/elevator-pos-rad"]),
        "aero/alpha-deg": np.degrees(trace["aero/alpha-rad"]),
        "velocities/q-rad_sec": trace["velocities/q-rad_sec"],
        "attitude/theta-deg": np.degrees(trace["attitude/theta-rad"]),
        "velocities/vt-fps": trace["velocities/vt-fps"],
    })
    flight_test.to_csv(tmp_path / "flight.csv", index=False)
    (estimate,) = identify_modes(pd.read_csv(tmp_path / "flight.csv"))
    # the CSV keeps 15-17 significant digits: the modes come back to 1e-6
    np.testing.assert_allclose(estimate.mode("short period").omega_n_rad_s, 3.0, rtol=1e-6)
    np.testing.assert_allclose(estimate.mode("phugoid").zeta, 0.05, rtol=1e-6)


def closed_loop_trace(gain=0.3, duration_s=120.0, rate_hz=50.0):
    """A lateral system whose rudder is its pedal command plus ``gain`` times the yaw-rate output."""
    a, b, c = modal_system([(1.5, 0.1)], real_poles=(-1.2, -0.02), seed=5)
    c_r = c[2:3]  # the yaw-rate row (the third lateral output)
    closed = a + gain * b @ c_r
    time_s = np.arange(0.0, duration_s + 1e-9, 1.0 / rate_hz)
    command = 0.02 * np.clip(np.minimum((time_s - 1.0) / 0.1, (2.1 - time_s) / 0.1), 0.0, 1.0)
    _, y, _ = signal.lsim((closed, b, c, np.zeros((4, 1))), command, time_s, interp=True)
    trace = pd.DataFrame(y, columns=LATERAL_COLUMNS)
    trace.insert(0, "time_s", time_s)
    trace["fcs/rudder-cmd-norm"] = command
    trace["fcs/rudder-pos-rad"] = command + gain * y[:, 2]
    return trace, np.linalg.eigvals(a), np.linalg.eigvals(closed)


def _dutch_roll(poles):
    pole = next(p for p in poles if p.imag > 0)
    return abs(pole), -pole.real / abs(pole)


def test_feedback_is_found_and_the_pilot_command_gives_the_closed_loop_modes():
    trace, _, closed = closed_loop_trace()
    (estimate,) = identify_modes(trace)
    (loop,) = estimate.feedback
    assert loop.channel == "rudder" and loop.follows == "r" and loop.r_squared > 0.999
    assert estimate.input_columns == {"rudder": "fcs/rudder-cmd-norm"}
    omega_n, zeta = _dutch_roll(closed)
    np.testing.assert_allclose(estimate.mode("dutch roll").omega_n_rad_s, omega_n, rtol=1e-6)
    np.testing.assert_allclose(estimate.mode("dutch roll").zeta, zeta, rtol=1e-6)
    assert not any(m.flags for m in estimate.modes)


def test_bare_airframe_from_a_surface_moved_mostly_by_feedback_is_flagged():
    """Started from the closed-loop free response, the fit lands in a local minimum (measured: it
    explains 85 % of r); the report warns and every mode is flagged, without error bars."""
    trace, _, _ = closed_loop_trace()
    (estimate,) = identify_modes(trace, inputs="bare-airframe")
    assert estimate.input_columns == {"rudder": "fcs/rudder-pos-rad"} and estimate.identifies == "bare-airframe"
    assert any("correlated with the outputs" in d for d in estimate.diagnostics)
    for mode in estimate.modes:
        assert any("no independent excitation" in f for f in mode.flags), mode.flags
        assert mode.omega_n_std_rad_s is None and mode.time_constant_std_s is None


def test_the_surface_alone_is_used_when_no_feedback_moves_it():
    trace, _, _ = closed_loop_trace(gain=0.0)
    (estimate,) = identify_modes(trace)
    assert estimate.feedback == () and estimate.input_columns == {"rudder": "fcs/rudder-pos-rad"}


def test_noise_residuals_are_white_and_unflagged():
    trace = synthetic_trace(modal_system([SHORT_PERIOD, PHUGOID]), LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad",
                            noise=0.01, noise_seed=1)
    (estimate,) = identify_modes(trace)
    tests = estimate.residual_tests
    assert tests.white and max(tests.autocorrelation_outside.values()) < 0.15  # about 5 % of lags by chance
    assert max(tests.input_correlation_max.values()) < 0.1 and not tests.input_paths_missing()
    assert all(not m.flags and m.omega_n_std_rad_s > 0 for m in estimate.modes)
    data = estimate.to_dict()
    assert data["residual_tests"]["white_band"] == pytest.approx(1.96 / np.sqrt(len(trace) - 0), rel=0.01)
    assert "coloured residuals" in data["standard_errors"] and "model-structure" in data["standard_errors"]
    # the ERA starting poles in the one complex form every JSON holds
    assert data["era_start"] == [{"real": z.real, "imag": z.imag} for z in estimate.era_start] and data["era_start"]
    # white residuals hold no model error: the structure part of the standard errors is nil
    for mode in estimate.modes:
        assert mode.structure_std == {"omega_n_rad_s": 0.0, "zeta": 0.0}, mode.structure_std


def test_a_model_structure_error_lies_within_the_standard_errors():
    """Noise-free data from a system with a third mode the fit does not have (a real lag at
    -1.5 1/s in every output, as an engine or actuator adds): the short period comes out 1.6 %
    fast. The Cramér–Rao part alone puts that at 28 standard errors (measured); the standard
    errors, which hold the bound on a structure error as large as the residual, at 0.5."""
    a, b, c = modal_system([SHORT_PERIOD, PHUGOID])
    a_lag = block_diag(a, [[-1.5]])
    b_lag = np.vstack([b, [[1.0]]])
    c_lag = np.hstack([c, 0.1 * np.abs(c).mean() * np.random.default_rng(7).normal(size=(4, 1))])
    trace = synthetic_trace((a_lag, b_lag, c_lag), LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad")
    (estimate,) = identify_modes(trace)
    short_period = estimate.mode("short period")
    assert not short_period.flags
    for quantity, truth, std in (("omega_n_rad_s", SHORT_PERIOD[0], short_period.omega_n_std_rad_s),
                                 ("zeta", SHORT_PERIOD[1], short_period.zeta_std)):
        error = abs(getattr(short_period, quantity) - truth)
        statistical = np.sqrt(std**2 - short_period.structure_std[quantity] ** 2)
        assert error > 10 * statistical, (quantity, error, statistical)
        assert error < 3 * std, (quantity, error, std)


def test_a_mode_that_depends_on_the_outputs_is_flagged_without_error_bars():
    """q corrupted by the input's integral (no mode of the model makes it): the short period
    absorbs it, and comes back (3 rad/s) when q is left out of the fit."""
    system = modal_system([SHORT_PERIOD, PHUGOID])
    trace = synthetic_trace(system, LONGITUDINAL_COLUMNS, "fcs/elevator-pos-rad", pulse=(1.0, 20.0, 0.02))
    ramp = np.cumsum(trace["fcs/elevator-pos-rad"].to_numpy()) / 50.0  # the input's integral, not a mode
    trace["velocities/q-rad_sec"] += 5.0 * np.std(trace["velocities/q-rad_sec"]) * ramp / np.ptp(ramp)
    (estimate,) = identify_modes(trace)
    short_period = estimate.mode("short period")
    assert any(f.startswith("depends on the outputs: without q") for f in short_period.flags), short_period.flags
    assert short_period.omega_n_std_rad_s is None and short_period.zeta_std is None


def test_a_pole_left_at_its_fallback_start_is_flagged_not_identified():
    """A fit that never moved a pole from the guess used where ERA found none (seen on a noisy
    rudder_kick trace: a Dutch roll of exactly sqrt(5) rad/s, zeta 1/sqrt(5), a 5e-7 bar) is flagged."""
    from sortie.analysis.identification import FALLBACK_STARTS, ModeFit, _flagged

    start = FALLBACK_STARTS[("complex", True)]
    left = ModeFit(name="dutch roll", kind="complex", eigenvalue_real=start.real, eigenvalue_imag=start.imag,
                   omega_n_rad_s=abs(start), omega_n_std_rad_s=5e-7, zeta=-start.real / abs(start), zeta_std=1e-7)
    flagged = _flagged(left, start, [], {})
    assert any(f.startswith("not identified: the fit left the pole at its fallback starting guess") for f in flagged.flags)
    assert flagged.omega_n_std_rad_s is None  # a flagged mode keeps no error bars
    moved = replace(left, eigenvalue_real=-0.9)
    assert _flagged(moved, start, [], {}).flags == ()
    era_found = complex(-0.5139, 1.55)  # a start ERA found: a fit that keeps it (noise-free data) is not flagged
    kept = replace(left, eigenvalue_real=era_found.real, eigenvalue_imag=era_found.imag)
    assert _flagged(kept, era_found, [], {}).flags == ()


def test_a_mode_beyond_the_nyquist_frequency_is_flagged_not_identified():
    """A fit started on the wrong mode can land on an alias (the c172p logged at 10 Hz: a short period
    of 120.46 rad/s, unflagged, with a bar): beyond pi / dt it is flagged and keeps no bar."""
    from sortie.analysis.identification import ModeFit, _flag_unresolved

    dt = 0.1  # 10 Hz: Nyquist 31.4 rad/s
    alias = ModeFit(name="short period", kind="complex", eigenvalue_real=-2.0, eigenvalue_imag=120.46,
                    omega_n_rad_s=120.48, omega_n_std_rad_s=0.01, zeta=0.0166, zeta_std=0.001)
    flagged = _flag_unresolved(alias, dt)
    assert any(f.startswith("not identified: its frequency 120.5 rad/s lies beyond the Nyquist frequency of "
                            "the 10-Hz samples (31.42 rad/s)") for f in flagged.flags), flagged.flags
    assert flagged.omega_n_std_rad_s is None
    resolved = replace(alias, eigenvalue_imag=3.0, omega_n_rad_s=3.6)
    assert _flag_unresolved(resolved, dt).flags == ()
    fast_roll = ModeFit(name="roll", kind="real", eigenvalue_real=-40.0, eigenvalue_imag=0.0,
                        time_constant_s=0.025, time_constant_std_s=0.001)
    assert _flag_unresolved(fast_roll, dt).flags[0].startswith("not identified: its rate 40 1/s is faster than")
    assert _flag_unresolved(fast_roll, 0.01).flags == ()  # at 100 Hz it is resolved


def test_the_roll_slot_starts_on_a_real_pole_not_on_the_dutch_rolls_lower_one():
    """ERA's poles come in conjugate pairs; the lower pole of the Dutch roll (imaginary part negative)
    once passed as 'not oscillatory' and, faster than the roll, became the roll slot's start: on the
    f15's rudder pulse the roll converged to 33.7 +- 11 s against 0.30 s, unflagged."""
    from sortie.analysis.identification import _era_start

    dt = 1.0 / 60.0
    time_s = np.arange(0.0, 60.0, dt)
    dutch_roll, roll, spiral = complex(-0.30, 2.52), -2.15, -0.026  # the f15's, |dutch roll| > |roll|
    modes = [np.exp(dutch_roll * time_s).real, np.exp(dutch_roll * time_s).imag, np.exp(roll * time_s),
             np.exp(spiral * time_s)]
    mixing = np.array([[1.0, 0.3, 0.2, 0.1], [0.5, -1.0, 1.0, 0.2], [0.8, 0.4, -0.3, 0.5], [0.2, 0.6, 0.7, 1.0]])
    y = np.column_stack(modes) @ mixing
    start = _era_start(y, dt, 0, ["complex", "real", "real"], False)
    assert start[0] == pytest.approx(dutch_roll, rel=1e-3)
    assert start[1] == pytest.approx(roll, rel=1e-3) and start[1].imag == 0.0
    assert start[2].real == pytest.approx(spiral, rel=1e-2)


def test_dependent_basis_columns_are_dropped_smoothly():
    """Two inputs of one shape make a mode's responses to them one column twice: the projection must be
    that on the independent columns, and move smoothly with them (pivoted QR's rank flipped at machine
    precision: rudder_kick.xml's sensitivities 40-260 times apart at two finite-difference steps)."""
    from sortie.analysis.identification import _project

    rng = np.random.default_rng(3)
    time_s = np.linspace(0.0, 10.0, 800)
    independent = np.column_stack([np.exp(-0.5 * time_s) * np.cos(2 * time_s), np.exp(-time_s), np.ones_like(time_s)])
    y = independent @ rng.normal(size=(3, 2)) + 0.01 * rng.normal(size=(800, 2))
    expected = y - independent @ np.linalg.lstsq(independent, y, rcond=None)[0]
    for scale in (1.0, 1.0 + 1e-9, 1.0 - 1e-9):
        dependent = np.column_stack([independent, 0.7 * scale * independent[:, :2]])  # a second input's responses
        np.testing.assert_allclose(_project(dependent, y), expected, atol=1e-12)


def test_a_fit_stalled_on_a_fallback_pole_flags_every_mode():
    """A pole left on its fallback start while carrying a large part of the response (the data would have
    moved it): no pole of that fit is where the data put it, so every mode is flagged."""
    from sortie.analysis.identification import FALLBACK_STARTS, ModeFit, _flag_stalled

    start = FALLBACK_STARTS[("complex", True)]
    stuck = ModeFit(name="dutch roll", kind="complex", eigenvalue_real=start.real, eigenvalue_imag=start.imag,
                    amplitude=4947.0)
    roll = ModeFit(name="roll", kind="real", eigenvalue_real=-0.76, eigenvalue_imag=0.0, time_constant_s=1.31,
                   time_constant_std_s=2e-6, amplitude=5817.0)
    flagged = _flag_stalled([stuck, roll], [start, complex(-0.76, 0.0)])
    assert all(any(f.startswith("the fit stalled: the dutch roll carries") for f in m.flags) for m in flagged)
    assert flagged[1].time_constant_std_s is None
    quiet = replace(stuck, amplitude=3.0)  # a fallback pole the data has nothing for: only it is not identified
    assert _flag_stalled([quiet, roll], [start, complex(-0.76, 0.0)])[1].flags == ()
