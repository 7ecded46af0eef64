"""Take-off and landing distances (lab manual, experiment 7): measurements on synthetic traces with
known answers, the manual's formulas against hand computation and their W^2 and 1/rho^2 scaling,
the power-law fit and the scaling plot."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose
from scipy.stats import linregress

from sortie.analysis.field_performance import (
    average_speed_mps,
    fit_power_law,
    landing_estimate,
    measure_landing,
    measure_takeoff,
    plot_scaling,
    stall_speed_mps,
    takeoff_estimate,
)
from sortie.errors import AnalysisError

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
FT = 0.3048  # [m/ft], also [m/s per ft/s]
KT = 1852.0 / 3600.0  # [m/s per kt]
DT = 0.02  # sample interval of the synthetic traces [s]
# Distances are quadratic in time during constant acceleration; linear interpolation between
# samples is then off by at most a dt^2 / 8 = 1e-4 m for a = 2 m/s^2: 1e-3 m is a tight tolerance.
DIST_ATOL_M = 1e-3
WOW = ("gear/unit/WOW", "gear/unit[1]/WOW", "gear/unit[2]/WOW")
AGL = ("gear/unit/AGL-ft", "gear/unit[1]/AGL-ft", "gear/unit[2]/AGL-ft")


def _frame(t, nose_raw_ft, left_raw_ft, right_raw_ft, distance_m, vt_mps, vg_mps, clip=True) -> pd.DataFrame:
    """A trace in JSBSim's columns; a wheel is on the ground when its raw height is <= 0, and its
    AGL-ft is clipped at 0 like JSBSim's (unless ``clip`` is False)."""
    columns = {"time_s": t}
    for wow, agl, raw in zip(WOW, AGL, (nose_raw_ft, left_raw_ft, right_raw_ft)):
        columns[wow] = (raw <= 0).astype(float)
        columns[agl] = np.maximum(raw, 0.0) if clip else raw
    columns["position/distance-from-start-mag-mt"] = distance_m
    columns["velocities/vt-fps"] = vt_mps / FT
    columns["velocities/vg-fps"] = vg_mps / FT
    return pd.DataFrame(columns)


def takeoff_trace(*, t_release=1.0, s0_m=3.0, accel=2.0, tau_lo=20.013, climb_fps=10.0, wind_mps=5.0,
                  t_end=40.0, tau_rotate=14.0, bounces=(), clip=True) -> pd.DataFrame:
    """Held on the brakes until ``t_release``, then a constant-acceleration roll s = a tau^2 / 2 that
    goes on after lift-off (at tau_lo) while the main wheels climb at ``climb_fps``. The nose wheel
    leaves at ``tau_rotate`` and stays 1.5 ft above the mains. ``bounces``: (start, end, peak ft)
    airborne humps of every wheel before the lift-off."""
    t = np.arange(0.0, t_end + DT / 2, DT)
    tau = np.clip(t - t_release, 0.0, None)
    main = climb_fps * (tau - tau_lo)
    for start, end, peak in bounces:
        window = (tau > start) & (tau < end)
        main[window] = 4 * peak * (tau[window] - start) * (end - tau[window]) / (end - start) ** 2
    nose = np.where(tau < tau_rotate, -1.0, np.maximum(main, 0.0) + 1.5 * np.clip(tau - tau_rotate, 0.0, 1.0))
    ground_speed = accel * tau
    return _frame(t, nose, main, main.copy(), s0_m + accel * tau ** 2 / 2, ground_speed + wind_mps, ground_speed,
                  clip=clip)


def landing_trace(*, t_td=20.011, sink_fps=5.0, vg0=30.0, wind_mps=5.0, decel=2.0, brake_delay_s=0.5,
                  s_td_m=700.0, t_end=60.0, bounce=None) -> pd.DataFrame:
    """A steady descent at ``sink_fps`` and ``vg0`` until the left main touches down at ``t_td``
    (right main 0.3 s later, nose 1.5 s later), brakes from ``t_td + brake_delay_s`` at a constant
    ``decel`` to a stop. ``bounce``: (start, end, peak ft) after touchdown, every wheel airborne."""
    t = np.arange(0.0, t_end + DT / 2, DT)
    tau = t - t_td
    left = -sink_fps * tau
    right = -sink_fps * (tau - 0.3)
    nose = -sink_fps * (tau - 1.5)
    if bounce is not None:
        start, end, peak = bounce
        window = (tau > start) & (tau < end)
        hump = 4 * peak * (tau[window] - start) * (end - tau[window]) / (end - start) ** 2
        left[window], right[window] = hump, hump
        nose[window] = np.maximum(nose[window], hump + 0.5)
    braking = np.clip(tau - brake_delay_s, 0.0, vg0 / decel)
    ground_speed = np.where(tau < brake_delay_s, vg0, vg0 - decel * braking)
    distance = s_td_m + vg0 * np.minimum(tau, brake_delay_s) + vg0 * braking - decel * braking ** 2 / 2
    return _frame(t, nose, left, right, distance, ground_speed + wind_mps, ground_speed)


