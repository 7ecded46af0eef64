"""The book's Sample Simulations 1-5 on its own model (F-18/HARV) from its Trim State 1.

Each test asserts what section 2.7.2 says the simulation shows; where this model does otherwise
the test asserts what it does and the scenario's description says why.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytestmark = pytest.mark.jsbsim

TS1_ALPHA_DEG = math.degrees(0.3)  # the book's Trim State 1: Mach 0.206, alpha 0.3 rad, level


@pytest.fixture
def flown(flown_scenario):
    return lambda name: flown_scenario(name).trace


def window(trace, column, start_s, end_s):
    t = trace["time_s"]
    return trace[column][(t >= start_s) & (t < end_s)].to_numpy()


def peak(trace, column, start_s, end_s):
    values = window(trace, column, start_s, end_s) - trace[column].iloc[0]
    return float(np.max(np.abs(values)))


def test_trim_state_1_is_the_books(flown):
    trace = flown("f18-harv-elevator-pulse")
    assert trace["aero/alpha-deg"].iloc[0] == pytest.approx(TS1_ALPHA_DEG, abs=0.01)  # 2110 ft chosen for it
    assert trace["attitude/theta-deg"].iloc[0] == pytest.approx(TS1_ALPHA_DEG, abs=0.01)  # level: theta = alpha
    assert trace["velocities/mach"].iloc[0] == pytest.approx(0.206, abs=1e-6)
    # the book's elevator is -0.0522 rad (-2.99 deg); the table gives -3.10 deg
    assert trace["fcs/elevator-pos-deg"].iloc[0] == pytest.approx(-3.10, abs=0.01)


def test_1_elevator_pulse_short_period_and_phugoid_then_trim_recovered(flown):
    trace = flown("f18-harv-elevator-pulse")
    alpha0, mach0 = trace["aero/alpha-deg"].iloc[0], trace["velocities/mach"].iloc[0]
    assert window(trace, "aero/alpha-deg", 1, 5).min() < alpha0 - 2  # down elevator: nose down, alpha falls
    assert window(trace, "velocities/mach", 1, 20).max() > mach0 + 0.003  # and the speed rises
    # q and alpha (short period) die out faster than Mach and gamma (phugoid)
    q_decay = peak(trace, "velocities/q-rad_sec", 10, 20) / peak(trace, "velocities/q-rad_sec", 0, 10)
    mach_decay = peak(trace, "velocities/mach", 10, 20) / peak(trace, "velocities/mach", 0, 10)
    assert q_decay < 0.3 and mach_decay > 0.4
    late = window(trace, "velocities/mach", 20, 200)
    centred = late - late.mean()
    period_s = 2 * 180 / np.sum(np.signbit(centred[1:]) != np.signbit(centred[:-1]))
    assert 30 < period_s < 50  # the phugoid (measured 40 s)
    # the original trim state is recovered: Trim State 1 is stable
    assert abs(trace["aero/alpha-deg"].iloc[-1] - alpha0) < 0.02
    assert abs(trace["velocities/mach"].iloc[-1] - mach0) < 3e-4
    # lateral-directional variables not affected
    assert np.max(np.abs(trace["attitude/phi-deg"])) < 0.01 and np.max(np.abs(trace["aero/beta-deg"])) < 0.01


def test_2_elevator_step_settles_higher_alpha_lower_mach_descending(flown):
    trace = flown("f18-harv-elevator-step")
    alpha0, mach0 = trace["aero/alpha-deg"].iloc[0], trace["velocities/mach"].iloc[0]
    alpha_late = window(trace, "aero/alpha-deg", 400, 500)
    assert np.ptp(alpha_late) < 0.01 and alpha_late.mean() > alpha0 + 1.5  # a new steady alpha, higher (19.1 deg)
    assert trace["velocities/mach"].iloc[-1] < mach0 - 0.01  # and a lower speed (Mach 0.195)
    gamma = trace["flight-path/gamma-deg"]
    early, late = window(trace, "flight-path/gamma-deg", 100, 200), window(trace, "flight-path/gamma-deg", 400, 500)
    assert np.ptp(late) < 0.5 * np.ptp(early)  # the phugoid dies out: stable
    assert -1.5 < late.mean() < -0.2 and gamma.iloc[-1] < 0  # slightly descending, as the book says
    assert np.max(np.abs(trace["attitude/phi-deg"])) < 0.01


def test_3_throttle_step_down_descends_at_constant_alpha(flown):
    trace = flown("f18-harv-throttle-step-down")
    alpha0 = trace["aero/alpha-deg"].iloc[0]
    assert window(trace, "flight-path/gamma-deg", 300, 350).max() < -0.5  # a descending flight
    assert abs(trace["aero/alpha-deg"].iloc[-1] - alpha0) < 0.05  # alpha nearly unchanged (elevator fixed)
    # the book's "slightly higher speed" holds for the equivalent airspeed (fixed CL; less thrust
    # along the tilted body axis leaves more lift to the wing) ...
    ve0 = trace["velocities/ve-kts"].iloc[0]
    assert 0.1 < trace["velocities/ve-kts"].iloc[-1] - ve0 < 1.5
    # ... while Mach ends lower: 1960 ft lower,, the denser air needs a lower true speed
    assert trace["position/h-sl-ft"].iloc[-1] < trace["position/h-sl-ft"].iloc[0] - 1500
    assert trace["velocities/mach"].iloc[-1] < trace["velocities/mach"].iloc[0] - 0.004


def test_4_throttle_step_up_climbs_at_constant_alpha(flown):
    trace = flown("f18-harv-throttle-step-up")
    alpha0 = trace["aero/alpha-deg"].iloc[0]
    assert window(trace, "flight-path/gamma-deg", 400, 500).min() > 0.5  # a steady climb
    assert trace["position/h-sl-ft"].iloc[-1] > trace["position/h-sl-ft"].iloc[0] + 2000
    assert abs(trace["aero/alpha-deg"].iloc[-1] - alpha0) < 0.05
    ve0 = trace["velocities/ve-kts"].iloc[0]
    assert -1.5 < trace["velocities/ve-kts"].iloc[-1] - ve0 < -0.1  # opposite to case 3: slightly slower (EAS)
    assert trace["velocities/mach"].iloc[-1] > trace["velocities/mach"].iloc[0] + 0.004  # thinner air: Mach up


def test_5_aileron_pulse_dutch_roll_and_slow_mode_both_stable(flown):
    trace = flown("f18-harv-aileron-pulse")
    alpha0, mach0 = trace["aero/alpha-deg"].iloc[0], trace["velocities/mach"].iloc[0]
    assert window(trace, "velocities/p-rad_sec", 1, 5).max() > 0.01  # stick right (+delta_a here): rolls right
    assert window(trace, "attitude/phi-deg", 1, 10).max() > 1.0
    beta = window(trace, "aero/beta-deg", 4, 40)
    centred = beta - beta.mean()
    assert np.sum(np.signbit(centred[1:]) != np.signbit(centred[:-1])) >= 8  # Dutch roll oscillation
    assert peak(trace, "aero/beta-deg", 100, 200) < 0.02 * peak(trace, "aero/beta-deg", 0, 20)  # damped
    # the bank angle returns slowly, first order (no sign change after the Dutch roll has died out)
    phi = window(trace, "attitude/phi-deg", 30, 200)
    assert np.all(np.diff(phi) < 0) and phi[-1] < 0.02 * phi[0] < phi[0]
    # the longitudinal variables hardly change
    assert np.max(np.abs(trace["aero/alpha-deg"] - alpha0)) < 0.01
    assert np.max(np.abs(trace["velocities/mach"] - mach0)) < 1e-4
