"""The builder: committed XML is what the tables produce; bad table files are rejected clearly."""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET

import pytest

from sortie.aircraft import (
    AIRCRAFT_DIR,
    build_aircraft,
    list_aircraft_tables,
    load_aircraft_table,
    render_aircraft_files,
)
from sortie.aircraft.expressions import formula_to_xml
from sortie.errors import ModelError, SortieError


@pytest.mark.parametrize("name", list_aircraft_tables())
def test_committed_files_equal_a_fresh_build(name):
    table = load_aircraft_table(name)
    for relative, text in render_aircraft_files(table).items():
        committed = (table.directory / relative).read_text(encoding="utf-8")
        assert committed == text, f"aircraft/{name}/{relative} is stale: run `sortie build-aircraft {name}`"


def test_both_source_aircraft_have_tables():
    assert set(list_aircraft_tables()) >= {"f18", "pss"}


def test_build_writes_into_output_dir(tmp_path):
    written = build_aircraft("f18", tmp_path)
    assert sorted(p.relative_to(tmp_path).as_posix() for p in written) == [
        "Engines/direct.xml", "Engines/f18_engine.xml", "f18.xml"]
    ET.parse(tmp_path / "f18.xml")  # well-formed


def test_formula_translation_is_literal():
    element = formula_to_xml("-0.0000348*alpha**2 + 0.0473*alpha - 0.3580", {"alpha": "aero/alpha-deg"}, where="t")
    text = ET.tostring(element, encoding="unicode")
    assert text == (
        "<difference><sum><product><value>-3.48e-05</value><pow><property>aero/alpha-deg</property>"
        "<value>2.0</value></pow></product><product><value>0.0473</value><property>aero/alpha-deg"
        "</property></product></sum><value>0.358</value></difference>"
    )


def test_piecewise_branch_boundaries_in_xml():
    root = ET.parse(AIRCRAFT_DIR / "f18" / "f18.xml").getroot()
    cd = root.find("aerodynamics/function[@name='aero/coefficient/CD']")
    assert cd.find("ifthen/lt/value").text == "20.0"
    cnbeta = root.find("aerodynamics/function[@name='aero/coefficient/Cnbeta']")
    assert [v.text for v in cnbeta.iter("value") if v.text in ("10.0", "25.0")] == ["10.0", "25.0"]
    limits = root.find("aerodynamics/alphalimits")
    assert (limits.find("min").text, limits.find("max").text) == ("-5.0", "40.0")


@pytest.fixture
def table_copy(tmp_path):
    """A writable copy of the F-18 table folder."""
    folder = tmp_path / "f18"
    shutil.copytree(AIRCRAFT_DIR / "f18", folder)
    return folder / "model.toml"


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("wing_span = {", "wing_spam = {", "metrics.wing_spam: unknown key 'wing_spam'"),
        ('axis = "DRAG"', 'axis = "DRAGG"', "axis: value 'DRAGG' is not a valid choice; expected one of 'DRAG'"),
        ("0.0013*alpha**2", "0.0013*alfa**2", "alfa"),
        ("rate_limit_deg_s = 40.0", 'rate_limit_deg_s = "fast"', "controls.elevator.rate_limit_deg_s: value 'fast' is not a number"),
        ("{ alpha_deg = [20.0, 40.0]", "{ alpha_deg = [21.0, 40.0]", "do not meet"),
        ('position = "fcs/elevator-pos-deg"', 'position = "fcs/elevator-pos"', "must end in -deg or -rad"),
        ("0.0013*alpha**2", "0.0013*alpha**2 if alpha else 1", "not supported"),
    ],
    ids=["unknown-key", "bad-axis", "unknown-symbol", "not-a-number", "gap-in-branches", "position-unit", "bad-syntax"],
)
def test_bad_table_is_rejected_with_its_location(table_copy, old, new, message):
    text = table_copy.read_text()
    assert old in text
    table_copy.write_text(text.replace(old, new, 1))
    with pytest.raises(ModelError) as info:
        load_aircraft_table(table_copy)
    assert message in str(info.value)
    assert str(table_copy) in str(info.value)
    assert isinstance(info.value, SortieError) and isinstance(info.value, ValueError)


def test_unknown_aircraft_table_lists_known_ones():
    with pytest.raises(ModelError, match="f18, f18-harv, nesc-brick, nesc-sphere, pss"):
        load_aircraft_table("harv")


@pytest.fixture
def harv_copy(tmp_path):
    """A writable copy of the F-18/HARV table folder."""
    folder = tmp_path / "f18-harv"
    shutil.copytree(AIRCRAFT_DIR / "f18-harv", folder)
    return folder / "model.toml"


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("clift = [-1.03860, ", "clift = [", "alpha_tables.columns.clift: value [-0.880907"),
        ("clift = [-1.03860, ", "clift = [-1.03860, -1, ", "has 28 values; expected one per breakpoint"),
        ('interpolation = "linear"', 'interpolation = "cubic"', "alpha_tables.interpolation: value 'cubic'"),
        ("alpha_deg = [-14.0000, -10.00000", "alpha_deg = [-14.0000, -16.0", "alpha_tables.alpha_deg: value"),
        ("cd0 + cd_q*qhat", "cd00 + cd_q*qhat", "uses cd00, not defined"),
        ("deflection_at_full_command_deg = [-10.0, 10.0], source", "deflection_at_full_command_deg = [1.0, 10.0], source",
         "controls.elevator.differential.deflection_at_full_command_deg: value [1.0, 10.0] does not bracket 0"),
        ('left_position = "fcs/left-stabilator-pos-deg"', 'left_position = "fcs/left-stabilator-pos"',
         "controls.elevator.differential.left_position: value 'fcs/left-stabilator-pos' must end in -deg"),
        ("alpha_limits_deg = [-14.0, 70.0]", "alpha_limits_deg = [70.0, -14.0]", "aircraft.alpha_limits_deg: value"),
    ],
    ids=["short-column", "long-column", "interpolation", "breakpoints", "unknown-column", "differential-range",
         "differential-unit", "alpha-limits"],
)
def test_bad_alpha_table_or_split_surface_is_rejected(harv_copy, old, new, message):
    text = harv_copy.read_text()
    assert old in text
    harv_copy.write_text(text.replace(old, new, 1))
    with pytest.raises(ModelError) as info:
        load_aircraft_table(harv_copy)
    assert message in str(info.value)
    assert str(harv_copy) in str(info.value)


def test_harv_xml_has_tables_split_stabilators_and_declared_alpha_limits():
    root = ET.parse(AIRCRAFT_DIR / "f18-harv" / "f18-harv.xml").getroot()
    clift = root.find("aerodynamics/function[@name='aero/table/clift']/table")
    assert clift.find("independentVar").text == "aero/alpha-deg"
    rows = [line.split() for line in clift.find("tableData").text.strip().splitlines()]
    assert len(rows) == 27 and rows[4] == ["2.0", "0.154461"]
    outputs = {a.find("output").text for a in root.iter("actuator")}
    assert {"fcs/left-stabilator-pos-deg", "fcs/right-stabilator-pos-deg"} <= outputs
    assert "fcs/elevator-pos-deg" not in outputs  # the mean of the two sides, not an actuator
    limits = root.find("aerodynamics/alphalimits")
    assert (limits.find("min").text, limits.find("max").text) == ("-14.0", "70.0")
    notes = [n.text for n in root.iter("note")]
    assert any("no licence file" in n for n in notes)
