"""Scenario keys for check cases: the initial state by NED velocity and body rates, [planet], [atmosphere]."""

from __future__ import annotations

import math

import pytest

from sortie.errors import ScenarioError
from sortie.runner.scenario.model import Atmosphere, Planet, WindProfile
from sortie.runner.scenario.parse import parse_scenario

HEAD = """[scenario]
name = "drop"
description = ""
aircraft = "nesc-sphere"
duration_s = 2.0
trim = "none"
"""


def scenario(initial: str = "velocity_ned_fps = [0.0, 0.0, 0.0]", extra: str = ""):
    return parse_scenario(f"{HEAD}\n[initial]\naltitude_ft = 30000.0\n{initial}\n{extra}", "drop.toml")


def test_velocity_attitude_and_rates():
    ic = scenario('velocity_ned_fps = [1.0, 2.0, -3.0]\npitch_deg = 5.0\nroll_deg = -10.0\nheading_deg = 90.0\n'
                  'body_rates_deg_s = [10.0, 20.0, 30.0]\nbody_rates_frame = "inertial"').initial
    assert ic.velocity_ned_fps == (1.0, 2.0, -3.0) and ic.mach is None and ic.vt_fps is None
    assert (ic.pitch_deg, ic.roll_deg, ic.heading_deg) == (5.0, -10.0, 90.0)
    assert ic.body_rates_deg_s == (10.0, 20.0, 30.0) and ic.body_rates_frame == "inertial"


def test_defaults_leave_jsbsim_alone():
    plain = scenario()
    assert plain.planet is None and plain.atmosphere is None
    assert plain.initial.body_rates_deg_s is None and plain.initial.body_rates_frame == "earth"


@pytest.mark.parametrize(("initial", "message"), [
    ("velocity_ned_fps = [0.0, 0.0]", r"initial\.velocity_ned_fps: value \[0\.0, 0\.0\] is not an array of 3 numbers"),
    ("velocity_ned_fps = [0.0, 0.0, 0.0]\nmach = 0.3", "give exactly one of mach, airspeed_kts, vt_fps, velocity_ned_fps"),
    ("velocity_ned_fps = [0.0, 0.0, 0.0]\ngamma_deg = 3.0", r"initial\.gamma_deg: the flight path follows from velocity_ned_fps"),
    ("mach = 0.3\npitch_deg = 3.0", r"initial\.pitch_deg: .* only with velocity_ned_fps"),
    ("velocity_ned_fps = [0.0, 0.0, 0.0]\nbody_rates_frame = \"inertial\"", r"body_rates_frame: expected it only with body_rates_deg_s"),
    ("velocity_ned_fps = [0.0, 0.0, 0.0]\nbody_rates_deg_s = [0.0, 0.0, 0.0]\nbody_rates_frame = \"ecef\"",
     r"initial\.body_rates_frame: value 'ecef' is not a valid choice; expected one of 'earth', 'inertial'"),
    ("velocity_ned_fps = [0.0, 0.0, 0.0]\npitch_deg = 95.0", r"initial\.pitch_deg: value 95"),
])
def test_bad_initial_state_is_one_line(initial, message):
    with pytest.raises(ScenarioError, match=message) as caught:
        scenario(initial)
    assert "\n" not in str(caught.value) and str(caught.value).startswith("drop.toml: ")


def test_planet_keys_and_defaults():
    assert scenario(extra="[planet]").planet == Planet(shape="wgs84", rotating=True, gravity="j2")
    planet = scenario(extra='[planet]\nshape = "sphere"\nrotating = false\ngravity = "spherical"').planet
    assert planet == Planet(shape="sphere", rotating=False, gravity="spherical")


@pytest.mark.parametrize(("table", "message"), [
    ('shape = "oblate"', r"planet\.shape: value 'oblate' is not a valid choice; expected one of 'wgs84', 'sphere'"),
    ('gravity = "j4"', r"planet\.gravity: value 'j4' is not a valid choice; expected one of 'spherical', 'j2'"),
    ("rotating = 1", r"planet\.rotating: value 1 is not a boolean"),
    ("radius_ft = 1.0", r"planet\.radius_ft: unknown key 'radius_ft'"),
])
def test_bad_planet_is_one_line(table, message):
    with pytest.raises(ScenarioError, match=message) as caught:
        scenario(extra=f"[planet]\n{table}")
    assert "\n" not in str(caught.value)