# ---------------------------------------------------------------------------------------------
# take-off


def test_takeoff_measures_the_known_roll_speed_and_obstacle_distances():
    a, tau_lo, climb = 2.0, 20.013, 10.0
    result = measure_takeoff(takeoff_trace(accel=a, tau_lo=tau_lo, climb_fps=climb), brake_release_s=1.0)
    assert_allclose(result.liftoff_time_s, tau_lo, atol=1e-9)  # linear climb: the extension is exact
    assert_allclose(result.ground_roll_m, a * tau_lo ** 2 / 2, atol=DIST_ATOL_M)  # from brake release, not 0
    assert_allclose(result.liftoff_speed_mps, a * tau_lo + 5.0, atol=1e-9)  # true airspeed (5 m/s headwind)
    assert result.bounce_count == 0
    assert result.heights_not_cleared_ft == ()
    assert list(result.distance_to_clear_m) == [35.0, 50.0]
    for height in (35.0, 50.0):
        tau_h = tau_lo + height / climb
        assert_allclose(result.time_to_clear_s[height], tau_h, atol=1e-9)
        assert_allclose(result.distance_to_clear_m[height], a * tau_h ** 2 / 2, atol=DIST_ATOL_M)
        assert_allclose(result.air_distance_m(height), a * (tau_h ** 2 - tau_lo ** 2) / 2, atol=2 * DIST_ATOL_M)


def test_takeoff_brake_release_between_samples():
    result = measure_takeoff(takeoff_trace(t_release=1.005), brake_release_s=1.005)
    assert_allclose(result.liftoff_time_s, 20.013, atol=1e-9)
    assert_allclose(result.ground_roll_m, 2.0 * 20.013 ** 2 / 2, atol=DIST_ATOL_M)


def test_takeoff_trace_recorded_from_the_first_step_after_brake_release_at_zero():
    trace = takeoff_trace(t_release=0.0).iloc[1:]  # first sample at t = DT, as a runner may record
    result = measure_takeoff(trace, brake_release_s=0.0)
    assert_allclose(result.liftoff_time_s, 20.013, atol=1e-9)
    assert_allclose(result.ground_roll_m, 20.013 ** 2, atol=DIST_ATOL_M)
    with pytest.raises(AnalysisError, match="outside the trace"):
        measure_takeoff(trace, brake_release_s=-DT)  # two sample intervals before the first sample


def test_takeoff_bounce_is_not_the_liftoff():
    trace = takeoff_trace(tau_lo=20.013, bounces=[(16.005, 16.607, 0.8)])
    result = measure_takeoff(trace, brake_release_s=1.0)
    assert result.bounce_count == 1
    assert_allclose(result.liftoff_time_s, 20.013, atol=1e-9)  # the bounce left the ground at 16 s
    assert_allclose(result.ground_roll_m, 20.013 ** 2, atol=DIST_ATOL_M)


def test_takeoff_with_unclipped_negative_heights_interpolates_across_the_change():
    result = measure_takeoff(takeoff_trace(clip=False), brake_release_s=1.0)
    assert_allclose(result.liftoff_time_s, 20.013, atol=1e-9)


def test_takeoff_matches_the_manual_estimate_under_its_own_assumptions():
    # Constant net force F from brake release to V_LO = 1.2 V_stall: a = F g / W and
    # S_LO = V_LO^2 / (2 a), which is the manual's 1.44 W^2 / (g rho S C_Lmax F).
    estimate = takeoff_estimate(10000.0, 1.25, 16.0, 1.6, thrust_n=2000.0, drag_n=300.0, lift_n=1000.0,
                                rolling_friction=0.02, g=10.0)
    accel = estimate.net_force_n * estimate.g / estimate.weight_n
    tau_lo = estimate.liftoff_speed_mps / accel
    result = measure_takeoff(takeoff_trace(accel=accel, tau_lo=tau_lo, wind_mps=0.0), brake_release_s=1.0)
    assert_allclose(result.ground_roll_m, estimate.ground_roll_m, rtol=1e-5)
    assert_allclose(result.liftoff_speed_mps, estimate.liftoff_speed_mps, rtol=1e-9)


