"""The DAVE-ML reader, its MathML translation and the JSBSim rendering (no JSBSim instance here)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from sortie.aircraft.daveml.evaluate import evaluate_variables
from sortie.aircraft.daveml.mathml import evaluate_mathml, mathml_to_xml
from sortie.aircraft.daveml.reader import read_daveml
from sortie.aircraft.daveml.render import render_model
from sortie.aircraft.daveml.units import conversion_factor
from sortie.aircraft.table import AIRCRAFT_DIR
from sortie.errors import DaveMLError, ModelError

F16_DIR = AIRCRAFT_DIR / "f16_nesc" / "daveml"
MATHML = 'xmlns="http://www.w3.org/1998/Math/MathML"'


def _dml(tmp_path, body: str):
    path = tmp_path / "model.dml"
    path.write_text(f'<?xml version="1.0"?>\n<DAVEfunc xmlns="http://daveml.org/2010/DAVEML">'
                    f'<fileHeader name="t"/>{body}</DAVEfunc>')
    return path


def _calculated(expression: str) -> str:
    return ('<variableDef name="x" varID="x" units="nd"><isInput/></variableDef>'
            '<variableDef name="y" varID="y" units="nd"><isInput/></variableDef>'
            f'<variableDef name="z" varID="z" units="nd"><calculation><math {MATHML}>{expression}</math></calculation></variableDef>')


@pytest.mark.parametrize(("name", "variables", "functions", "checks"), [
    ("F16_aero", 50, 18, 16), ("F16_prop", 13, 3, 9), ("F16_inertia", 12, 0, 0),
    ("F16_control", 81, 0, 0), ("F16_gnc", 94, 0, 0),
])
def test_reads_the_f16_files(name, variables, functions, checks):
    model = read_daveml(F16_DIR / f"{name}.dml")
    assert (len(model.variables), len(model.functions), len(model.checks)) == (variables, functions, checks)
    rendered = render_model(model, name.lower())
    defined = {e.text if e.tag == "property" else e.get("name") for e in rendered.elements}
    assert set(rendered.properties.values()) <= defined and len(rendered.properties) == variables


def test_a_gridded_table_keeps_the_files_order():
    # CX(el, alpha): the last breakpoint set (alpha) varies fastest, so it is JSBSim's column
    model = read_daveml(F16_DIR / "F16_aero.dml")
    function = next(f for f in model.functions if f.output == "cxt")
    element = next(e for e in render_model(model, "aero").elements if e.get("name") == "daveml/aero/cxt")
    table = element.find("table")
    assert [v.get("lookup") for v in table.findall("independentVar")] == ["row", "column"]
    rows = table.find("tableData").text.split("\n")[1:-1]
    assert [float(x) for x in rows[0].split()] == list(model.breakpoints["ALPHA1"])
    first = [float(x) for x in rows[1].split()]
    assert first[0] == -24.0 and first[1:] == list(function.table.values[:12])


def test_inertia_evaluates_in_python():
    model = read_daveml(F16_DIR / "F16_inertia.dml")
    variable = next(v for v in model.variables.values() if v.calculation is not None)
    values = {v.var_id: v.initial_value for v in model.variables.values() if v.initial_value is not None}
    values["CG_PCT_MAC"] = 25.0
    # DXCG = 0.01 * (35 - CG%) * cbar: the c.g. 10 % of the 11.32-ft chord ahead of the reference
    assert evaluate_mathml(variable.calculation, values, where="t") == pytest.approx(1.132, rel=1e-12)


@pytest.mark.parametrize(("expression", "expected"), [
    ("<apply><plus/><ci>x</ci><ci>y</ci><cn>1</cn></apply>", 6.0),
    ("<apply><minus/><ci>x</ci></apply>", -2.0),
    ("<apply><power/><ci>x</ci><ci>y</ci></apply>", 8.0),
    ("<apply><max/><ci>x</ci><ci>y</ci></apply>", 3.0),
    ('<apply><csymbol definitionURL="http://daveml.org/function_spaces.html#atan2">atan2</csymbol><ci>x</ci><ci>y</ci></apply>', 0.5880026035475675),
    ("<piecewise><piece><ci>x</ci><apply><gt/><ci>x</ci><ci>y</ci></apply></piece><otherwise><ci>y</ci></otherwise></piecewise>", 3.0),
])
def test_mathml_forms(tmp_path, expression, expected):
    model = read_daveml(_dml(tmp_path, _calculated(expression)))
    math = model.variables["z"].calculation
    assert evaluate_mathml(math, {"x": 2.0, "y": 3.0}, where="t") == pytest.approx(expected)
    assert mathml_to_xml(math, {"x": "p/x", "y": "p/y"}, where="t").tag in {
        "sum", "product", "pow", "max", "atan2", "ifthen"}


def test_piecewise_becomes_nested_ifthen(tmp_path):
    expression = ("<piecewise><piece><cn>1</cn><apply><lt/><ci>x</ci><cn>0</cn></apply></piece>"
                  "<piece><cn>2</cn><apply><lt/><ci>x</ci><cn>1</cn></apply></piece><otherwise><cn>3</cn></otherwise></piecewise>")
    math = read_daveml(_dml(tmp_path, _calculated(expression))).variables["z"].calculation
    element = mathml_to_xml(math, {"x": "p/x", "y": "p/y"}, where="t")
    assert ET.tostring(element, encoding="unicode") == (
        "<ifthen><lt><property>p/x</property><value>0.0</value></lt><value>1.0</value>"
        "<ifthen><lt><property>p/x</property><value>1.0</value></lt><value>2.0</value><value>3.0</value></ifthen></ifthen>")
    assert [evaluate_mathml(math, {"x": x}, where="t") for x in (-1.0, 0.5, 2.0)] == [1.0, 2.0, 3.0]


@pytest.mark.parametrize(("expression", "element"), [
    ("<apply><factorial/><ci>x</ci></apply>", "factorial"),
    ("<apply><csymbol>hypot</csymbol><ci>x</ci><ci>y</ci></apply>", "csymbol hypot"),
    ("<piecewise><piece><ci>x</ci><apply><gt/><ci>x</ci><ci>y</ci></apply></piece></piecewise>", "piecewise without <otherwise>"),
    ("<matrix/>", "matrix"),
])
def test_an_unsupported_element_is_an_error_naming_file_variable_and_element(tmp_path, expression, element):
    path = _dml(tmp_path, _calculated(expression))
    with pytest.raises(DaveMLError, match=f"{path}: variable 'z': MathML element <{element}> is not supported") as caught:
        render_model(read_daveml(path), "m")
    assert isinstance(caught.value, ModelError) and "\n" not in str(caught.value)


def test_ungridded_tables_and_extrapolation_are_errors(tmp_path):
    path = _dml(tmp_path, '<ungriddedTableDef utID="U1"><dataTable>1 2</dataTable></ungriddedTableDef>')
    with pytest.raises(DaveMLError, match="ungriddedTableDef 'U1': <ungriddedTableDef> is not supported"):
        read_daveml(path)
    path = _dml(tmp_path, (
        '<variableDef name="x" varID="x" units="nd"><isInput/></variableDef><variableDef name="y" varID="y" units="nd"/>'
        '<breakpointDef bpID="B"><bpVals>0, 1</bpVals></breakpointDef>'
        '<function name="f"><independentVarRef varID="x" extrapolate="both"/><dependentVarRef varID="y"/>'
        '<functionDefn><griddedTableDef gtID="T"><breakpointRefs><bpRef bpID="B"/></breakpointRefs>'
        '<dataTable>1, 2</dataTable></griddedTableDef></functionDefn></function>'))
    with pytest.raises(DaveMLError, match="""function 'f', input 'x': <independentVarRef extrapolate="both"> is not supported"""):
        read_daveml(path)


def test_four_dimensional_tables_are_an_error(tmp_path):
    variables = "".join(f'<variableDef name="{n}" varID="{n}" units="nd"><isInput/></variableDef>' for n in "abcd")
    refs = "".join(f'<independentVarRef varID="{n}"/>' for n in "abcd")
    path = _dml(tmp_path, variables + '<variableDef name="y" varID="y" units="nd"/><breakpointDef bpID="B"><bpVals>0, 1</bpVals></breakpointDef>'
                f'<function name="f">{refs}<dependentVarRef varID="y"/><functionDefn><griddedTableDef gtID="T"><breakpointRefs>'
                + '<bpRef bpID="B"/>' * 4 + '</breakpointRefs><dataTable>' + ", ".join(["1"] * 16) + '</dataTable></griddedTableDef></functionDefn></function>')
    with pytest.raises(DaveMLError, match="a 4-dimensional <griddedTableDef> is not supported"):
        render_model(read_daveml(path), "m")


def test_table_size_must_match_its_breakpoints(tmp_path):
    path = _dml(tmp_path, '<breakpointDef bpID="B"><bpVals>0, 1, 2</bpVals></breakpointDef>'
                '<griddedTableDef gtID="T"><breakpointRefs><bpRef bpID="B"/></breakpointRefs><dataTable>1, 2</dataTable></griddedTableDef>')
    with pytest.raises(DaveMLError, match="griddedTableDef 'T' has 2 values; its breakpoints \\(3\\) need 3"):
        read_daveml(path)


def test_units_convert_within_a_dimension_only():
    assert conversion_factor("rad", "deg", where="t") == pytest.approx(57.29577951308232)
    assert conversion_factor("nd", "pct", where="t") == pytest.approx(100.0)
    with pytest.raises(DaveMLError, match="cannot convert 'ft' \\(length\\) to 'deg' \\(angle\\)"):
        conversion_factor("ft", "deg", where="t")


def test_variable_limits_clip_the_value(tmp_path):
    # minValue/maxValue limit a variable (F16_control's totLatStk is -1..1), inputs included
    path = _dml(tmp_path, '<variableDef name="x" varID="x" units="nd" minValue="0" maxValue="1"><isInput/></variableDef>'
                f'<variableDef name="z" varID="z" units="nd" minValue="-1" maxValue="1"><calculation><math {MATHML}>'
                '<apply><times/><cn>3</cn><ci>x</ci></apply></math></calculation></variableDef>')
    model = read_daveml(path)
    assert [evaluate_variables(model, {"x": x}, ["z"])["z"] for x in (-2.0, 0.2, 0.5)] == [0.0, pytest.approx(0.6), 1.0]
    rendered = render_model(model, "m")
    assert rendered.input_properties == {"x": "daveml/m/x"} and rendered.properties["x"] == "daveml/m/limited/x"
    z = next(e for e in rendered.functions if e.get("name") == "daveml/m/z")
    assert ET.tostring(z.find("max"), encoding="unicode") == (
        "<max><value>-1.0</value><min><value>1.0</value><product><value>3.0</value>"
        "<property>daveml/m/limited/x</property></product></min></max>")
