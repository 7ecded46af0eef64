"""Trim with JSBSim's trimmer across the F-18's envelope, checked against an independent solution."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from sortie.errors import TrimError
from sortie.runner.flight.trim import trim_aircraft

G = 9.80665
F18 = {"mass": 15118.35, "S": 37.16, "Tm": 49817.6}


def isa(h_ft):
    """ISA troposphere: density [kg/m^3], speed of sound [m/s]."""
    temperature = 288.15 - 0.0065 * h_ft * 0.3048
    return 1.225 * (temperature / 288.15) ** 4.2558797, math.sqrt(1.4 * 287.05287 * temperature)


def f18_level_flight(mach, h_ft):
    """Solve Table 2.2 + Box 2.1 for level flight: (alpha [deg], delta_e [deg], eta) or None."""
    rho, a = isa(h_ft)
    qs = 0.5 * rho * (mach * a) ** 2 * F18["S"]
    weight = F18["mass"] * G

    def elevator(alpha):  # Cm = 0 with q = 0
        return (-0.00437 * alpha - 0.1885) / 0.0196

    def cl(alpha):
        de = elevator(alpha)
        return 0.0751 * alpha + 0.0144 * de + 0.732 if alpha < 10 else -0.00148 * alpha**2 + 0.106 * alpha + 0.0144 * de + 0.569

    def cd(alpha):
        return 0.0013 * alpha**2 - 0.00438 * alpha + 0.1423 if alpha < 20 else -0.0000348 * alpha**2 + 0.0473 * alpha - 0.3580

    def normal_force_excess(alpha):  # L + T sin(alpha) - W with T cos(alpha) = D
        return qs * cl(alpha) + qs * cd(alpha) * math.tan(math.radians(alpha)) - weight

    alphas = np.linspace(-5, 35, 401)
    excess = [normal_force_excess(x) for x in alphas]
    crossing = next((i for i in range(len(alphas) - 1) if excess[i] <= 0 < excess[i + 1] or excess[i] >= 0 > excess[i + 1]), None)
    if crossing is None:
        return None  # beyond maximum lift
    alpha = brentq(normal_force_excess, alphas[crossing], alphas[crossing + 1], xtol=1e-12)
    eta = qs * cd(alpha) / math.cos(math.radians(alpha)) / (rho / 1.225 * F18["Tm"])
    return alpha, elevator(alpha), eta


# lowest: 100 ft, with the F-18's wheels (2 m below the CG) clear of the runway
GRID = [(m, h) for m in (0.2, 0.25, 0.3, 0.35) for h in (100.0, 5000.0, 10000.0, 15000.0)]


@pytest.mark.jsbsim
@pytest.mark.parametrize(("mach", "altitude_ft"), GRID, ids=[f"M{m}-{h:.0f}ft" for m, h in GRID])
def test_f18_trims_where_level_flight_is_possible(mach, altitude_ft):
    expected = f18_level_flight(mach, altitude_ft)
    feasible = expected is not None and expected[2] <= 1.0 and -25 <= expected[1] <= 10
    if expected is not None and 0.98 < expected[2] < 1.02:
        # at the thrust limit the 0.3 % model differences decide: either outcome, for the right reason
        try:
            assert trim_aircraft("f18", mach, altitude_ft).commands["fcs/throttle-cmd-norm"] > 0.97
        except TrimError as exc:
            assert "more thrust than the engine gives" in str(exc)
        return
    if not feasible:
        with pytest.raises(TrimError, match="no full trim"):
            trim_aircraft("f18", mach, altitude_ft)
        return
    result = trim_aircraft("f18", mach, altitude_ft)
    alpha_deg, elevator_deg, eta = expected
    # The reference uses flat-Earth g = 9.80665 m/s^2 and the textbook ISA; JSBSim has WGS-84
    # gravity, Earth rotation (about 0.3 % less apparent weight at the equator) and its own
    # atmosphere constants. Measured differences: alpha <= 0.08 deg, eta <= 0.3 %.
    assert_allclose(result.state["alpha_deg"], alpha_deg, atol=0.12)
    assert_allclose(result.surfaces["fcs/elevator-pos-deg"], elevator_deg, atol=0.05)
    assert_allclose(result.commands["fcs/throttle-cmd-norm"], eta, rtol=1e-2)
    assert_allclose(result.state["mach"], mach, rtol=1e-9)
    assert max(abs(v) for v in result.residuals.values()) < 1e-2


def test_f18_envelope_covers_the_sample_simulation_band():
    """The independent solution says level flight is possible over most of M 0.2-0.35, 0-15 000 ft."""
    feasible = [(m, h) for m, h in GRID if (s := f18_level_flight(m, h)) and s[2] <= 1.0]
    assert len(feasible) >= 12
    assert (0.3, 5000.0) in feasible and (0.25, 15000.0) in feasible


@pytest.mark.jsbsim
@pytest.mark.parametrize(("mach", "altitude_ft", "needed"), [(0.6, 10000.0, "3.46"), (0.35, 100.0, "1.00")])
def test_f18_beyond_thrust_limit_fails_with_reason(mach, altitude_ft, needed):
    with pytest.raises(TrimError) as info:
        trim_aircraft("f18", mach, altitude_ft)
    message = str(info.value)
    assert f"Mach {mach:g}, {altitude_ft:g} ft" in message
    assert "more thrust than the engine gives" in message
    assert f"needs {needed}" in message


@pytest.mark.jsbsim
@pytest.mark.parametrize(("mach", "altitude_m"), [(0.5, 6000.0), (0.8, 6000.0), (0.5, 9000.0), (0.8, 9000.0)])
def test_pss_trims_at_its_study_conditions(mach, altitude_m):
    altitude_ft = altitude_m / 0.3048
    result = trim_aircraft("pss", mach, altitude_ft)
    rho, a = isa(altitude_ft)
    qs = 0.5 * rho * (mach * a) ** 2 * 20.07
    alpha_rad = 2718.0 * G / qs / 4.35  # CL = CL_alpha * alpha; thrust's lift component is < 0.1 %
    # Flat-Earth reference against JSBSim's rotating, curved Earth (apparent weight 0.4-0.8 % lower
    # at these speeds) and its atmosphere: measured differences up to 1.3 %.
    assert_allclose(math.radians(result.state["alpha_deg"]), alpha_rad, rtol=2e-2)
    assert_allclose(result.surfaces["fcs/elevator-pos-rad"], -0.435 / 1.07 * math.radians(result.state["alpha_deg"]), rtol=1e-3)
    assert 0.0 < result.commands["fcs/throttle-cmd-norm"] < 1.0


@pytest.mark.jsbsim
@pytest.mark.parametrize(("aircraft", "mach", "altitude_ft"), [("c172p", 0.12, 3000.0), ("737", 0.5, 20000.0)])
def test_stock_aircraft_trim(aircraft, mach, altitude_ft):
    result = trim_aircraft(aircraft, mach, altitude_ft)
    assert result.aircraft == aircraft
    assert abs(result.state["gamma_deg"]) < 0.05
    assert 0.0 < result.state["alpha_deg"] < 10.0


@pytest.mark.jsbsim
def test_airborne_trim_with_the_wheels_on_the_ground_says_so():
    with pytest.raises(TrimError, match=r"the wheels are on the ground there .*trim = \"ground\""):
        trim_aircraft("f18", 0.3, 0.0)


@pytest.mark.jsbsim
def test_an_engine_run_ic_leaves_stopped_is_started_again(tmp_path):
    """The stock c182's piston engine, started before ``run_ic()``, is stopped by it; without starting it
    again no trim exists ("udot doesn't appear to be trimmable", the survey's c182 at every condition)."""
    from sortie.runner.run import run_scenario
    from sortie.runner.scenario.parse import parse_scenario

    result = trim_aircraft("c182", 0.15, 2900.0)
    assert 0.3 < result.commands["fcs/throttle-cmd-norm"] < 1.0  # a powered trim: the engine gives thrust
    text = ('[scenario]\nname = "c182-level"\ndescription = "level flight"\naircraft = "c182"\nduration_s = 2.0\n\n'
            '[initial]\naltitude_ft = 2900.0\nairspeed_kts = 97.7\n')
    run = run_scenario(parse_scenario(text, "c182.toml"), tmp_path)
    assert run.record.status == "completed", run.record.stop_reason
