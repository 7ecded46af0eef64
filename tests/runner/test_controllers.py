"""Pilot-model controllers: each holds its quantity on the F-18 (and does not without it),
the scenario checks, and the lab manual's stall approach at two static margins."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sortie.errors import ScenarioError
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.scenario.pilot_models import DEFAULT_GAINS

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

# scenarios/f18-elevator-pulse.toml's condition, with a disturbance and optional controllers
BASE = """[scenario]
name = "f18-controller"
description = ""
aircraft = "f18"
duration_s = 120.0

[initial]
altitude_ft = 5000.0
mach = 0.3

[log]
add = ["velocities/vtrue-kts"]
"""


def throttle_step(amplitude_norm: float) -> str:
    return f"""
[[inputs]]
channel = "throttle"
shape = "step"
start_s = 2.0
amplitude_norm = {amplitude_norm}
"""


def controller(kind: str, extra: str = "") -> str:
    return f'\n[[controllers]]\nkind = "{kind}"\n{extra}\n'


def fly(tmp_path, text: str):
    result = run_scenario(parse_scenario(text), tmp_path)
    assert result.record.status == "completed", result.record.stop_reason
    return result.trace


def max_deviation(trace, column: str) -> float:
    values = trace[column].to_numpy()
    return float(np.max(np.abs(values - values[0])))


@pytest.mark.jsbsim
def test_altitude_hold_through_a_throttle_chop(tmp_path):
    free = fly(tmp_path / "free", BASE + throttle_step(-0.1))
    held = fly(tmp_path / "held", BASE + throttle_step(-0.1) + controller("altitude-hold"))
    assert max_deviation(free, "position/h-sl-ft") > 200.0  # the aircraft descends without the hold
    assert max_deviation(held, "position/h-sl-ft") < 20.0  # measured 2.0 ft
    assert held["fcs/elevator-cmd-norm"].iloc[-1] < -0.01  # by pulling the stick back (nose up)


@pytest.mark.jsbsim
def test_pitch_attitude_hold_through_a_throttle_chop(tmp_path):
    free = fly(tmp_path / "free", BASE + throttle_step(-0.3))
    held = fly(tmp_path / "held", BASE + throttle_step(-0.3) + controller("pitch-attitude-hold"))
    assert max_deviation(free, "attitude/theta-deg") > 3.0  # measured 7.9 deg (phugoid)
    assert max_deviation(held, "attitude/theta-deg") < 0.5  # measured 0.024 deg


@pytest.mark.jsbsim
def test_airspeed_hold_reaches_its_target(tmp_path):
    # throttle alone changes the climb rate with the elevator fixed: pair it with the altitude hold
    text = BASE + controller("altitude-hold")
    free = fly(tmp_path / "free", text)
    held = fly(tmp_path / "held", text + controller("airspeed-hold", "target = 210.0\nstart_s = 2.0"))
    late = held["time_s"] > 60.0
    assert free["velocities/vtrue-kts"].iloc[-1] == pytest.approx(195.0, abs=0.5)  # trim speed stays
    np.testing.assert_allclose(held["velocities/vtrue-kts"][late], 210.0, atol=0.5)  # settled on target
    assert held["velocities/vtrue-kts"].max() < 211.0  # measured overshoot 0.2 kt
    assert max_deviation(held, "position/h-sl-ft") < 20.0  # measured 4.3 ft


@pytest.mark.jsbsim
def test_wings_level_after_a_rudder_pulse(tmp_path):
    pulse = """