def test_takeoff_that_stops_climbing_below_50_ft_reports_35_ft_and_nan():
    trace = takeoff_trace(t_end=1.0 + 20.013 + 4.0)  # ends at 40 ft
    result = measure_takeoff(trace, brake_release_s=1.0)
    assert result.heights_not_cleared_ft == (50.0,)
    assert math.isnan(result.distance_to_clear_m[50.0]) and math.isnan(result.time_to_clear_s[50.0])
    assert_allclose(result.distance_to_clear_m[35.0], (20.013 + 3.5) ** 2, atol=DIST_ATOL_M)
    assert_allclose(result.ground_roll_m, 20.013 ** 2, atol=DIST_ATOL_M)
    data = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert data["distance_to_clear_m"]["50.0"] is None
    assert data["heights_not_cleared_ft"] == [50.0]
    with pytest.raises(AnalysisError, match="never clears 50 ft"):
        measure_takeoff(trace, brake_release_s=1.0, require_heights=True)


def test_takeoff_custom_heights_and_column_names():
    trace = takeoff_trace().rename(columns=lambda c: c.replace("/", "_"))
    result = measure_takeoff(trace, 1.0, (10.0,), wow_columns=[w.replace("/", "_") for w in WOW],
                             agl_columns=[h.replace("/", "_") for h in AGL],
                             distance_column="position_distance-from-start-mag-mt",
                             airspeed_column="velocities_vt-fps")
    assert_allclose(result.time_to_clear_s[10.0], 21.013, atol=1e-9)


@pytest.mark.parametrize("column", ["gear/unit[2]/WOW", "gear/unit/AGL-ft", "position/distance-from-start-mag-mt",
                                    "velocities/vt-fps", "time_s"])
def test_takeoff_missing_column_is_named(column):
    with pytest.raises(AnalysisError, match=column.replace("[", r"\[").replace("]", r"\]")):
        measure_takeoff(takeoff_trace().drop(columns=column), brake_release_s=1.0)


@pytest.mark.parametrize("kwargs, brake_release_s, match", [
    pytest.param({"t_end": 15.0}, 1.0, "never lifts off", id="still-rolling"),
    pytest.param({"t_end": 18.0, "bounces": [(10.0, 10.6, 0.5)]}, 1.0, "never lifts off", id="ends-after-a-bounce"),
    pytest.param({}, 30.0, "no wheel is on the ground at brake release", id="released-in-the-air"),
    pytest.param({}, 100.0, "outside the trace", id="release-after-the-trace"),
], )
def test_takeoff_errors(kwargs, brake_release_s, match):
    with pytest.raises(AnalysisError, match=match):
        measure_takeoff(takeoff_trace(**kwargs), brake_release_s=brake_release_s)


def test_takeoff_rejects_a_distance_that_runs_back():
    trace = takeoff_trace()
    trace["position/distance-from-start-mag-mt"] = (trace["position/distance-from-start-mag-mt"] - 200.0).abs()
    with pytest.raises(AnalysisError, match="decreases"):
        measure_takeoff(trace, brake_release_s=1.0)


def test_takeoff_rejects_time_that_does_not_increase():
    trace = takeoff_trace()
    trace.loc[10, "time_s"] = trace.loc[9, "time_s"]
    with pytest.raises(AnalysisError, match="increase"):
        measure_takeoff(trace, brake_release_s=1.0)


# ---------------------------------------------------------------------------------------------
# landing


def _roll_to(speed_mps, vg0=30.0, decel=2.0, brake_delay_s=0.5):
    tau = (vg0 - speed_mps) / decel
    return tau + brake_delay_s, vg0 * brake_delay_s + vg0 * tau - decel * tau ** 2 / 2


