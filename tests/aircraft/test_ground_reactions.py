"""The F-18's landing gear and store station: placed from the published dimensions, and what
JSBSim makes of them at rest on the runway."""

from __future__ import annotations

import math
import shutil
import xml.etree.ElementTree as ET

import pytest

from sortie.aircraft import AIRCRAFT_DIR, load_aircraft_table
from sortie.errors import ModelError
from sortie.runner.flight.fdm import create_fdm, resolve_aircraft

M_PER_FT = 0.3048


def _contacts():
    root = ET.parse(AIRCRAFT_DIR / "f18" / "f18.xml").getroot()
    contacts = {}
    for contact in root.iter("contact"):
        location = contact.find("location")
        assert location.get("unit") == "M"
        xyz = tuple(float(location.find(axis).text) for axis in "xyz")
        spring = float(contact.find("spring_coeff").text)
        contacts[contact.get("name")] = (contact.get("type"), xyz, spring)
    return contacts


def test_wheels_are_placed_from_the_published_wheelbase_and_track():
    contacts = _contacts()
    nose, left, right = (contacts[n][1] for n in ("NOSE", "LEFT_MAIN", "RIGHT_MAIN"))
    assert [contacts[n][0] for n in ("NOSE", "LEFT_MAIN", "RIGHT_MAIN", "TAIL")] == ["BOGEY"] * 3 + ["STRUCTURE"]
    assert left[0] - nose[0] == pytest.approx(5.42, abs=1e-9)  # wheelbase [m]
    assert right[1] - left[1] == pytest.approx(3.11, abs=1e-9)  # track [m]
    # the nose carries 12 % at rest: the CG lies 12 % of the wheelbase ahead of the main wheels
    assert left[0] / (left[0] - nose[0]) == pytest.approx(0.12, abs=1e-12)


def test_tail_strike_angle_on_the_main_wheels_is_about_14_deg():
    contacts = _contacts()
    main, tail = contacts["LEFT_MAIN"][1], contacts["TAIL"][1]
    rest_z = main[2] + 0.1  # the tyre bottom compressed by the static 0.1 m
    angle_deg = math.degrees(math.atan2(tail[2] - rest_z, tail[0] - main[0]))
    assert angle_deg == pytest.approx(14.0, abs=0.1)


@pytest.fixture(scope="module")
def on_the_runway():
    """The F-18 trimmed on the ground at sea level, engine at idle, brakes off."""
    fdm = create_fdm(resolve_aircraft("f18"), 120.0)
    fdm["ic/terrain-elevation-ft"] = 0.0
    fdm["ic/h-agl-ft"] = 6.6
    fdm["ic/vt-fps"] = 0.0
    fdm.run_ic()
    fdm["simulation/do_simple_trim"] = 2  # JSBSim's ground trim
    return fdm


@pytest.mark.jsbsim
def test_ground_trim_sits_on_three_wheels_with_the_designed_loads(on_the_runway):
    fdm, contacts = on_the_runway, _contacts()
    compression_ft = [fdm[f"gear/unit[{i}]/compression-ft"] for i in range(3)]
    assert all(fdm[f"gear/unit[{i}]/WOW"] == 1.0 for i in range(3))
    loads = [c * contacts[n][2] for c, n in zip(compression_ft, ("NOSE", "LEFT_MAIN", "RIGHT_MAIN"))]
    weight = fdm["inertia/weight-lbs"]
    assert sum(loads) == pytest.approx(weight, rel=0.01)
    assert loads[0] / weight == pytest.approx(0.12, abs=0.01)
    # each strut compressed by about the static 0.1 m; the CG 1.9 m above the runway
    assert [c * M_PER_FT for c in compression_ft] == pytest.approx([0.1] * 3, abs=0.01)
    assert fdm["position/h-agl-ft"] * M_PER_FT == pytest.approx(1.9, abs=0.02)
    assert abs(fdm["attitude/theta-deg"]) < 0.2
    assert fdm["contact/unit[3]/WOW"] == 0.0


@pytest.mark.jsbsim
def test_store_station_is_an_empty_point_mass():
    (station,) = load_aircraft_table("f18").store_stations()
    assert station.name == "centerline"
    assert station.location_m == (0.0, 0.0, -1.0)
    fdm = create_fdm(resolve_aircraft("f18"), 120.0)
    assert fdm[station.weight_property] == 0.0
    empty = fdm["inertia/weight-lbs"]
    fdm[station.weight_property] = 500.0
    fdm.run_ic()
    assert fdm["inertia/weight-lbs"] == pytest.approx(empty + 500.0)


@pytest.mark.parametrize("edit, message", [
    ('nose_load_fraction = 0.12', "nose_load_fraction = 1.5"),
    ('wheelbase = { value = 5.42, unit = "M"', 'wheelbase = { value = 5.42, unit = "FT"'),
])
def test_bad_gear_data_is_rejected(tmp_path, edit, message):
    folder = tmp_path / "f18"
    shutil.copytree(AIRCRAFT_DIR / "f18", folder)
    path = folder / "model.toml"
    text = path.read_text(encoding="utf-8")
    assert edit in text
    path.write_text(text.replace(edit, message), encoding="utf-8")
    with pytest.raises(ModelError, match="ground_reactions"):
        load_aircraft_table(path)


def _rolling(throttle: float):
    """The F-18 rolling on the runway after 10 s at ``throttle`` (about 60 kt at 0.4)."""
    fdm = create_fdm(resolve_aircraft("f18"), 120.0)
    fdm["ic/terrain-elevation-ft"], fdm["ic/h-agl-ft"], fdm["ic/vt-fps"] = 0.0, 6.6, 0.0
    fdm["fcs/throttle-cmd-norm"] = throttle
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()
    fdm["simulation/do_simple_trim"] = 2
    for _ in range(1200):
        fdm.run()
    return fdm


@pytest.mark.jsbsim
def test_right_pedal_steers_the_nose_wheel_right():
    fdm = _rolling(0.4)
    assert abs((fdm["attitude/psi-deg"] + 180.0) % 360.0 - 180.0) < 0.01
    fdm["fcs/rudder-cmd-norm"] = 0.2
    for _ in range(240):
        fdm.run()
    assert fdm["fcs/steer-pos-deg"] == pytest.approx(0.2 * 20.0)  # max_steer 20 deg
    assert 5.0 < fdm["attitude/psi-deg"] < 30.0  # turned right (measured 11.5 deg in 2 s)


@pytest.mark.jsbsim
def test_the_reverser_pushes_forward_with_half_the_available_thrust():
    fdm = _rolling(0.0)
    fdm["fcs/reverse-thrust-cmd-norm"] = 0.5
    fdm.run()
    fdm.run()
    assert fdm["forces/fbx-external-lbs"] == pytest.approx(-0.5 * 11199.5 * fdm["atmosphere/sigma"], rel=1e-3)
    assert fdm["forces/fbx-prop-lbs"] == 0.0  # the engine at idle gives nothing
