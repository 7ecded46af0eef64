"""Render a DAVE-ML model as JSBSim property declarations and ``<function>`` elements.

Every variable becomes one JSBSim property, ``daveml/<prefix>/<varID>-<units>`` (no suffix for
``nd``), holding the value in the file's unit: an input a settable ``<property>`` (or, when bound,
a function converting a JSBSim property into the file's unit), a table output a ``<function>``
holding a ``<table>``, a calculation a ``<function>`` translated from its MathML, a constant a
``<function>`` of its value. They are written in dependency order. A variable's ``minValue`` and
``maxValue`` limit its value (``<max>``/``<min>`` around it); a free input with limits is set at
``daveml/<prefix>/<varID>-<units>`` and read by the model through ``daveml/<prefix>/limited/...``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass

from sortie.aircraft.daveml.mathml import mathml_symbols, mathml_to_xml
from sortie.aircraft.daveml.model import DaveModel, TableFunction
from sortie.aircraft.daveml.units import conversion_factor
from sortie.errors import DaveMLError

MAX_TABLE_DIMENSIONS = 3  # JSBSim's <table>: row, column and table lookups


@dataclass(frozen=True)
class Binding:
    """Where an input of a model comes from: a JSBSim property and the unit it is in."""

    property: str
    units: str
    scale: float = 1.0  # a sign or gain between the two conventions (-1: JSBSim's elevator command is +stick forward)


@dataclass(frozen=True)
class RenderedModel:
    """A model's JSBSim elements and the property of each of its variables."""

    properties: dict[str, str]  # varID -> the JSBSim property holding the variable's value
    input_properties: dict[str, str]  # varID of each free input -> the property to set
    declarations: tuple[ET.Element, ...]  # <property> elements of the free inputs (for <flight_control>)
    functions: tuple[ET.Element, ...]  # <function> elements in dependency order (for <aerodynamics>)

    @property
    def elements(self) -> tuple[ET.Element, ...]:
        """Declarations, then functions."""
        return self.declarations + self.functions


def variable_property(prefix: str, var_id: str, units: str) -> str:
    """The JSBSim property of a variable: its unit is in its name, as JSBSim's own are."""
    suffix = "" if units in ("nd", "") else "-" + "".join(c if c.isalnum() or c == "_" else "_" for c in units)
    return f"daveml/{prefix}/{var_id}{suffix}"


def render_model(model: DaveModel, prefix: str, bindings: Mapping[str, Binding] | None = None) -> RenderedModel:
    """JSBSim elements computing every variable of ``model``.

    Parameters
    ----------
    model
        The model as read.
    prefix
        The model's name in its properties (``daveml/<prefix>/...``).
    bindings
        Input varID -> the JSBSim property it reads; unbound inputs are settable properties.
    """
    bindings = dict(bindings or {})
    tables = model.function_outputs
    free = [v.var_id for v in model.variables.values()
            if v.is_input and v.var_id not in bindings and v.var_id not in tables and v.calculation is None]
    input_properties = {var_id: variable_property(prefix, var_id, model.variables[var_id].units) for var_id in free}
    properties = {}
    for v in model.variables.values():
        limited = v.var_id in input_properties and (v.min_value is not None or v.max_value is not None)
        properties[v.var_id] = variable_property(f"{prefix}/limited" if limited else prefix, v.var_id, v.units)
    for var_id in bindings:
        if var_id not in model.variables or not model.variables[var_id].is_input:
            inputs = ", ".join(v.var_id for v in model.variables.values() if v.is_input)
            raise DaveMLError(f"{model.path}: binding {var_id!r} is not an input of the model; inputs: {inputs}")
    elements: dict[str, ET.Element] = {}
    extra: dict[str, ET.Element] = {}  # the limited copy of a free input, after its declaration
    dependencies: dict[str, set[str]] = {}
    for variable in model.variables.values():
        var_id, where = variable.var_id, f"{model.path}: variable {variable.var_id!r}"
        name = properties[var_id]
        if var_id in bindings:
            elements[var_id] = _bound_input(variable, name, bindings[var_id], where)
            dependencies[var_id] = set()
        elif var_id in tables:
            elements[var_id] = _table_function(model, tables[var_id], name, properties)
            dependencies[var_id] = {i.var_id for i in tables[var_id].inputs}
        elif variable.calculation is not None:
            function = _function(name, variable.description)
            function.append(mathml_to_xml(variable.calculation, properties, where=where))
            elements[var_id] = function
            dependencies[var_id] = mathml_symbols(variable.calculation)
        elif var_id in input_properties:
            declaration = ET.Element("property", value=repr(variable.initial_value or 0.0))
            declaration.text = input_properties[var_id]
            elements[var_id] = declaration
            dependencies[var_id] = set()
            if name != input_properties[var_id]:
                function = _function(name, f"{variable.description} (within its limits)")
                ET.SubElement(function, "property").text = input_properties[var_id]
                extra[var_id] = function
        elif variable.initial_value is not None:
            function = _function(name, variable.description)
            ET.SubElement(function, "value").text = repr(variable.initial_value)
            elements[var_id] = function
            dependencies[var_id] = set()
        else:
            raise DaveMLError(f"{where}: defines no value (no calculation, table, initialValue, nor isInput)")
    for var_id, element in elements.items():
        variable = model.variables[var_id]
        function = extra.get(var_id, element)
        if function.tag == "function" and (variable.min_value is not None or variable.max_value is not None):
            _limit(function, variable)
    ordered = []
    for var_id in _dependency_order(model, dependencies):
        ordered += [elements[var_id]] + ([extra[var_id]] if var_id in extra else [])
    return RenderedModel(properties=properties, input_properties=input_properties,
                         declarations=tuple(e for e in ordered if e.tag == "property"),
                         functions=tuple(e for e in ordered if e.tag == "function"))


