"""The NESC F-16 built from its DAVE-ML files, in JSBSim: trim at case 11 and the autopilot holding it."""

from __future__ import annotations

import pytest

from sortie.runner.flight.earth_trim import refine_level_over_earth
from sortie.runner.flight.fdm import create_fdm

# NESC check case 11 (nesc_case11.py): 10 013 ft above KFFA, 400 ft/s north and east, heading 45 deg
CASE_11 = {"ic/lat-geod-deg": 36.01916667, "ic/long-gc-deg": -75.67444444, "ic/h-sl-ft": 10013.050968,
           "ic/psi-true-deg": 45.0, "ic/vt-fps": 565.685424949238, "ic/gamma-deg": 0.0}  # position first, as the runner
# At t = 0 of the NESC histories (Atmos_11_sim_02, _04, _05): trimmed pitch attitude and body aero forces
NESC_THETA_DEG = (2.643330876, 2.63872639635, 2.6389261150480663)
NESC_AERO_X_LBF = (-1419.334281, -1420.44198427, -1420.326904051171)
NESC_AERO_Z_LBF = (-20423.73475, -20401.3025899, -20401.300545620466)


@pytest.fixture
def trimmed_f16():
    fdm = create_fdm("f16_nesc")
    for name, value in CASE_11.items():
        fdm[name] = value
    fdm.run_ic()
    fdm.do_trim(0)  # longitudinal: elevator (pitch trim) and throttle, wings level
    return fdm


@pytest.mark.jsbsim
def test_trim_lies_within_the_nesc_simulations(trimmed_f16):
    fdm = trimmed_f16
    for value, spread in ((fdm["attitude/theta-deg"], NESC_THETA_DEG), (fdm["aero/force/X_lbs"], NESC_AERO_X_LBF),
                          (fdm["aero/force/Z_lbs"], NESC_AERO_Z_LBF)):
        assert min(spread) <= value <= max(spread)
    # the README of the F-16 package: stick 12.96 % aft, throttle 13.9 %, horizontal tail -3.24 deg
    assert -fdm["fcs/pitch-trim-cmd-norm"] == pytest.approx(0.1296, abs=0.001)
    assert fdm["daveml/control/PWR-pct"] == pytest.approx(13.90, abs=0.05)
    assert fdm["fcs/elevator-pos-deg"] == pytest.approx(-3.241, abs=0.01)


@pytest.mark.jsbsim
def test_autopilot_captures_altitude_and_heading_steps(trimmed_f16):
    # F16_control.dml's autopilot: +100 ft and +15 deg of heading commanded at once (cases 13.1 and 13.3 together)
    fdm = trimmed_f16
    keas = fdm["velocities/ve-kts"]
    for name, value in (("sasOn", 1.0), ("apOn", 1.0), ("altCmd-ft", 10113.0), ("keasCmd-nmi_h", keas),
                        ("baseChiCmd-deg", 60.0)):
        fdm[f"daveml/control/{name}"] = value
    max_bank_deg = 0.0
    while fdm.get_sim_time() < 15.0:
        fdm.run()
        max_bank_deg = max(max_bank_deg, fdm["attitude/phi-deg"])
    assert 28.0 < max_bank_deg < 40.0  # the law commands its 30-deg bank limit; the LQR overshoots it a little
    # type-0 loops (no integrators): small steady offsets remain (README of the F-16 package)
    assert fdm["position/h-sl-ft"] == pytest.approx(10113.0, abs=5.0)
    assert fdm["attitude/psi-deg"] == pytest.approx(60.0, abs=1.0)
    assert fdm["velocities/ve-kts"] == pytest.approx(keas, abs=1.0)


@pytest.mark.jsbsim
def test_level_over_the_earth_holds_altitude_where_jsbsims_trim_climbs(trimmed_f16):
    # JSBSim's trim flies straight in the Earth-fixed frame; the refinement turns with the horizon
    straight = trimmed_f16
    level = create_fdm("f16_nesc")
    for name, value in CASE_11.items():
        level[name] = value
    level.run_ic()
    level.do_trim(0)
    refine_level_over_earth(level, "f16_nesc")
    assert level["velocities/q-rad_sec"] == pytest.approx(-565.685 / 20.9e6, rel=0.01)  # V / R, nose down
    assert level["velocities/ve-kts"] == pytest.approx(287.981165, abs=1e-6)  # the KEAS the case-13 scenarios command
    # sim-05 of the NESC histories at t = 0: theta 2.638926 deg
    assert level["attitude/theta-deg"] == pytest.approx(2.638926, abs=1e-4)
    for fdm in (straight, level):
        fdm.set_dt(1.0 / 120.0)
        while fdm.get_sim_time() < 30.0:
            fdm.run()
    assert straight["position/geod-alt-ft"] - 10013.0 > 3.0
    assert abs(level["position/geod-alt-ft"] - 10013.0) < 0.05


def test_refine_with_is_only_for_the_level_over_earth_trim():
    from sortie.errors import ScenarioError
    from sortie.runner.scenario.parse import parse_scenario

    text = ('[scenario]\nname = "t"\ndescription = ""\naircraft = "f16_nesc"\nduration_s = 1.0\ntrim = "{trim}"\n'
            '[initial]\naltitude_ft = 10000.0\nvt_fps = 500.0\nrefine_with = {{ "daveml/control/apOn" = 1.0 }}\n')
    scenario = parse_scenario(text.format(trim="level-over-earth"))
    assert dict(scenario.initial.refine_with) == {"daveml/control/apOn": 1.0}
    with pytest.raises(ScenarioError, match='initial.refine_with: expected it only with scenario.trim = "level-over-earth"'):
        parse_scenario(text.format(trim="longitudinal"))


@pytest.mark.jsbsim
def test_gnc_autopilot_circles_the_equator_date_line_point():
    # F16_gnc.dml, translated like F16_control.dml: with selectCircumnavigator_disc = 0 it flies a
    # 3-nm counter-clockwise circle about latitude 0, longitude 180 (README of the F-16 package)
    import math

    fdm = create_fdm("f16_nesc_gnc")
    for name, value in (("ic/lat-geod-deg", 0.0), ("ic/long-gc-deg", -179.95), ("ic/h-sl-ft", 10013.0),
                        ("ic/psi-true-deg", 45.0), ("ic/vt-fps", 565.685), ("ic/gamma-deg", 0.0)):
        fdm[name] = value
    for name, value in (("altCmd-ft", 10013.0), ("keasCmd-nmi_h", 287.98)):
        fdm[f"daveml/control/{name}"] = value
    fdm.run_ic()
    fdm.do_trim(0)
    for name in ("sasOn", "apOn"):
        fdm[f"daveml/control/{name}"] = 1.0
    distances_nm, lon_signs = [], set()
    while fdm.get_sim_time() < 360.0:  # a circle takes about 3.5 min
        fdm.run()
        lat, lon = fdm["position/lat-geod-deg"], fdm["position/long-gc-deg"]
        lon_signs.add(lon > 0)
        if fdm.get_sim_time() > 150.0:  # once on the circle (it first flies out to 5.1 nm)
            d_lon = (lon - 180.0 + 180.0) % 360.0 - 180.0
            distances_nm.append(math.hypot(lat, d_lon) * 60.0)  # at the equator: 1 deg = 60 nm
    assert lon_signs == {True, False}  # it crosses the date line
    # type-0 loops: it settles 0.07 nm outside the commanded 3 nm
    assert 3.0 < min(distances_nm) and max(distances_nm) < 3.15
