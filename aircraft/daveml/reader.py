"""Read a DAVE-ML (ANSI/AIAA S-119) file into a :class:`DaveModel`.

Elements are matched by local name, so files with and without the DAVE-ML 2.0 namespace read
alike. What the translation to JSBSim cannot honour exactly (ungridded tables, interpolation
other than linear, extrapolation beyond the breakpoints) is an error naming the element here,
never a silently different model.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

from sortie.aircraft.daveml.mathml import local_name
from sortie.aircraft.daveml.model import (
    CheckCase,
    CheckSignal,
    DaveModel,
    GriddedTable,
    IndependentVar,
    TableFunction,
    Variable,
)
from sortie.errors import DaveMLError

_NUMBER_SEPARATORS = re.compile(r"[\s,]+")


def read_daveml(path: str | Path) -> DaveModel:
    """Parse the DAVE-ML file at ``path``.

    Raises
    ------
    DaveMLError
        The file is not DAVE-ML, or uses a form the reader does not translate (the message
        names the file, the variable or function, and the element).
    """
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise DaveMLError(f"{path}: cannot read as XML ({exc})") from None
    if local_name(root) != "DAVEfunc":
        raise DaveMLError(f"{path}: root element is <{local_name(root)}>, expected <DAVEfunc>")
    header = _child(root, "fileHeader")
    variables = {}
    for element in _children(root, "variableDef"):
        variable = _variable(path, element)
        if variable.var_id in variables:
            raise DaveMLError(f"{path}: variable {variable.var_id!r} is defined twice")
        variables[variable.var_id] = variable
    breakpoints = {
        element.get("bpID", ""): _numbers(path, _text(_child(element, "bpVals")), f"breakpointDef {element.get('bpID')!r}")
        for element in _children(root, "breakpointDef")
    }
    tables = {}
    for element in _children(root, "griddedTableDef"):
        table = _gridded_table(path, element, breakpoints)
        tables[table.table_id] = table
    for element in _children(root, "ungriddedTableDef"):
        _unsupported(path, f"ungriddedTableDef {element.get('utID')!r}", "ungriddedTableDef",
                     "JSBSim tables interpolate on a grid only")
    functions = tuple(_function(path, element, breakpoints, tables, variables) for element in _children(root, "function"))
    check_data = _child(root, "checkData")
    checks = () if check_data is None else tuple(_check_case(path, shot) for shot in _children(check_data, "staticShot"))
    return DaveModel(
        path=path,
        title=header.get("name", path.stem) if header is not None else path.stem,
        description=" ".join(_text(_child(header, "description")).split()) if header is not None else "",
        file_version=_text(_child(header, "fileVersion")).strip() if header is not None else "",
        variables=variables,
        breakpoints=breakpoints,
        functions=functions,
        checks=checks,
    )


def _variable(path: Path, element: ET.Element) -> Variable:
    var_id = element.get("varID")
    if not var_id:
        raise DaveMLError(f"{path}: a variableDef ({element.get('name')!r}) has no varID")
    calculation = _child(element, "calculation")
    math = None
    if calculation is not None:
        math = _child(calculation, "math")
        if math is None or len(math) != 1:
            raise DaveMLError(f"{path}: variable {var_id!r}: <calculation> must hold one MathML <math> expression")
    initial = element.get("initialValue")
    try:
        initial_value = None if initial is None else float(initial)
    except ValueError:
        raise DaveMLError(f"{path}: variable {var_id!r}: initialValue {initial!r} is not a number") from None
    return Variable(
        var_id=var_id,
        name=element.get("name", var_id),
        units=element.get("units", "nd"),
        description=" ".join(_text(_child(element, "description")).split()),
        initial_value=initial_value,
        min_value=_optional_float(path, element, "minValue", f"variable {var_id!r}"),
        max_value=_optional_float(path, element, "maxValue", f"variable {var_id!r}"),
        is_input=_child(element, "isInput") is not None,
        is_output=_child(element, "isOutput") is not None,
        calculation=math,
    )


def _gridded_table(path: Path, element: ET.Element, breakpoints: dict[str, tuple[float, ...]]) -> GriddedTable:
    table_id = element.get("gtID") or element.get("name") or "(unnamed)"
    where = f"griddedTableDef {table_id!r}"
    refs = _child(element, "breakpointRefs")
    if refs is None:
        raise DaveMLError(f"{path}: {where} has no <breakpointRefs>")
    ids = tuple(ref.get("bpID", "") for ref in _children(refs, "bpRef"))
    for bp_id in ids:
        if bp_id not in breakpoints:
            raise DaveMLError(f"{path}: {where} refers to breakpointDef {bp_id!r}, which the file does not define")
    values = _numbers(path, _text(_child(element, "dataTable")), where)
    expected = 1
    for bp_id in ids:
        expected *= len(breakpoints[bp_id])
    if len(values) != expected:
        raise DaveMLError(
            f"{path}: {where} has {len(values)} values; its breakpoints "
            f"({' x '.join(str(len(breakpoints[b])) for b in ids)}) need {expected}"
        )
    return GriddedTable(table_id=table_id, breakpoint_ids=ids, values=values)


def _function(path, element, breakpoints, tables, variables) -> TableFunction:
    name = element.get("name", "(unnamed)")
    where = f"function {name!r}"
    output_ref = _child(element, "dependentVarRef")
    inputs = []
    for ref in _children(element, "independentVarRef"):
        var_id = ref.get("varID", "")
        interpolate = ref.get("interpolate", "linear")
        if interpolate != "linear":
            _unsupported(path, f"{where}, input {var_id!r}", f'independentVarRef interpolate="{interpolate}"',
                         "JSBSim tables interpolate linearly")
        extrapolate = ref.get("extrapolate", "neither")
        if extrapolate != "neither":
            _unsupported(path, f"{where}, input {var_id!r}", f'independentVarRef extrapolate="{extrapolate}"',
                         "JSBSim tables hold their end values")
        inputs.append(IndependentVar(var_id, _optional_float(path, ref, "min", where), _optional_float(path, ref, "max", where)))
    simple_in, simple_out = _child(element, "independentVarPts"), _child(element, "dependentVarPts")
    definition = _child(element, "functionDefn")
    if simple_in is not None or simple_out is not None:
        if simple_in is None or simple_out is None:
            raise DaveMLError(f"{path}: {where} needs both <independentVarPts> and <dependentVarPts>")
        if simple_in.get("interpolate", "linear") != "linear" or simple_in.get("extrapolate", "neither") != "neither":
            _unsupported(path, where, "independentVarPts interpolate/extrapolate", "only linear, held at the ends")
        points = _numbers(path, _text(simple_in), where)
        table = GriddedTable(f"{name} points", (f"{name} points",), _numbers(path, _text(simple_out), where))
        breakpoints[f"{name} points"] = points
        inputs = [IndependentVar(simple_in.get("varID", ""), None, None)]
        output = simple_out.get("varID", "")
    elif definition is not None:
        if output_ref is None:
            raise DaveMLError(f"{path}: {where} has no <dependentVarRef>")
        output = output_ref.get("varID", "")
        table = _function_table(path, where, definition, breakpoints, tables)
    else:
        raise DaveMLError(f"{path}: {where} has neither <functionDefn> nor <independentVarPts>/<dependentVarPts>")
    for var_id in [i.var_id for i in inputs] + [output]:
        if var_id not in variables:
            raise DaveMLError(f"{path}: {where} refers to variable {var_id!r}, which the file does not define")
    if len(inputs) != len(table.breakpoint_ids):
        raise DaveMLError(
            f"{path}: {where} has {len(inputs)} independentVarRef but its table has {len(table.breakpoint_ids)} breakpoint sets"
        )
    return TableFunction(name=name, inputs=tuple(inputs), output=output, table=table)


def _function_table(path, where, definition, breakpoints, tables) -> GriddedTable:
    inline = _child(definition, "griddedTableDef")
    if inline is not None:
        return _gridded_table(path, inline, breakpoints)
    ref = _child(definition, "griddedTableRef")
    if ref is not None:
        table_id = ref.get("gtID", "")
        if table_id not in tables:
            raise DaveMLError(f"{path}: {where} refers to griddedTableDef {table_id!r}, which the file does not define")
        return tables[table_id]
    form = next((local_name(child) for child in definition), "nothing")
    _unsupported(path, where, f"functionDefn holding <{form}>", "expected griddedTableDef or griddedTableRef")


def _check_case(path: Path, shot: ET.Element) -> CheckCase:
    name = shot.get("name", "(unnamed)")
    where = f"checkData staticShot {name!r}"

    def signals(part: str, with_tolerance: bool) -> tuple[CheckSignal, ...]:
        container = _child(shot, part)
        if container is None:
            raise DaveMLError(f"{path}: {where} has no <{part}>")
        found = []
        for signal in _children(container, "signal"):
            signal_name = _text(_child(signal, "signalName")).strip() or _text(_child(signal, "varID")).strip()
            value = _numbers(path, _text(_child(signal, "signalValue")), f"{where} signal {signal_name!r}")
            tol = _child(signal, "tol")
            tolerance = _numbers(path, _text(tol), f"{where} signal {signal_name!r} tol")[0] if tol is not None else None
            if with_tolerance and tolerance is None:
                raise DaveMLError(f"{path}: {where}: output {signal_name!r} has no <tol>")
            found.append(CheckSignal(signal_name, _text(_child(signal, "signalUnits")).strip() or "nd", value[0], tolerance))
        return tuple(found)

    return CheckCase(name=name, inputs=signals("checkInputs", False), outputs=signals("checkOutputs", True))


def _optional_float(path: Path, element: ET.Element, key: str, where: str) -> float | None:
    text = element.get(key)
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        raise DaveMLError(f"{path}: {where}: {key}={text!r} is not a number") from None


def _numbers(path: Path, text: str, where: str) -> tuple[float, ...]:
    items = [item for item in _NUMBER_SEPARATORS.split(text.strip()) if item]
    try:
        values = tuple(float(item) for item in items)
    except ValueError as exc:
        raise DaveMLError(f"{path}: {where}: {exc}") from None
    if not values:
        raise DaveMLError(f"{path}: {where}: no numbers")
    return values


def _unsupported(path: Path, where: str, element: str, why: str):
    raise DaveMLError(f"{path}: {where}: <{element}> is not supported ({why})")


def _children(element: ET.Element | None, name: str) -> list[ET.Element]:
    return [] if element is None else [child for child in element if local_name(child) == name]


def _child(element: ET.Element | None, name: str) -> ET.Element | None:
    found = _children(element, name)
    return found[0] if found else None


def _text(element: ET.Element | None) -> str:
    return "" if element is None else "".join(element.itertext())