[[inputs]]
channel = "rudder"
shape = "pulse"
start_s = 2.0
duration_s = 2.0
amplitude_deg = 5.0
"""
    free = fly(tmp_path / "free", BASE + pulse)
    held = fly(tmp_path / "held", BASE + pulse + controller("wings-level"))
    assert max_deviation(free, "attitude/phi-deg") > 10.0  # measured 26.6 deg (dihedral effect, spiral)
    assert max_deviation(held, "attitude/phi-deg") < 3.0  # measured 1.5 deg
    assert abs(held["attitude/phi-deg"].iloc[-1]) < 0.1


@pytest.mark.jsbsim
def test_controller_start_and_no_fast_path_before(tmp_path):
    text = BASE.replace("duration_s = 120.0", "duration_s = 10.0") + throttle_step(-0.3) + controller(
        "pitch-attitude-hold", 'start_on = "go"') + '\n[[events]]\nname = "go"\nat_s = 5.0\n'
    trace = fly(tmp_path, text)
    before = trace[trace["time_s"] < 5.0 - 1e-9]["fcs/elevator-cmd-norm"].to_numpy()
    after = trace[trace["time_s"] > 5.1]["fcs/elevator-cmd-norm"].to_numpy()
    assert np.ptp(before) == 0.0  # nothing moves the elevator before the event
    assert np.ptp(after) > 0.0  # the hold works after it


def test_parsed_controller_has_every_gain_and_links_to_events():
    scenario = parse_scenario(BASE + controller("altitude-hold", "gains = { kp = 0.5 }")
                              + controller("wings-level", 'name = "w"')
                              + '\n[[events]]\nname = "go"\nat_s = 1.0\nstart_controllers = ["w"]\n')
    altitude, wings = scenario.controllers
    assert altitude.start_s == 0.0 and altitude.start_on is None and altitude.target is None
    assert dict(altitude.gains) == {**DEFAULT_GAINS["altitude-hold"], "kp": 0.5}
    assert altitude.command == "fcs/elevator-cmd-norm"
    assert wings.start_s is None and wings.start_on == "go"
    assert scenario.events[0].start_controllers == ("w",)
    assert scenario.to_dict()["controllers"][0]["gains"]["kp"] == 0.5


@pytest.mark.parametrize(("extra", "expected"), [
    (controller("altitude-holds"), ["controllers[0].kind", "'altitude-holds'", "'altitude-hold'", "'wings-level'"]),
    (controller("wings-level", "gains = { kq = 1.0 }"), ["controllers[0].gains.kq", "kp, ki, kd"]),
    (controller("wings-level", "gains = { kp = -1.0 }"), ["controllers[0].gains.kp", "-1.0", ">= 0"]),
    (controller("wings-level", 'start_on = "nope"'), ["controllers[0].start_on", "'nope'", "names no event"]),
    (controller("wings-level", 'start_s = 1.0\nstart_on = "go"'), ["controllers[0]", "exactly one of start_s, start_on"]),
    (controller("wings-level", "tagret = 1.0"), ["controllers[0].tagret", "did you mean 'target'"]),
    ('\n[[events]]\nname = "go"\nat_s = 1.0\nstart_controllers = ["x"]\n',
     ["events[0].start_controllers[0]", "'x'", "names no controller"]),
    (controller("altitude-hold") + controller("pitch-attitude-hold"),
     ["controllers[1].kind", "fcs/elevator-cmd-norm", "one controller per command"]),
    (controller("altitude-hold") + throttle_step(-0.1).replace("throttle", "elevator").replace(
        "amplitude_norm = -0.1", "amplitude_deg = 1.0"), ["inputs[0].channel", "controllers[0]"]),
    (controller("airspeed-hold") + '\n[[events]]\nname = "idle"\nat_s = 1.0\nset = { "fcs/throttle-cmd-norm" = 0.0 }\n',
     ['events[0].set."fcs/throttle-cmd-norm"', "controllers[0]"]),
], ids=["unknown-kind", "unknown-gain", "negative-gain", "bad-start-on", "two-starts", "unknown-key",
        "event-starts-unknown", "two-on-one-command", "input-on-controlled-command", "event-sets-controlled-command"])
def test_controller_errors_name_key_value_and_choices(extra, expected):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(BASE + extra, "test.toml")
    message = str(info.value)
    assert message.startswith("test.toml: ")
    for part in expected:
        assert part in message, (part, message)


# ----------------------------------------------------------------------------------------------
# The stall approach: throttle to idle at 2 s, altitude held, stop when alpha passes C_L's peak.

STALL_ALPHA_DEG = 35.8  # dC_L/dalpha = -0.00296 alpha + 0.106 = 0 for the F-18 low-alpha model


@pytest.fixture(scope="module")
def stalls(flown_scenario):
    return {name: flown_scenario(name) for name in ("f18-stall-approach", "f18-stall-approach-aft-cg")}


@pytest.mark.jsbsim
@pytest.mark.parametrize("name", ["f18-stall-approach", "f18-stall-approach-aft-cg"])
def test_stall_approach_ends_at_the_stall(stalls, name):
    result = stalls[name]
    trace, last = result.trace, result.trace.iloc[-1]
    assert result.record.status == "stopped" and result.record.stop_reason == "event: stall"
    stall_s = {e.name: e.time_s for e in result.record.events}["stall"]
    assert last["time_s"] == pytest.approx(stall_s, abs=1e-9)  # logged every step: the last row is the stall
    assert last["aero/alpha-deg"] >= STALL_ALPHA_DEG
    assert 25.0 < stall_s < 32.0  # measured 28.3 s and 29.4 s
    assert 90.0 < last["velocities/vtrue-kts"] < 105.0  # measured 99.8 kt and 98.5 kt (from 195 kt)
    lost_ft = trace["position/h-sl-ft"].iloc[0] - last["position/h-sl-ft"]
    assert 0.0 < lost_ft < 100.0  # measured 72.9 ft and 72.2 ft: most of it in the last seconds
    early = trace[trace["time_s"] < 20.0]
    assert max_deviation(early, "position/h-sl-ft") < 30.0  # held while the speed is on the front side
    assert trace["fcs/throttle-cmd-norm"].iloc[-1] == 0.0


@pytest.mark.jsbsim
def test_aft_cg_stalls_with_less_elevator_slightly_later(stalls):
    forward, aft = (stalls[n] for n in ("f18-stall-approach", "f18-stall-approach-aft-cg"))
    elevator = {n: r.trace["fcs/elevator-pos-deg"].iloc[-1] for n, r in stalls.items()}
    stall_s = {n: r.trace["time_s"].iloc[-1] for n, r in stalls.items()}
    speed = {n: r.trace["velocities/vtrue-kts"].iloc[-1] for n, r in stalls.items()}
    # static margin 5.8 % -> 2.0 %: less nose-up elevator per degree of alpha (measured -20.2 -> -15.1 deg)
    assert elevator["f18-stall-approach-aft-cg"] > elevator["f18-stall-approach"] + 3.0
    # less trailing-edge-up elevator takes less off C_L (+0.0144 per deg): a higher C_L max, so the
    # aft-CG aircraft stalls slower (measured 99.8 -> 98.5 kt) and later (28.3 -> 29.4 s)
    assert speed["f18-stall-approach-aft-cg"] < speed["f18-stall-approach"]
    assert stall_s["f18-stall-approach-aft-cg"] > stall_s["f18-stall-approach"] + 0.5
    assert forward.trace["aero/alpha-deg"].iloc[0] > aft.trace["aero/alpha-deg"].iloc[0]  # trim alpha 2.09 vs 1.81
