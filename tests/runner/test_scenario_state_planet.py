"""Scenario keys for check cases: the initial state by NED velocity and body rates, [planet], [atmosphere]."""

from __future__ import annotations

import math

import pytest

from sortie.errors import ScenarioError
from sortie.runner.scenario.model import SCENARIO_PLANET, Atmosphere, Planet, WindProfile
from sortie.runner.scenario.parse import load_scenario, parse_scenario
from sortie.runner.scenario.planet import (
    EARTH_GM_FT3_S2,
    EARTH_J2,
    EARTH_ROTATION_RAD_S,
    WGS84_SEMIMAJOR_FT,
    WGS84_SEMIMINOR_FT,
)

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
    assert plain.planet == Planet() and not plain.planet.loaded and plain.atmosphere is None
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
    # an empty [planet] is JSBSim's own planet, written out and loaded
    assert scenario(extra="[planet]").planet == Planet(source=SCENARIO_PLANET)
    assert Planet().semimajor_axis_ft == WGS84_SEMIMAJOR_FT and Planet().rotation_rate_rad_s == EARTH_ROTATION_RAD_S
    planet = scenario(extra='[planet]\nshape = "sphere"\nrotating = false\ngravity = "spherical"').planet
    assert planet == Planet(semiminor_axis_ft=WGS84_SEMIMAJOR_FT, rotation_rate_rad_s=0.0, gravity="spherical",
                            source=SCENARIO_PLANET)
    moon = scenario(extra="[planet]\nradius_ft = 5702559.05\ngm_ft3_s2 = 1.7314079e14\nj2 = 0.0\n"
                          "rotation_rate_rad_s = 2.6617e-6").planet
    assert (moon.semimajor_axis_ft, moon.semiminor_axis_ft, moon.gm_ft3_s2, moon.j2, moon.rotation_rate_rad_s) == (
        5702559.05, 5702559.05, 1.7314079e14, 0.0, 2.6617e-6)
    oblate = scenario(extra="[planet]\nsemimajor_axis_ft = 2.0e7\nsemiminor_axis_ft = 1.9e7").planet
    assert (oblate.semimajor_axis_ft, oblate.semiminor_axis_ft, oblate.gm_ft3_s2) == (2.0e7, 1.9e7, EARTH_GM_FT3_S2)


def test_a_jsbsim_planet_file_is_read_in_its_units(tmp_path):
    (tmp_path / "mars.xml").write_text(
        '<?xml version="1.0"?>\n<planet name="Mars">\n  <equatorial_radius unit="KM">3396.2</equatorial_radius>\n'
        '  <polar_radius unit="M">3376200.0</polar_radius>\n  <rotation_rate unit="DEG/SEC">0.0040612</rotation_rate>\n'
        '  <GM unit="M3/SEC2">4.282837e13</GM>\n  <J2>1.96045e-3</J2>\n</planet>\n', encoding="utf-8")
    text = f"{HEAD}\n[initial]\naltitude_ft = 30000.0\nvelocity_ned_fps = [0.0, 0.0, 0.0]\n[planet]\nfile = \"mars.xml\"\n"
    (tmp_path / "drop.toml").write_text(text, encoding="utf-8")
    planet = load_scenario(tmp_path / "drop.toml").planet
    assert planet.source == str((tmp_path / "mars.xml").resolve()) and planet.gravity == "j2"
    # JSBSim's conversion factors (FGXMLElement): 3.2808399 ft/m, 35.3146667 ft^3/m^3
    assert planet.semimajor_axis_ft == pytest.approx(3396.2 * 3280.8399, rel=1e-15)
    assert planet.semiminor_axis_ft == pytest.approx(3376200.0 * 3.2808399, rel=1e-15)
    assert planet.rotation_rate_rad_s == pytest.approx(math.radians(0.0040612), rel=1e-15)
    assert planet.gm_ft3_s2 == pytest.approx(4.282837e13 * 35.3146667, rel=1e-15) and planet.j2 == 1.96045e-3