def test_constant_wind_and_profile():
    steady = scenario(extra="[atmosphere]\nwind_ned_fps = [0.0, 20.0, 0.0]").atmosphere
    assert steady == Atmosphere(model="jsbsim", wind_ned_fps=(0.0, 20.0, 0.0))
    shear = scenario(extra="[atmosphere]\nwind_profile = { altitude_ft = [0.0, 30000.0], east_fps = [-20.0, 70.0] }"
                     ).atmosphere.wind_profile
    assert shear == WindProfile((0.0, 30000.0), (0.0, 0.0), (-20.0, 70.0), (0.0, 0.0))
    assert shear.at(15000.0) == (0.0, 25.0, 0.0)
    assert shear.at(-100.0) == (0.0, -20.0, 0.0) and shear.at(40000.0) == (0.0, 70.0, 0.0)  # held beyond the ends
    assert math.isclose(shear.at(10000.0)[1], 10.0)


@pytest.mark.parametrize(("table", "message"), [
    ('model = "msis"', r"atmosphere\.model: value 'msis' is not a valid choice; expected one of 'jsbsim', 'us1976'"),
    ("wind_ned_fps = [0.0, 1.0, 0.0]\nwind_profile = { altitude_ft = [0.0], east_fps = [1.0] }",
     "give wind_ned_fps .* or wind_profile .*, not both"),
    ("wind_profile = { altitude_ft = [0.0, 0.0], east_fps = [1.0, 2.0] }",
     r"wind_profile\.altitude_ft\[1\]: value 0\.0 is not above altitude_ft\[0\] = 0"),
    ("wind_profile = { altitude_ft = [0.0, 10.0], east_fps = [1.0] }", "altitude_ft has 2 entries but east_fps has 1"),
    ("wind_profile = { altitude_ft = [0.0] }", "give at least one of north_fps, east_fps, down_fps"),
    ("wind_profile = { altitude_ft = [0.0], west_fps = [1.0] }", r"atmosphere\.wind_profile\.west_fps: unknown key 'west_fps'"),
    ("gusts = true", r"atmosphere\.gusts: unknown key 'gusts'"),
])
def test_bad_atmosphere_is_one_line(table, message):
    with pytest.raises(ScenarioError, match=message) as caught:
        scenario(extra=f"[atmosphere]\n{table}")
    assert "\n" not in str(caught.value)


def test_a_wind_needs_an_earth_relative_untrimmed_state():
    text = HEAD.replace('trim = "none"', 'trim = "level"') + "\n[initial]\naltitude_ft = 30000.0\nmach = 0.3\n"
    with pytest.raises(ScenarioError, match=r"atmosphere\.wind_ned_fps: a wind needs initial\.velocity_ned_fps"):
        parse_scenario(text + "[atmosphere]\nwind_ned_fps = [0.0, 20.0, 0.0]", "drop.toml")
    assert parse_scenario(text + "[atmosphere]\nmodel = \"us1976\"", "drop.toml").atmosphere.model == "us1976"


@pytest.mark.parametrize("initial", ["velocity_ned_fps = [0.0, 0.0, 0.0]", "mach = 0.3\nbody_rates_deg_s = [1.0, 0.0, 0.0]"])
def test_a_state_given_directly_is_not_trimmed(initial):
    text = HEAD.replace('trim = "none"', 'trim = "level"') + f"\n[initial]\naltitude_ft = 30000.0\n{initial}\n"
    with pytest.raises(ScenarioError, match=r"initial\.(velocity_ned_fps|body_rates_deg_s): a state given directly is "
                                            r"flown as given .*expected scenario\.trim = 'none', not 'level'"):
        parse_scenario(text, "drop.toml")


def test_to_dict_carries_planet_and_atmosphere():
    data = scenario(extra='[planet]\nrotating = false\n[atmosphere]\nwind_ned_fps = [1.0, 2.0, 3.0]').to_dict()
    assert data["planet"] == {"shape": "wgs84", "rotating": False, "gravity": "j2"}
    assert data["atmosphere"]["wind_ned_fps"] == [1.0, 2.0, 3.0] and data["atmosphere"]["wind_profile"] is None
