"""Every ``checkData`` case of the F-16 DAVE-ML files, evaluated inside JSBSim at frozen states."""

from __future__ import annotations

import json

import pytest

from sortie.aircraft.daveml.reader import read_daveml
from sortie.aircraft.table import AIRCRAFT_DIR
from sortie.runner.flight.daveml_check import evaluate_daveml, run_daveml_checks

F16_DIR = AIRCRAFT_DIR / "f16_nesc" / "daveml"


@pytest.mark.jsbsim
@pytest.mark.parametrize(("name", "outputs"), [("F16_aero", 16 * 9), ("F16_prop", 9 * 6)])
def test_every_check_case_within_the_files_tolerance(name, outputs):
    report = run_daveml_checks(F16_DIR / f"{name}.dml", name.lower())
    assert len(report.outcomes) == outputs
    assert report.failures == (), "\n".join(str(f) for f in report.failures)


@pytest.mark.jsbsim
def test_a_wrong_table_value_fails_its_checks(tmp_path):
    # the check can fail: change one CX table entry (el = 0, alpha = 5 deg) and the nominal case misses
    text = (F16_DIR / "F16_aero.dml").read_text()
    row = "-.022,-.020,-.021,-.004,"
    assert text.count(row) == 1
    path = tmp_path / "F16_aero.dml"
    path.write_text(text.replace(row, "-.022,-.020,-.021,-.005,"))
    report = run_daveml_checks(read_daveml(path), "aero")
    failed = {(o.case, o.signal) for o in report.failures}
    assert ("Nominal", "aeroBodyForceCoefficient_X") in failed


@pytest.mark.jsbsim
@pytest.mark.parametrize("name", ["F16_control", "F16_gnc"])
def test_control_laws_match_simupy_flights_translation(name):
    # No checkData in these files: the reference is NASA simupy-flight's own translation of the same
    # file into Python, evaluated at 40 points with the files' exact constants (bench/daveml_simupy_points.py)
    points = json.loads((F16_DIR / "simupy_points.json").read_text())["points"][name]
    obtained = evaluate_daveml(F16_DIR / f"{name}.dml", [p["inputs"] for p in points], ["el", "ail", "rdr", "PWR"])
    for point, values in zip(points, obtained):
        for output, expected in point["outputs"].items():
            assert values[output] == pytest.approx(expected, abs=1e-9), (output, point["inputs"])
    # the points reach both sides of the limits: some outputs saturated, most not
    saturated = sum(abs(v) in (25.0, 21.5, 100.0) for p in points for v in p["outputs"].values())
    assert 0 < saturated < 2 * len(points)
