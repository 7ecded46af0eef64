"""The F-16 assembled from DAVE-ML: the committed XML is a fresh build; descriptions are checked."""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET

import pytest

from sortie.aircraft.daveml.aircraft import (
    list_daveml_aircraft,
    load_daveml_aircraft,
    render_daveml_aircraft_files,
    render_daveml_system,
)
from sortie.aircraft.daveml.reader import read_daveml
from sortie.aircraft.table import AIRCRAFT_DIR
from sortie.errors import DaveMLError

F16 = AIRCRAFT_DIR / "f16_nesc"


@pytest.mark.parametrize("name", list_daveml_aircraft())
def test_committed_files_equal_a_fresh_build(name):
    aircraft = load_daveml_aircraft(name)
    for relative, text in render_daveml_aircraft_files(aircraft).items():
        committed = (aircraft.directory / relative).read_text(encoding="utf-8")
        assert committed == text, f"aircraft/{name}/{relative} is stale: run `sortie build-aircraft {name}`"


def test_f16_mass_properties_and_geometry_come_from_the_files():
    root = ET.parse(F16 / "f16_nesc.xml").getroot()
    mass = root.find("mass_balance")
    assert float(mass.find("ixx").text) == 9496.0 and float(mass.find("izz").text) == 63100.0
    assert float(mass.find("ixz").text) == -982.0  # JSBSim's sign: minus the product of inertia
    assert float(mass.find("emptywt").text) == pytest.approx(20500.0, abs=0.01)  # 637.1595 slug
    # c.g. at 25 % MAC, 10 % of the 11.32-ft chord ahead of the 35 % reference: 13.584 in forward
    assert float(mass.find("location[@name='CG']/x").text) == pytest.approx(-13.584)
    metrics = root.find("metrics")
    assert [float(metrics.find(t).text) for t in ("wingarea", "wingspan", "chord")] == [300.0, 30.0, 11.32]
    axes = [axis.get("name") for axis in root.iter("axis")]
    assert axes == ["X", "Y", "Z", "ROLL", "PITCH", "YAW"]
    names = [f.get("name") for f in root.find("aerodynamics").findall("function")]
    # the control law comes before the models that read its outputs
    assert names.index("daveml/control/el-deg") < names.index("daveml/aero/el-deg") < names.index("daveml/aero/cx")
    assert names.index("daveml/control/PWR-pct") < names.index("daveml/prop/FEX-lbf")


def test_a_dml_file_renders_as_a_system():
    root = ET.fromstring(render_daveml_system(read_daveml(F16 / "daveml" / "F16_prop.dml"), "prop").split("-->", 1)[1])
    assert root.tag == "system"
    assert [p.text for p in root.findall("property")] == ["daveml/prop/PWR-pct", "daveml/prop/ALT-ft", "daveml/prop/RMACH"]


def _copy(tmp_path, edit):
    folder = tmp_path / "f16_nesc"
    shutil.copytree(F16, folder)
    path = folder / "daveml.toml"
    path.write_text(edit(path.read_text()))
    return path


@pytest.mark.parametrize(("edit", "message"), [
    (lambda t: t.replace('[models.inertia]', '[models.inertia]\nweight = 1'), "models.inertia.weight: unknown key 'weight'"),
    (lambda t: t.replace('cx = ', 'cxx = ', 1) if 'cx = ' in t else t.replace('"cx"', '"cxx"'),
     "aerodynamics.force_coefficients: value 'cxx' is not a variable of F16_aero.dml"),
    (lambda t: t.replace('{ model = "control", variable = "el" }', '{ model = "controls", variable = "el" }', 1),
     "models.aero.inputs.el.model: value 'controls' is not a model of the description"),
    (lambda t: t.replace('units = "deg" }', 'units = "ft" }', 1), "cannot convert 'ft' \\(length\\) to 'deg' \\(angle\\)"),
    (lambda t: t.replace('\nvt = {', '\ncx = {'), "binding 'cx' is not an input of the model"),
])
def test_bad_descriptions_are_one_line_errors(tmp_path, edit, message):
    path = _copy(tmp_path, edit)
    with pytest.raises(DaveMLError, match=message) as caught:
        render_daveml_aircraft_files(load_daveml_aircraft(path))
    assert "\n" not in str(caught.value)
