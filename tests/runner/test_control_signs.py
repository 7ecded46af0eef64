"""Pilot commands move the aircraft the documented way; actuator position and rate limits hold."""

from __future__ import annotations

import pytest

from sortie.runner.flight.fdm import create_fdm
from sortie.runner.flight.trim import start_engines, trim_fdm
from sortie.runner.scenario.model import TrimMode

pytestmark = pytest.mark.jsbsim  # every test here loads or flies a JSBSim model

CONDITIONS = {"f18": (0.3, 5000.0), "pss": (0.6, 25000.0)}
RATE_HZ = 120.0


def trimmed(aircraft):
    mach, altitude_ft = CONDITIONS[aircraft]
    fdm = create_fdm(aircraft, RATE_HZ)
    fdm["ic/h-sl-ft"], fdm["ic/mach"] = altitude_ft, mach
    start_engines(fdm)
    fdm.run_ic()
    trim_fdm(fdm, TrimMode.FULL, aircraft, "test")
    return fdm


def fly(fdm, seconds):
    for _ in range(int(seconds * RATE_HZ)):
        fdm.run()


# (command property, increment, response property, expected sign of the response after 1 s)
AXES = [
    ("fcs/elevator-cmd-norm", -0.1, "velocities/q-rad_sec", +1),  # stick aft -> nose up
    ("fcs/elevator-cmd-norm", +0.1, "velocities/q-rad_sec", -1),  # stick forward -> nose down
    ("fcs/aileron-cmd-norm", +0.1, "velocities/p-rad_sec", +1),  # stick right -> roll right
    ("fcs/aileron-cmd-norm", -0.1, "velocities/p-rad_sec", -1),  # stick left -> roll left
    ("fcs/rudder-cmd-norm", +0.1, "velocities/r-rad_sec", +1),  # right pedal -> nose right
    ("fcs/throttle-cmd-norm", +0.2, "accelerations/udot-ft_sec2", +1),  # throttle up -> accelerate
]


@pytest.mark.parametrize("aircraft", sorted(CONDITIONS))
@pytest.mark.parametrize(("command", "increment", "response", "sign"), AXES,
                         ids=["stick-aft", "stick-forward", "stick-right", "stick-left", "right-pedal", "throttle-up"])
def test_pilot_command_moves_aircraft_the_documented_way(aircraft, command, increment, response, sign):
    fdm = trimmed(aircraft)
    before = fdm[response]
    fdm[command] = fdm[command] + increment
    fly(fdm, 0.5 if "throttle" not in command else 0.1)
    change = fdm[response] - before
    assert change * sign > 0, f"{command} {increment:+} gave {response} change {change:+.3g}"
    assert abs(change) > 1e-3


LIMITS = {  # surface: (command, position, stop at full + command, at full - [deg], rate [deg/s]), Table 2.4
    "elevator": ("fcs/elevator-cmd-norm", "fcs/elevator-pos-deg", 10.0, -25.0, 40.0),
    "aileron": ("fcs/aileron-cmd-norm", "fcs/aileron-pos-deg", -35.0, 35.0, 100.0),  # stick right: delta_a < 0
    "rudder": ("fcs/rudder-cmd-norm", "fcs/rudder-pos-deg", -30.0, 30.0, 82.0),  # right pedal: delta_r < 0
}


@pytest.mark.parametrize("surface", sorted(LIMITS))
def test_actuator_position_and_rate_limits(surface):
    command, position, at_plus, at_minus, rate = LIMITS[surface]
    fdm = trimmed("f18")
    dt = 1.0 / RATE_HZ
    for target, stop in ((+5.0, at_plus), (-5.0, at_minus)):  # commands beyond full travel both ways
        fdm[command] = target
        previous, steepest = fdm[position], 0.0
        for _ in range(int(1.5 * RATE_HZ)):
            fdm.run()
            steepest = max(steepest, abs(fdm[position] - previous) / dt)
            previous = fdm[position]
        assert steepest == pytest.approx(rate, rel=1e-9)  # moves at exactly the rate limit, never faster
        assert fdm[position] == pytest.approx(stop, abs=1e-12)


@pytest.mark.parametrize("rate_hz", [60.0, 1000.0])
def test_actuator_rate_limit_holds_at_the_scenario_step_rate(rate_hz):
    """JSBSim's FCS components keep the time step they load with: create_fdm sets it first."""
    fdm = create_fdm("pss", rate_hz)
    fdm["ic/h-sl-ft"], fdm["ic/mach"] = CONDITIONS["pss"][1], CONDITIONS["pss"][0]
    fdm.run_ic()
    fdm["fcs/elevator-cmd-norm"] = 1.0
    previous, steepest = fdm["fcs/elevator-pos-deg"], 0.0
    for _ in range(int(0.2 * rate_hz)):
        fdm.run()
        steepest = max(steepest, abs(fdm["fcs/elevator-pos-deg"] - previous) * rate_hz)
        previous = fdm["fcs/elevator-pos-deg"]
    assert steepest == pytest.approx(40.0, rel=1e-9)  # Table 2.4's 40 deg/s, not 40 * 120 / rate_hz
