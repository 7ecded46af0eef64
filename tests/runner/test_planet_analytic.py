"""The planet as data, against two-body mechanics no simulation wrote: orbits, falls, a rotating frame.

A dragless sphere on spheres of random radius, GM and rotation rate (seeded), with spherical gravity.
JSBSim starts its multistep integrators from a constant derivative history, so its error falls as
dt^2: each case is flown at two rates, and the test asks that the difference to the analytic
solution is small and falls by the integrator's order, 4x for half the step (measured 3.9-4.1): it
then converges to the analytic solution, the flight's only error being the integrator's.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest

from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import load_scenario, parse_scenario

RATES_HZ = (100.0, 200.0)
HALVED_STEP_RATIO = (3.5, 4.5)  # error(dt) / error(dt / 2) of a second-order error
SIGNALS = ["position/radius-to-vehicle-ft", "position/long-gc-rad", "position/long-gc-deg",
           "inertial/sea-level-radius_ft", "accelerations/gravity-ft_sec2"]


def scenario_text(planet: str, altitude_ft: float, east_fps: float, duration_s: float, rate_hz: float) -> str:
    ab4 = '"adams-bashforth-4"'
    return f"""[scenario]
name = "planet-analytic"
description = "dragless sphere on a planet given by its keys"
aircraft = "nesc-sphere"
duration_s = {duration_s}
rate_hz = {rate_hz}
trim = "none"
integrators = {{ rotational = {ab4}, translational = {ab4}, rotational_position = {ab4}, translational_position = {ab4} }}
[initial]
altitude_ft = {altitude_ft}
velocity_ned_fps = [0.0, {east_fps}, 0.0]
properties = {{ "aero/parameter/CD" = 0.0 }}
[planet]
{planet}
[log]
rate_hz = 10.0
signals = {json.dumps(SIGNALS)}
[stop]
ground_contact = false
"""


def sphere(radius_ft: float, gm_ft3_s2: float, rotation_rad_s: float) -> str:
    return (f'radius_ft = {radius_ft!r}\ngm_ft3_s2 = {gm_ft3_s2!r}\nj2 = 0.0\nrotation_rate_rad_s = {rotation_rad_s!r}\n'
            f'gravity = "spherical"')


def fly(tmp_path, planet: str, altitude_ft: float, east_fps: float, duration_s: float, rate_hz: float):
    result = run_scenario(parse_scenario(scenario_text(planet, altitude_ft, east_fps, duration_s, rate_hz)),
                          tmp_path / f"{rate_hz:g}")
    assert result.record.status == "completed", result.record.stop_reason
    return result


def random_planet(seed: int) -> tuple[float, float, float]:
    """Radius [ft], GM [ft^3/s^2] (surface gravity 5-60 ft/s^2) and a start 5-20 % of the radius up [ft]."""
    rng = np.random.default_rng(seed)
    radius = rng.uniform(2e5, 2e6)
    return radius, rng.uniform(5.0, 60.0) * radius**2, rng.uniform(0.05, 0.2) * radius


def radial_fall_time_s(r_ft, r0_ft: float, gm_ft3_s2: float):
    """Two-body radial fall from rest at ``r0``: the time to reach ``r`` (Kepler's degenerate ellipse)."""
    x = np.asarray(r_ft) / r0_ft
    return math.sqrt(r0_ft**3 / (2 * gm_ft3_s2)) * (np.sqrt(x * (1 - x)) + np.arccos(np.sqrt(x)))


def kepler_from_apoapsis(t_s, r0_ft: float, v0_fps: float, gm_ft3_s2: float):
    """Radius [ft] and inertial angle travelled [rad] after ``t`` of a body at ``r0`` moving
    perpendicular to its radius at ``v0`` (below the circular speed: ``r0`` is the apoapsis)."""
    a = 1.0 / (2.0 / r0_ft - v0_fps**2 / gm_ft3_s2)
    e = r0_ft / a - 1.0
    mean = math.pi + math.sqrt(gm_ft3_s2 / a**3) * np.asarray(t_s)
    eccentric = mean.copy()
    for _ in range(60):  # Newton on Kepler's equation
        eccentric -= (eccentric - e * np.sin(eccentric) - mean) / (1 - e * np.cos(eccentric))
    true = 2 * np.arctan2(np.sqrt(1 + e) * np.sin(eccentric / 2), np.sqrt(1 - e) * np.cos(eccentric / 2))
    return a * (1 - e * np.cos(eccentric)), np.unwrap(true) - math.pi


def errors_at_two_rates(tmp_path, planet, altitude_ft, east_fps, duration_s, error_of):
    errors = []
    for rate in RATES_HZ:
        trace = fly(tmp_path, planet, altitude_ft, east_fps, duration_s, rate).trace
        errors.append(error_of(trace))
    return np.array(errors)


def assert_converges(errors: np.ndarray, bound: np.ndarray) -> None:
    """Small at the finer step (below ``bound``) and falling by the integrator's order."""
    coarse, fine = errors
    assert np.all(fine < bound), (errors, bound)
    assert np.all((HALVED_STEP_RATIO[0] < coarse / fine) & (coarse / fine < HALVED_STEP_RATIO[1])), errors


@pytest.mark.jsbsim
@pytest.mark.parametrize("seed", [1, 2])
def test_circular_orbit_period_on_a_rotating_sphere(tmp_path, seed):
    radius, gm, _ = random_planet(seed)
    r0 = radius + 1.0e4
    v_inertial = math.sqrt(gm / r0)
    period_s = 2 * math.pi * math.sqrt(r0**3 / gm)
    omega = np.random.default_rng(seed + 100).uniform(-0.3, 0.3) * 2 * math.pi / period_s  # either way round
    start_fps = v_inertial - omega * r0  # eastward, relative to the turning ground

    def error(trace):
        t = trace["time_s"].to_numpy()
        longitude = np.unwrap(trace["position/long-gc-rad"].to_numpy())
        inertial_angle = longitude + omega * t
        one_turn = np.interp(2 * math.pi, inertial_angle, t)  # the period, as flown
        return [abs(one_turn - period_s) / period_s,
                np.max(np.abs(trace["position/radius-to-vehicle-ft"].to_numpy() - r0)) / r0]

    errors = errors_at_two_rates(tmp_path, sphere(radius, gm, omega), 1.0e4, start_fps,
                                 round(1.02 * period_s, 1), error)
    assert_converges(errors, bound=np.array([1e-6, 1e-6]))  # period and radius, relative


@pytest.mark.jsbsim
@pytest.mark.parametrize("seed", [3, 4])
def test_dropped_body_fall_time_on_a_sphere(tmp_path, seed):
    radius, gm, height = random_planet(seed)
    r0 = radius + height
    fall_s = float(radial_fall_time_s(radius, r0, gm))

    def error(trace):  # the time each radius is reached, against the time it was logged
        t, r = trace["time_s"].to_numpy()[1:], trace["position/radius-to-vehicle-ft"].to_numpy()[1:]
        assert r[-1] < radius + 0.15 * height  # fell most of the way
        return [np.max(np.abs(radial_fall_time_s(r, r0, gm) - t)) / fall_s]

    errors = errors_at_two_rates(tmp_path, sphere(radius, gm, 0.0), height, 0.0, round(0.95 * fall_s, 1), error)
    assert_converges(errors, bound=np.array([1e-6]))
    # not the flat-Earth answer: gravity weakens with height (by 10-40 % at the start here)
    assert fall_s > 1.02 * math.sqrt(2 * height / (gm / radius**2))


@pytest.mark.jsbsim
@pytest.mark.parametrize("seed", [5, 6])
def test_a_falling_body_is_deflected_east_by_the_planets_rotation(tmp_path, seed):
    radius, gm, height = random_planet(seed)
    r0 = radius + height
    omega = np.random.default_rng(seed + 100).uniform(0.05, 0.5) * math.sqrt(gm / r0**3)
    duration_s = round(0.9 * float(radial_fall_time_s(radius, r0, gm)), 1)
    # at rest on the turning planet: in inertial space a Kepler ellipse from its apoapsis, at omega * r0
    deflection = {}

    def error(trace):
        t = trace["time_s"].to_numpy()
        r_kepler, angle = kepler_from_apoapsis(t, r0, omega * r0, gm)
        east_rad = angle - omega * t  # ahead of the ground point it was dropped from
        deflection["rad"] = east_rad[-1]
        longitude = np.unwrap(trace["position/long-gc-rad"].to_numpy())
        return [np.max(np.abs(trace["position/radius-to-vehicle-ft"].to_numpy() - r_kepler)) / height,
                np.max(np.abs(longitude - east_rad)) / east_rad[-1]]

    errors = errors_at_two_rates(tmp_path, sphere(radius, gm, omega), height, 0.0, duration_s, error)
    # radius relative to the drop; longitude relative to the deflection; the Kepler solution itself
    # is exact, so the longitude's error is JSBSim's alone (1e-9 of the deflection, 1e-12 rad)
    assert_converges(errors[:, :1], bound=np.array([1e-7]))
    assert np.all(errors[:, 1] < 1e-6)
    assert deflection["rad"] * radius > 100.0  # hundreds to thousands of feet east


@pytest.mark.jsbsim
def test_slow_rotation_deflects_as_the_textbook_says(tmp_path):
    """The first-order Coriolis deflection, (1/3) omega g t^3, for a slow spin and a short drop."""
    radius, gm, height, omega = 2.0e7, 1.4e16, 2000.0, 7.292115e-5 * 3  # 3 Earth rotation rates
    g = gm / (radius + height) ** 2 - omega**2 * (radius + height)  # less the centrifugal acceleration
    fall_s = math.sqrt(2 * height / g)
    trace = fly(tmp_path, sphere(radius, gm, omega), height, 0.0, round(0.98 * fall_s, 2), 100.0).trace
    t = trace["time_s"].to_numpy()[-1]
    east_ft = trace["position/long-gc-rad"].to_numpy()[-1] * radius
    # 3 ft after an 11-s fall; first order leaves out terms of (omega t)^2 = 6e-6 (measured: 4.9e-6)
    assert east_ft == pytest.approx(omega * g * t**3 / 3, rel=5e-5)


@pytest.mark.jsbsim
def test_an_orbit_across_the_date_line_is_checked_with_its_longitude_as_an_angle(tmp_path):
    """sortie check's comparison (the shipped manifest) against three "sources": Kepler's longitude,
    sampled at 2 Hz in [-180, 180), 1e-4 deg apart: the band stays 2e-4 deg wide through the jump."""
    import pandas as pd

    from sortie.runner.record.manifest import load_manifest
    from sortie.runner.studies.check import compare_sources

    radius, gm, _ = random_planet(7)
    r0 = radius + 1.0e4
    period_s = 2 * math.pi * math.sqrt(r0**3 / gm)
    trace = fly(tmp_path, sphere(radius, gm, 0.0), 1.0e4, math.sqrt(gm / r0), round(0.7 * period_s, 1), 100.0).trace
    assert trace["position/long-gc-deg"].min() < -100.0 < 100.0 < trace["position/long-gc-deg"].max()  # it crossed
    t = np.arange(0.0, trace["time_s"].iloc[-1], 0.5)
    sources = {f"kepler{offset:+g}": pd.DataFrame({"time_s": t, "position/long-gc-deg":
                                                   (360.0 * t / period_s + offset + 180.0) % 360.0 - 180.0})
               for offset in (-1e-4, 0.0, 1e-4)}
    row = compare_sources("orbit", trace, sources, load_manifest()).row("position/long-gc-deg")
    assert row.within and "wrap" in row.note
    assert row.band_width_max == pytest.approx(2e-4, rel=1e-6) and row.nearest_max_abs < 1e-4


@pytest.mark.jsbsim
def test_the_planet_flown_is_recorded_and_a_planet_file_is_read_as_jsbsim_reads_it(tmp_path):
    (tmp_path / "moon.xml").write_text(
        '<?xml version="1.0"?>\n<planet name="Moon">\n  <semimajor_axis unit="M">1738100.0</semimajor_axis>\n'
        '  <semiminor_axis unit="KM">1738.1</semiminor_axis>\n  <rotation_rate unit="DEG/SEC">1.525e-4</rotation_rate>\n'
        '  <GM unit="M3/SEC2">4.9048695e12</GM>\n  <J2>0.0</J2>\n</planet>\n', encoding="utf-8")
    text = scenario_text('file = "moon.xml"\ngravity = "spherical"', 1000.0, 0.0, 1.0, 100.0)
    (tmp_path / "moon.toml").write_text(text, encoding="utf-8")
    scenario = load_scenario(tmp_path / "moon.toml")
    result = run_scenario(scenario, tmp_path / "run")
    planet = scenario.planet
    # JSBSim read the same radius and GM as sortie did (its own unit factors)
    assert result.trace["inertial/sea-level-radius_ft"].iloc[0] == pytest.approx(planet.semimajor_axis_ft, rel=1e-12)
    r = result.trace["position/radius-to-vehicle-ft"].iloc[0]
    assert result.trace["accelerations/gravity-ft_sec2"].iloc[0] == pytest.approx(planet.gm_ft3_s2 / r**2, rel=1e-9)
    recorded = json.loads((result.run_dir / "run.json").read_text())["scenario"]["planet"]
    metadata = json.loads(pq.read_schema(result.run_dir / "trace.parquet").metadata[b"planet"])
    for record in (recorded, metadata):
        assert record["semimajor_axis_ft"] == planet.semimajor_axis_ft and record["gm_ft3_s2"] == planet.gm_ft3_s2
        assert record["rotation_rate_rad_s"] == pytest.approx(math.radians(1.525e-4), rel=1e-15)
        assert record["source"] == str((tmp_path / "moon.xml").resolve()) and record["gravity"] == "spherical"
