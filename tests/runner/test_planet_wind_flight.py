"""The planet, wind and initial-state keys reach JSBSim: gravity, rotation, body-rate frames, winds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sortie.runner.flight.fdm import create_fdm, resolve_aircraft
from sortie.runner.flight.loop import apply_initial_condition
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.scenario.planet import EARTH_GM_FT3_S2, WGS84_SEMIMAJOR_FT

HEAD = """[scenario]
name = "drop"
description = ""
aircraft = "nesc-sphere"
duration_s = {duration}
rate_hz = 100.0
trim = "none"
[initial]
altitude_ft = 30000.0
latitude_deg = 45.0
heading_deg = 30.0
velocity_ned_fps = [0.0, 0.0, 0.0]
"""
RATES = ("velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec")
INERTIAL_RATES = ("velocities/pi-rad_sec", "velocities/qi-rad_sec", "velocities/ri-rad_sec")


def initialised(text: str, duration: float = 1.0):
    scenario = parse_scenario(HEAD.format(duration=duration) + text)
    fdm = create_fdm("nesc-sphere", scenario.rate_hz)
    apply_initial_condition(fdm, scenario, resolve_aircraft("nesc-sphere"))
    return fdm


@pytest.mark.jsbsim
@pytest.mark.parametrize(("frame", "given"), [("earth", RATES), ("inertial", INERTIAL_RATES)])
def test_body_rates_are_set_in_their_frame(frame, given):
    fdm = initialised(f'body_rates_deg_s = [10.0, 20.0, 30.0]\nbody_rates_frame = "{frame}"')
    np.testing.assert_allclose([fdm[p] for p in given], np.radians([10.0, 20.0, 30.0]), rtol=1e-12)
    other = INERTIAL_RATES if frame == "earth" else RATES
    earth_rate_b = np.array([fdm[i] - fdm[e] for i, e in zip(INERTIAL_RATES, RATES)])
    assert math.isclose(np.linalg.norm(earth_rate_b), 7.292115e-5, rel_tol=1e-9)  # the Earth's rotation
    assert not np.allclose([fdm[p] for p in other], np.radians([10.0, 20.0, 30.0]), rtol=1e-7, atol=0)


@pytest.mark.jsbsim
def test_velocity_and_attitude_relative_to_the_earth():
    fdm = create_fdm("nesc-sphere", 100.0)
    scenario = parse_scenario(HEAD.format(duration=1.0).replace("[0.0, 0.0, 0.0]", "[100.0, -50.0, 20.0]")
                              + "pitch_deg = 10.0\nroll_deg = -5.0\n")
    apply_initial_condition(fdm, scenario, resolve_aircraft("nesc-sphere"))
    assert [fdm[f"velocities/v-{axis}-fps"] for axis in ("north", "east", "down")] == pytest.approx([100.0, -50.0, 20.0])
    assert [fdm[f"attitude/{a}-deg"] for a in ("theta", "phi", "psi")] == pytest.approx([10.0, -5.0, 30.0])


@pytest.mark.jsbsim
def test_non_rotating_sphere_with_spherical_gravity():
    fdm = initialised('body_rates_deg_s = [1.0, 2.0, 3.0]\n[planet]\nshape = "sphere"\nrotating = false\n'
                      'gravity = "spherical"')
    assert fdm["simulation/gravity-model"] == 0
    assert fdm["inertial/sea-level-radius_ft"] == pytest.approx(WGS84_SEMIMAJOR_FT, rel=1e-12)  # at 45 deg too
    radius = WGS84_SEMIMAJOR_FT + 30000.0
    assert fdm["accelerations/gravity-ft_sec2"] == pytest.approx(EARTH_GM_FT3_S2 / radius**2, rel=1e-9)
    assert [fdm[p] for p in INERTIAL_RATES] == pytest.approx([fdm[p] for p in RATES], abs=1e-15)  # no rotation


@pytest.mark.jsbsim
def test_default_planet_is_jsbsims_rotating_wgs84_with_j2():
    fdm = initialised("[planet]")
    assert fdm["simulation/gravity-model"] == 1
    assert fdm["inertial/sea-level-radius_ft"] < WGS84_SEMIMAJOR_FT - 1e4  # the ellipsoid at 45 deg


@pytest.mark.jsbsim
def test_steady_wind_blows_the_sphere_east(tmp_path):
    text = ('[atmosphere]\nwind_ned_fps = [0.0, 20.0, 0.0]\n[log]\nrate_hz = 10.0\nsignals = '
            '["atmosphere/wind-east-fps", "velocities/v-east-fps", "position/h-sl-ft"]\n[stop]\nground_contact = false')
    trace = run_scenario(parse_scenario(HEAD.format(duration=5.0) + text), tmp_path).trace
    assert (trace["atmosphere/wind-east-fps"] == 20.0).all()
    east = trace["velocities/v-east-fps"].to_numpy()
    # drag pulls it towards the wind's speed, slowly in the thin air at 30 000 ft (0.1 ft/s after 5 s)
    assert east[0] == 0.0 and np.all(np.diff(east) > 0) and 0.05 < east[-1] < 20.0


@pytest.mark.jsbsim
def test_wind_profile_follows_the_altitude(tmp_path):
    text = ('[atmosphere]\nwind_profile = { altitude_ft = [0.0, 30000.0], east_fps = [-20.0, 70.0], '
            'north_fps = [5.0, 5.0] }\n[log]\nrate_hz = 10.0\nsignals = '
            '["atmosphere/wind-east-fps", "atmosphere/wind-north-fps", "position/h-sl-ft"]\n[stop]\nground_contact = false')
    trace = run_scenario(parse_scenario(HEAD.format(duration=5.0) + text), tmp_path).trace
    altitude = trace["position/h-sl-ft"].to_numpy()
    assert altitude[-1] < altitude[0] - 300.0
    np.testing.assert_allclose(trace["atmosphere/wind-east-fps"], -20.0 + 90.0 * altitude / 30000.0, rtol=0, atol=1e-9)
    assert (trace["atmosphere/wind-north-fps"] == 5.0).all()


@pytest.mark.jsbsim
@pytest.mark.parametrize(("table", "pressure_psf"), [("", 2116.228), ('model = "jsbsim"', 2116.228),
                                                      ('model = "us1976"', 101325.0 / 47.88025898033584)])
def test_atmosphere_model_sets_the_sea_level_pressure(table, pressure_psf):
    fdm = initialised(f"[atmosphere]\n{table}")
    assert fdm["atmosphere/P-sl-psf"] == pytest.approx(pressure_psf, rel=1e-12)
    # JSBSim recomputes its layers from it: at 30 000 ft the pressure scales with the sea-level one
    assert fdm["atmosphere/P-psf"] / pressure_psf == pytest.approx(629.668773034877 / 2116.228, rel=1e-9)


@pytest.mark.jsbsim
@pytest.mark.parametrize(("latitude_deg", "radius_key", "j2_factor"), [(0.0, "a", 1.5), (90.0, "b", -3.0)],
                         ids=["equator", "pole"])
def test_an_ellipsoid_with_its_own_gm_and_j2_reaches_jsbsim(latitude_deg, radius_key, j2_factor):
    # J2 gravity (Stevens and Lewis 1.4-16, as FGInertial::GetGravityJ2): GM/r^2 (1 + 1.5 J2 (a/r)^2) at the
    # equator, GM/r^2 (1 - 3 J2 (a/r)^2) at a pole
    a, b, gm, j2 = 1.2e7, 1.1e7, 5.0e15, 3.0e-3
    text = (HEAD.format(duration=1.0).replace("latitude_deg = 45.0", f"latitude_deg = {latitude_deg}")
            + f"[planet]\nsemimajor_axis_ft = {a}\nsemiminor_axis_ft = {b}\ngm_ft3_s2 = {gm}\nj2 = {j2}\n"
              "rotation_rate_rad_s = 0.0\n")
    fdm = create_fdm("nesc-sphere", 100.0)
    apply_initial_condition(fdm, parse_scenario(text), resolve_aircraft("nesc-sphere"))
    assert fdm["inertial/sea-level-radius_ft"] == pytest.approx({"a": a, "b": b}[radius_key], rel=1e-12)
    r = fdm["position/radius-to-vehicle-ft"]
    assert r == pytest.approx({"a": a, "b": b}[radius_key] + 30000.0, rel=1e-12)
    assert fdm["accelerations/gravity-ft_sec2"] == pytest.approx(gm / r**2 * (1 + j2_factor * j2 * (a / r) ** 2), rel=1e-12)