@pytest.mark.parametrize(("table", "message"), [
    ('shape = "oblate"', r"planet\.shape: value 'oblate' is not a valid choice; expected one of 'wgs84', 'sphere'"),
    ('gravity = "j4"', r"planet\.gravity: value 'j4' is not a valid choice; expected one of 'spherical', 'j2'"),
    ("rotating = 1", r"planet\.rotating: value 1 is not a boolean"),
    ("radius = 1.0", r"planet\.radius: unknown key 'radius' .*did you mean 'radius_ft'\?"),
    ("radius_ft = -1.0", r"planet\.radius_ft: value -1\.0 is out of range; expected a finite number > 0"),
    ("radius_ft = 0.0", r"planet\.radius_ft: value 0\.0 is out of range"),
    ("gm_ft3_s2 = -1.0", r"planet\.gm_ft3_s2: value -1\.0 is out of range; expected a finite number > 0"),
    ("j2 = 1.5", r"planet\.j2: value 1\.5 is out of range; expected a finite number in \[0, 1\)"),
    ("rotation_rate_rad_s = inf", r"planet\.rotation_rate_rad_s: value inf is not finite"),
    ('shape = "sphere"\nradius_ft = 1.0e7', r"planet: give shape \(a named planet\) or radius_ft \(its size\), not both"),
    ("radius_ft = 1.0e7\nsemimajor_axis_ft = 1.0e7\nsemiminor_axis_ft = 1.0e7", r"give radius_ft \(a sphere\) or"),
    ("semimajor_axis_ft = 1.0e7", r"planet\.semimajor_axis_ft: expected semimajor_axis_ft and semiminor_axis_ft together"),
    ("semimajor_axis_ft = 1.0e7\nsemiminor_axis_ft = 1.1e7",
     r"planet\.semiminor_axis_ft: value 11000000\.0 is longer than the semimajor axis"),
    ("rotating = false\nrotation_rate_rad_s = 0.0", r"planet: give rotating or rotation_rate_rad_s, not both"),
    # a 1 000-km sphere of the Earth's GM turning 7 rad/s (its equator bound below 0.0199 rad/s)
    ("radius_ft = 3.28e6\ngm_ft3_s2 = 1.4e16\nrotation_rate_rad_s = 7.0",
     r"planet\.rotation_rate_rad_s: value 7\.0 rad/s spins the equator off the planet .*expected \|rate\| < 0\.0199"),
    ("radius_ft = 3.28e6\ngm_ft3_s2 = 1.4e16\nrotation_rate_rad_s = -7.0", r"planet\.rotation_rate_rad_s: value -7\.0"),
    ('file = "nowhere.xml"', r"planet\.file: value 'nowhere\.xml' is not a file"),
    ('file = "x.xml"\nradius_ft = 1.0', r"planet: give file \(a JSBSim planet file\) or radius_ft, not both"),
])
def test_bad_planet_is_one_line(table, message):
    with pytest.raises(ScenarioError, match=message) as caught:
        scenario(extra=f"[planet]\n{table}")
    assert "\n" not in str(caught.value) and str(caught.value).startswith("drop.toml: ")


@pytest.mark.parametrize(("xml", "message"), [
    ("<planet><semimajor_axis unit=\"FURLONG\">1.0</semimajor_axis></planet>",
     r"planet\.file: .*<semimajor_axis unit='FURLONG'> is not a unit JSBSim converts it from; expected one of 'FT', 'M'"),
    ("<planet><GM>a lot</GM></planet>", r"planet\.file: .*<GM> 'a lot' is not a number"),
    ("<aircraft/>", r"planet\.file: .*the root element is <aircraft>; expected <planet>"),
    ("<planet>", r"planet\.file: .*not a readable XML file"),
    ("<planet><semiminor_axis unit=\"FT\">3.0e7</semiminor_axis></planet>",
     r"planet\.file: .*: semiminor_axis_ft 30000000\.0 is longer than the semimajor axis 20925646"),
])
def test_bad_planet_file_is_one_line(tmp_path, xml, message):
    (tmp_path / "p.xml").write_text(xml, encoding="utf-8")
    with pytest.raises(ScenarioError, match=message) as caught:
        scenario(extra=f'[planet]\nfile = "{(tmp_path / "p.xml").as_posix()}"')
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
    assert data["planet"] == {"semimajor_axis_ft": WGS84_SEMIMAJOR_FT, "semiminor_axis_ft": WGS84_SEMIMINOR_FT,
                              "gm_ft3_s2": EARTH_GM_FT3_S2, "j2": EARTH_J2, "rotation_rate_rad_s": 0.0,
                              "gravity": "j2", "source": "scenario"}
    assert data["atmosphere"]["wind_ned_fps"] == [1.0, 2.0, 3.0] and data["atmosphere"]["wind_profile"] is None