def _limit(function: ET.Element, variable) -> None:
    """Wrap the function's value in the variable's minValue/maxValue limits."""
    value = function[-1]
    function.remove(value)
    if variable.max_value is not None:
        upper = ET.Element("min")
        ET.SubElement(upper, "value").text = repr(variable.max_value)
        upper.append(value)
        value = upper
    if variable.min_value is not None:
        lower = ET.Element("max")
        ET.SubElement(lower, "value").text = repr(variable.min_value)
        lower.append(value)
        value = lower
    function.append(value)


def _bound_input(variable, name: str, binding: Binding, where: str) -> ET.Element:
    factor = binding.scale * conversion_factor(binding.units, variable.units, where=f"{where} (bound to {binding.property})")
    scale = f" x {binding.scale!r}" if binding.scale != 1.0 else ""
    function = _function(name, f"{variable.description} (from {binding.property} [{binding.units}]{scale})")
    append_scaled_property(function, binding.property, factor)
    return function


def append_scaled_property(parent: ET.Element, name: str, factor: float) -> None:
    """Append the JSBSim property ``name`` times ``factor`` (the property alone when the factor is 1)."""
    source = ET.Element("property")
    source.text = name
    if factor == 1.0:
        parent.append(source)
    else:
        product = ET.SubElement(parent, "product")
        product.append(source)
        ET.SubElement(product, "value").text = repr(factor)


def _table_function(model: DaveModel, table_function: TableFunction, name: str, properties: Mapping[str, str]) -> ET.Element:
    table = table_function.table
    where = f"{model.path}: function {table_function.name!r} ({table_function.output})"
    dimensions = len(table.breakpoint_ids)
    if dimensions > MAX_TABLE_DIMENSIONS:
        raise DaveMLError(f"{where}: a {dimensions}-dimensional <griddedTableDef> is not supported "
                          f"(JSBSim tables have at most {MAX_TABLE_DIMENSIONS} dimensions)")
    breakpoints = [model.breakpoints[b] for b in table.breakpoint_ids]
    for bp_id, values in zip(table.breakpoint_ids, breakpoints):
        if any(b <= a for a, b in zip(values, values[1:])):
            raise DaveMLError(f"{where}: breakpointDef {bp_id!r} is not strictly increasing")
    function = _function(name, f"{table_function.name} (table {table.table_id})")
    element = ET.SubElement(function, "table", name=f"{name}-table")
    lookups = {1: ("row",), 2: ("row", "column"), 3: ("table", "row", "column")}[dimensions]
    for lookup, independent, values in zip(lookups, table_function.inputs, breakpoints):
        ET.SubElement(element, "independentVar", lookup=lookup).text = properties[independent.var_id]
        low, high = independent.min_value, independent.max_value
        if (low is not None and low > values[0]) or (high is not None and high < values[-1]):
            raise DaveMLError(f"{where}: input {independent.var_id!r} is limited to {low}..{high}, inside its "
                              f"breakpoints {values[0]}..{values[-1]}: such limits are not supported")
    if dimensions == 3:
        size = len(breakpoints[1]) * len(breakpoints[2])
        for k, breakpoint in enumerate(breakpoints[0]):
            data = ET.SubElement(element, "tableData", breakPoint=repr(breakpoint))
            data.text = _table_text(breakpoints[1:], table.values[k * size:(k + 1) * size])
    else:
        ET.SubElement(element, "tableData").text = _table_text(breakpoints, table.values)
    return function


def _table_text(breakpoints: list[tuple[float, ...]], values: tuple[float, ...]) -> str:
    if len(breakpoints) == 1:
        rows = [f"{b!r} {v!r}" for b, v in zip(breakpoints[0], values)]
    else:
        columns = len(breakpoints[1])
        rows = ["  ".join(repr(b) for b in breakpoints[1])]
        rows += [
            f"{b!r}  " + " ".join(repr(v) for v in values[i * columns:(i + 1) * columns])
            for i, b in enumerate(breakpoints[0])
        ]
    return "\n" + "\n".join(rows) + "\n"


def _function(name: str, description: str) -> ET.Element:
    function = ET.Element("function", name=name)
    if description:
        ET.SubElement(function, "description").text = description
    return function


def _dependency_order(model: DaveModel, dependencies: Mapping[str, set[str]]) -> list[str]:
    """varIDs so that each comes after what it uses (file order otherwise)."""
    order, state = [], {}

    def visit(var_id: str, chain: tuple[str, ...]) -> None:
        if state.get(var_id) == "done":
            return
        if state.get(var_id) == "visiting":
            raise DaveMLError(f"{model.path}: variables depend on each other in a loop: {' -> '.join(chain + (var_id,))}")
        state[var_id] = "visiting"
        for dependency in sorted(dependencies[var_id]):
            if dependency not in dependencies:
                raise DaveMLError(f"{model.path}: variable {var_id!r} uses {dependency!r}, which the file does not define")
            visit(dependency, chain + (var_id,))
        state[var_id] = "done"
        order.append(var_id)

    for var_id in dependencies:
        visit(var_id, ())
    return order