@pytest.mark.parametrize("stop_kts", [1.0, 5.0], ids=["1kt", "5kt"])
def test_landing_measures_air_distance_touchdown_and_roll(stop_kts):
    t_td = 20.011
    result = measure_landing(landing_trace(t_td=t_td), stop_speed_kts=stop_kts)
    stop_after_s, roll_m = _roll_to(stop_kts * KT)
    assert_allclose(result.touchdown_time_s, t_td, atol=1e-9)  # left main first; linear descent: exact
    assert_allclose(result.obstacle_time_s, t_td - 10.0, atol=1e-9)  # 50 ft at 5 ft/s
    assert_allclose(result.air_distance_m, 300.0, atol=1e-9)  # 10 s at 30 m/s
    assert_allclose(result.touchdown_speed_mps, 35.0, atol=1e-9)  # true airspeed, 5 m/s headwind
    assert_allclose(result.touchdown_ground_speed_mps, 30.0, atol=1e-9)
    assert result.stopped
    assert_allclose(result.stop_time_s, t_td + stop_after_s, atol=1e-9)  # ground speed linear in time
    assert_allclose(result.ground_roll_m, roll_m, atol=DIST_ATOL_M)
    assert_allclose(result.total_distance_m, 300.0 + roll_m, atol=DIST_ATOL_M)
    assert result.bounce_count == 0


def test_landing_air_distance_starts_at_the_last_descent_through_the_obstacle_height():
    # the approach dips to 40 ft and climbs back to 70 ft before its final descent
    trace = landing_trace()
    t = trace["time_s"].to_numpy()
    early = t < 6.0
    dip = np.where(t < 3.0, 70.0 - 10.0 * t, 40.0 + 10.0 * (t - 3.0))[early]
    for offset, column in zip((7.5, 0.0, 1.5), AGL):  # nose, left and right main as in landing_trace
        trace.loc[early, column] = dip + offset
    result = measure_landing(trace)
    assert_allclose(result.obstacle_time_s, 20.011 - 10.0, atol=1e-9)
    assert_allclose(result.air_distance_m, 300.0, atol=1e-9)


def test_landing_bounce_keeps_the_first_touchdown():
    result = measure_landing(landing_trace(bounce=(0.4, 1.0, 1.0)))
    assert result.bounce_count == 1
    assert_allclose(result.touchdown_time_s, 20.011, atol=1e-9)
    assert_allclose(result.ground_roll_m, _roll_to(KT)[1], atol=DIST_ATOL_M)


def test_landing_trace_that_ends_before_the_stop():
    t_td = 20.011
    trace = landing_trace(t_td=t_td, t_end=t_td + 5.0)
    result = measure_landing(trace)
    assert not result.stopped
    assert math.isnan(result.ground_roll_m) and math.isnan(result.total_distance_m) and math.isnan(result.stop_time_s)
    assert_allclose(result.air_distance_m, 300.0, atol=1e-9)
    braking = trace["time_s"].iloc[-1] - t_td - 0.5
    assert_allclose(result.roll_distance_at_trace_end_m, 15.0 + 30.0 * braking - braking ** 2, atol=DIST_ATOL_M)
    data = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert data["ground_roll_m"] is None and data["stopped"] is False


@pytest.mark.parametrize("kwargs, trace_kwargs, match", [
    pytest.param({"obstacle_height_ft": 200.0}, {}, "never at 200 ft", id="below-the-obstacle"),
    pytest.param({}, {"t_end": 19.0}, "no main wheel touches down", id="no-touchdown"),
    pytest.param({"stop_speed_kts": 0.0}, {}, "stop_speed_kts", id="zero-stop-speed"),
])
def test_landing_errors(kwargs, trace_kwargs, match):
    with pytest.raises(AnalysisError, match=match):
        measure_landing(landing_trace(**trace_kwargs), **kwargs)


def test_landing_needs_the_ground_speed():
    with pytest.raises(AnalysisError, match="velocities/vg-fps"):
        measure_landing(landing_trace().drop(columns="velocities/vg-fps"))


# ---------------------------------------------------------------------------------------------
# the manual's estimates (round numbers: rho S C_Lmax = 1.25 * 16 * 1.6 = 32, V_stall = 25 m/s)


def test_stall_and_average_speed():
    assert_allclose(stall_speed_mps(10000.0, 1.25, 16.0, 1.6), 25.0, rtol=1e-15)
    assert_allclose(average_speed_mps(30.0), 21.0, rtol=1e-15)


