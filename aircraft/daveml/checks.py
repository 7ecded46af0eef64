"""A DAVE-ML file's own check cases (``checkData``), set up for evaluation inside JSBSim.

The model is rendered alone into a minimal JSBSim aircraft whose inputs are free properties;
the runner sets each case's inputs, reads the outputs and compares them within the file's
tolerances (:mod:`sortie.runner.flight.daveml_check`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

from sortie.aircraft.daveml.model import CheckCase, DaveModel
from sortie.aircraft.daveml.render import RenderedModel, render_model
from sortie.aircraft.daveml.units import conversion_factor
from sortie.errors import DaveMLError

CHECK_AIRCRAFT_NAME = "daveml_check"


@dataclass(frozen=True)
class CheckPoint:
    """One output to compare: its property, the expected value and tolerance in the variable's unit."""

    signal: str
    property: str
    expected: float
    tolerance: float


@dataclass(frozen=True)
class CheckSetup:
    """A case as properties: what to set, what to read."""

    case: str
    inputs: dict[str, float]  # property -> value (every input of the model: unlisted ones at their initial value)
    outputs: tuple[CheckPoint, ...]


def check_setups(model: DaveModel, rendered: RenderedModel) -> tuple[CheckSetup, ...]:
    """Each ``staticShot`` of ``model`` as properties and values in the variables' units."""
    return tuple(_setup(model, rendered, case) for case in model.checks)


def _setup(model: DaveModel, rendered: RenderedModel, case: CheckCase) -> CheckSetup:
    where = f"{model.path}: checkData staticShot {case.name!r}"
    inputs = {name: model.variables[var_id].initial_value or 0.0 for var_id, name in rendered.input_properties.items()}
    for signal in case.inputs:
        variable = model.by_name(signal.name)
        if variable.var_id not in rendered.input_properties:
            raise DaveMLError(f"{where}: input {signal.name!r} is not a free input of the model")
        factor = conversion_factor(signal.units, variable.units, where=f"{where} input {signal.name!r}")
        inputs[rendered.input_properties[variable.var_id]] = signal.value * factor
    outputs = []
    for signal in case.outputs:
        variable = model.by_name(signal.name)
        factor = conversion_factor(signal.units, variable.units, where=f"{where} output {signal.name!r}")
        outputs.append(CheckPoint(signal.name, rendered.properties[variable.var_id], signal.value * factor,
                                  abs(signal.tolerance * factor)))
    return CheckSetup(case=case.name, inputs=inputs, outputs=tuple(outputs))


def render_check_aircraft(model: DaveModel, prefix: str) -> tuple[str, RenderedModel]:
    """The text of a JSBSim aircraft holding only ``model`` (inputs free), and the rendering."""
    rendered = render_model(model, prefix)
    root = ET.Element("fdm_config", name=CHECK_AIRCRAFT_NAME, version="2.0", release="BETA")
    header = ET.SubElement(root, "fileheader")
    ET.SubElement(header, "description").text = f"Check shell for {model.path.name}: the model alone, inputs free."
    metrics = ET.SubElement(root, "metrics")
    for tag, unit in (("wingarea", "FT2"), ("wingspan", "FT"), ("chord", "FT")):
        ET.SubElement(metrics, tag, unit=unit).text = "1.0"
    metrics.append(_origin("AERORP"))
    mass = ET.SubElement(root, "mass_balance")
    for tag in ("ixx", "iyy", "izz"):
        ET.SubElement(mass, tag, unit="SLUG*FT2").text = "1.0"
    ET.SubElement(mass, "emptywt", unit="LBS").text = "1.0"
    mass.append(_origin("CG"))
    ET.SubElement(root, "ground_reactions")
    ET.SubElement(root, "flight_control", name="inputs").extend(rendered.declarations)
    ET.SubElement(root, "aerodynamics").extend(rendered.functions)  # where the aircraft build puts them
    ET.indent(root, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n", rendered


def _origin(name: str) -> ET.Element:
    location = ET.Element("location", name=name, unit="IN")
    for axis in "xyz":
        ET.SubElement(location, axis).text = "0.0"
    return location
