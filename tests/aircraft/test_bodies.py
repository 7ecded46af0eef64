"""Bodies without engine or controls (the NESC sphere and brick): optional sections, parameters, slugs."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from sortie.aircraft import load_aircraft_table, render_aircraft_files
from sortie.errors import ModelError
from sortie.units import LB, SLUG


def test_a_body_without_propulsion_or_controls_has_no_engine_files_nor_channels():
    files = render_aircraft_files(load_aircraft_table("nesc-sphere"))
    assert list(files) == ["nesc-sphere.xml"]
    root = ET.fromstring(files["nesc-sphere.xml"].split("\n", 2)[2])
    assert root.find("propulsion") is None and root.find("flight_control") is None
    assert [axis.get("name") for axis in root.findall("aerodynamics/axis")] == ["DRAG", "SIDE", "LIFT", "ROLL",
                                                                                "PITCH", "YAW"]


def test_parameters_are_declared_properties_that_formulas_use():
    root = ET.fromstring(render_aircraft_files(load_aircraft_table("nesc-brick"))["nesc-brick.xml"].split("\n", 2)[2])
    declared = {p.text: float(p.get("value")) for p in root.findall("aerodynamics/property")}
    assert declared == {"aero/parameter/CD": 0.01, "aero/parameter/Clp": -1.0, "aero/parameter/Clr": 0.0,
                        "aero/parameter/Cmq": -1.0, "aero/parameter/Cnp": 0.0, "aero/parameter/Cnr": -1.0}
    cm = root.find("aerodynamics/function[@name='aero/coefficient/Cm']")
    assert [p.text for p in cm.iter("property")] == ["aero/parameter/Cmq", "aero/qhat"]


def test_slug_masses_become_pounds():
    root = ET.fromstring(render_aircraft_files(load_aircraft_table("nesc-brick"))["nesc-brick.xml"].split("\n", 2)[2])
    weight = root.find("mass_balance/emptywt")
    assert weight.get("unit") == "LBS"
    assert float(weight.text) == pytest.approx(0.155404754 * SLUG / LB, rel=1e-15)


def test_a_parameter_named_like_a_symbol_is_rejected(tmp_path):
    text = (load_aircraft_table("nesc-brick").path.read_text(encoding="utf-8")
            .replace('Clp = { property = "aero/parameter/Clp"', 'p_b = { property = "aero/parameter/Clp"'))
    folder = tmp_path / "nesc-brick"
    folder.mkdir()
    (folder / "model.toml").write_text(text, encoding="utf-8")
    with pytest.raises(ModelError, match=r"parameters\.p_b.*also a symbol"):
        load_aircraft_table(folder / "model.toml")