def test_takeoff_estimate_by_hand():
    result = takeoff_estimate(10000.0, 1.25, 16.0, 1.6, thrust_n=2000.0, drag_n=300.0, lift_n=1000.0,
                              rolling_friction=0.02, g=10.0)
    # F = 2000 - 300 - 0.02 * 9000 = 1520 N; S_LO = 1.44e8 / (10 * 32 * 1520) = 9e6 / 30400
    assert_allclose([result.stall_speed_mps, result.liftoff_speed_mps, result.average_speed_mps], [25.0, 30.0, 21.0],
                    rtol=1e-14)
    assert_allclose(result.net_force_n, 1520.0, rtol=1e-15)
    assert_allclose(result.ground_roll_m, 296.05263157894737, rtol=1e-13)
    assert (result.weight_n, result.thrust_n, result.drag_n, result.lift_n, result.rolling_friction, result.g) == \
        (10000.0, 2000.0, 300.0, 1000.0, 0.02, 10.0)
    standard = takeoff_estimate(10000.0, 1.25, 16.0, 1.6, 2000.0, 300.0, 1000.0, 0.02)
    assert_allclose(standard.ground_roll_m * 9.80665, result.ground_roll_m * 10.0, rtol=1e-13)
    assert json.loads(json.dumps(result.to_dict(), allow_nan=False))["ground_roll_m"] == result.ground_roll_m


def test_landing_estimate_by_hand():
    result = landing_estimate(10000.0, 1.25, 16.0, 1.6, reverse_thrust_n=500.0, drag_n=400.0, lift_n=1000.0,
                              braking_friction=0.4, g=10.0)
    # F = 500 + 400 + 0.4 * 9000 = 4500 N; S_L = 1.69e8 / (10 * 32 * 4500) = 1.69e8 / 1.44e6
    assert_allclose([result.touchdown_speed_mps, result.average_speed_mps], [32.5, 22.75], rtol=1e-14)
    assert_allclose(result.decelerating_force_n, 4500.0, rtol=1e-15)
    assert_allclose(result.ground_roll_m, 117.36111111111111, rtol=1e-13)
    assert result.reverse_thrust_n == 500.0 and result.braking_friction == 0.4


def test_takeoff_distance_scales_as_weight_squared_at_a_fixed_net_force():
    weights = np.array([8000.0, 10000.0, 12000.0, 16000.0])
    # lift raised with the weight so that W - L, and so the net force, stay the same
    rolls = [takeoff_estimate(w, 1.25, 16.0, 1.6, 2000.0, 300.0, w - 9000.0, 0.02).ground_roll_m for w in weights]
    assert_allclose(rolls[3] / rolls[0], 4.0, rtol=1e-13)
    assert_allclose(fit_power_law(weights, rolls).exponent, 2.0, rtol=1e-12)
    landings = [landing_estimate(w, 1.25, 16.0, 1.6, 500.0, 400.0, w - 9000.0, 0.4).ground_roll_m for w in weights]
    assert_allclose(fit_power_law(weights, landings).exponent, 2.0, rtol=1e-12)


def test_takeoff_distance_scales_as_inverse_density_squared_when_the_net_force_scales_with_density():
    densities = np.array([0.7, 0.9, 1.0, 1.225])
    # T, D and mu_r (W - L) all proportional to rho: the net force is proportional to rho
    rolls = [takeoff_estimate(10000.0, rho, 16.0, 1.6, 2000.0 * rho, 300.0 * rho, 10000.0 - 9000.0 * rho, 0.02)
             .ground_roll_m for rho in densities]
    assert_allclose(rolls[1] / rolls[2], 0.9 ** -2, rtol=1e-13)
    assert_allclose(fit_power_law(densities, rolls).exponent, -2.0, rtol=1e-12)


@pytest.mark.parametrize("function, args, match", [
    pytest.param(takeoff_estimate, (10000.0, 1.25, 16.0, 1.6, 400.0, 300.0, 1000.0, 0.02), "cannot take off",
                 id="takeoff-net-force-negative"),
    pytest.param(takeoff_estimate, (10000.0, 1.25, 16.0, 1.6, 480.0, 300.0, 1000.0, 0.02), "cannot take off",
                 id="takeoff-net-force-zero"),
    pytest.param(landing_estimate, (10000.0, 1.25, 16.0, 1.6, -400.0, 400.0, 1000.0, 0.0), "would not stop",
                 id="landing-force-zero"),
    pytest.param(takeoff_estimate, (0.0, 1.25, 16.0, 1.6, 2000.0, 300.0, 1000.0, 0.02), "weight_n",
                 id="zero-weight"),
    pytest.param(takeoff_estimate, (10000.0, 1.25, 16.0, 1.6, 2000.0, 300.0, 1000.0, -0.1), "rolling_friction",
                 id="negative-friction"),
    pytest.param(landing_estimate, (10000.0, -1.0, 16.0, 1.6, 0.0, 400.0, 1000.0, 0.4), "rho_kg_m3",
                 id="negative-density"),
])
def test_estimate_errors(function, args, match):
    with pytest.raises(AnalysisError, match=match):
        function(*args)


# ---------------------------------------------------------------------------------------------
# scaling


def test_power_law_fit_noise_free():
    x = np.geomspace(1.0, 100.0, 7)
    fit = fit_power_law(x, 3.5 * x ** -1.5)
    assert_allclose([fit.exponent, fit.coefficient, fit.r_squared], [-1.5, 3.5, 1.0], rtol=1e-12)
    assert fit.exponent_std < 1e-12 and fit.n_points == 7 and fit.n_left_out == 0
    assert_allclose(fit.predict(10.0), 3.5 * 10.0 ** -1.5, rtol=1e-12)


def test_power_law_fit_noisy():
    # y = 2e-5 x^2 with 5 % log-normal scatter, 40 points over a decade. The exponent's standard
    # error should be sigma / sqrt(Sxx) = 0.05 / sqrt(sum (ln x - mean)^2) ~ 0.0109; the fit must land
    # within 4 of its own standard errors of 2 (fails with probability ~6e-5 for a random seed) and
    # report a standard error within a factor 1.5 of the theoretical one.
    rng = np.random.default_rng(7)
    x = np.geomspace(10000.0, 100000.0, 40)
    sigma = 0.05
    y = 2e-5 * x ** 2 * np.exp(sigma * rng.standard_normal(len(x)))
    fit = fit_power_law(x, y)
    log_x = np.log(x)
    expected_std = sigma / math.sqrt(((log_x - log_x.mean()) ** 2).sum())
    assert abs(fit.exponent - 2.0) < 4 * fit.exponent_std
    assert expected_std / 1.5 < fit.exponent_std < 1.5 * expected_std
    assert fit.r_squared > 0.99
    reference = linregress(log_x, np.log(y))  # the textbook slope and its standard error
    assert_allclose([fit.exponent, fit.exponent_std, math.log(fit.coefficient)],
                    [reference.slope, reference.stderr, reference.intercept], rtol=1e-10)
    assert_allclose(fit.r_squared, reference.rvalue ** 2, rtol=1e-12)


def test_power_law_fit_leaves_out_nan_pairs():
    x = np.array([1.0, 2.0, np.nan, 4.0, 8.0])
    y = np.array([1.0, 4.0, 9.0, np.nan, 64.0])
    fit = fit_power_law(x, y)
    assert (fit.n_points, fit.n_left_out) == (3, 2)
    assert_allclose(fit.exponent, 2.0, rtol=1e-12)
    assert math.isnan(fit_power_law([1.0, 2.0], [1.0, 4.0]).exponent_std)  # two points: no spread to measure


@pytest.mark.parametrize("x, y, match", [
    pytest.param([1.0, 2.0, 3.0], [1.0, 0.0, 2.0], "positive", id="zero-y"),
    pytest.param([1.0, -2.0, 3.0], [1.0, 2.0, 2.0], "positive", id="negative-x"),
    pytest.param([2.0, 2.0, 2.0], [1.0, 2.0, 3.0], "distinct", id="one-x"),
    pytest.param([1.0, 2.0], [1.0, 2.0, 3.0], "same length", id="lengths"),
])
def test_power_law_fit_errors(x, y, match):
    with pytest.raises(AnalysisError, match=match):
        fit_power_law(x, y)


def test_plot_scaling_writes_a_png(tmp_path):
    weights = np.array([8000.0, 10000.0, np.nan, 12000.0, 16000.0])
    rolls = 3e-6 * weights ** 2.1
    path = plot_scaling(weights, rolls, 2.0, "weight W [N]", "ground roll S_LO [m]", "S_LO against weight",
                        tmp_path / "plots" / "takeoff_weight.png")
    assert path == tmp_path / "plots" / "takeoff_weight.png"
    data = path.read_bytes()
    assert data.startswith(PNG_MAGIC) and len(data) > 10_000
    assert list(path.parent.iterdir()) == [path]  # no temporary file left behind


def test_plot_scaling_rejects_data_without_a_power_law(tmp_path):
    with pytest.raises(AnalysisError):
        plot_scaling([1.0, 2.0], [1.0, -1.0], 2.0, "x", "y", "t", tmp_path / "bad.png")
    assert not (tmp_path / "bad.png").exists()
