"""CSV histories from other tools: mapping files, unit conversions, import as a reference trace."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from sortie.analysis.regression import compare_traces
from sortie.errors import AnalysisError
from sortie.runner.record.csv_import import import_csv_reference, load_column_mapping, parse_column_maps


def sortie_trace() -> pd.DataFrame:
    """20 s at 40 Hz of a damped pitch oscillation, as sortie logs it (feet, degrees, rad/s)."""
    t = np.linspace(0.0, 20.0, 801)
    decay = np.exp(-0.3 * t)
    return pd.DataFrame({"time_s": t, "aero/alpha-deg": 3.0 + 0.5 * decay * np.sin(2.0 * t),
                         "velocities/q-rad_sec": 0.01 * decay * np.cos(2.0 * t),
                         "position/h-sl-ft": 5000.0 + 10.0 * np.sin(0.1 * t), "attitude/psi-deg": 90.0})


def _write_other_tool_csv(trace: pd.DataFrame, path, alpha_offset_rad: float = 0.0) -> None:
    """A history as another tool writes it: metres, radians, knots-free, 10 Hz, its own column names."""
    every_4th = trace.iloc[::4]
    pd.DataFrame({
        "Time": every_4th["time_s"],
        "alt_m": every_4th["position/h-sl-ft"] * 0.3048,
        "alpha_rad": np.deg2rad(every_4th["aero/alpha-deg"]) + alpha_offset_rad,
        "q_deg_s": np.rad2deg(every_4th["velocities/q-rad_sec"]),
    }).to_csv(path, index=False)


MAPPING = {"alt_m": "position/h-sl-ft", "alpha_rad": "aero/alpha-deg", "q_deg_s": "velocities/q-rad_sec"}
UNITS = {"alt_m": "m->ft", "alpha_rad": "rad->deg", "q_deg_s": "deg/s->rad/s"}


def test_csv_import_with_units_and_another_rate_compares_the_same_way(tmp_path):
    obtained = sortie_trace()
    _write_other_tool_csv(obtained, tmp_path / "ft.csv")
    reference = import_csv_reference(tmp_path / "ft.csv", MAPPING, UNITS)
    assert list(reference.columns) == ["time_s", *MAPPING.values()]
    assert len(reference) == len(obtained[::4])
    assert_allclose(reference["position/h-sl-ft"], obtained["position/h-sl-ft"][::4], rtol=1e-12)
    report = compare_traces(obtained, reference, allow_extra=True)
    assert report.passed, report.format_table()
    assert report.extra_signals == ("attitude/psi-deg",)

    _write_other_tool_csv(obtained, tmp_path / "perturbed.csv", alpha_offset_rad=np.deg2rad(0.05))
    perturbed = compare_traces(obtained, import_csv_reference(tmp_path / "perturbed.csv", MAPPING, UNITS),
                               allow_extra=True)
    assert perturbed.failing_signals == ("aero/alpha-deg",)
    assert perturbed.row("aero/alpha-deg").max_abs_error == pytest.approx(0.05, rel=1e-6)


@pytest.mark.parametrize("conversion, value, expected", [
    ("ft->m", 1.0, 0.3048), ("m->ft", 0.3048, 1.0), ("deg->rad", 180.0, math.pi), ("rad->deg", math.pi, 180.0),
    ("kts->m/s", 1.0, 1852.0 / 3600.0), ("m/s->kts", 1852.0 / 3600.0, 1.0), ("kts->fps", 1.0, 1.6878098571),
    ("fps->kts", 1.6878098571, 1.0), ("ms->s", 1500.0, 1.5),
])
def test_unit_conversions(tmp_path, conversion, value, expected):
    pd.DataFrame({"Time": [0.0, 1.0], "x": [value, value]}).to_csv(tmp_path / "c.csv", index=False)
    trace = import_csv_reference(tmp_path / "c.csv", {"x": "some/x"}, {"x": conversion})
    assert_allclose(trace["some/x"], expected, rtol=1e-9)


def test_csv_import_errors_name_the_column_and_choices(tmp_path):
    pd.DataFrame({"Time": [0.0, 1.0], "x": [1.0, 2.0]}).to_csv(tmp_path / "c.csv", index=False)
    with pytest.raises(AnalysisError, match="'y'"):
        import_csv_reference(tmp_path / "c.csv", {"y": "some/y"})
    with pytest.raises(AnalysisError, match="unknown unit conversion 'furlong->m'.*m->ft"):
        import_csv_reference(tmp_path / "c.csv", {"x": "some/x"}, {"x": "furlong->m"})
    with pytest.raises(AnalysisError, match="no column 'T'"):
        import_csv_reference(tmp_path / "c.csv", {"x": "some/x"}, time_column="T")


def test_mapping_file_and_map_items(tmp_path):
    path = tmp_path / "map.toml"
    path.write_text('time_column = "t"\ntime_convert = "ms->s"\n[columns]\n"/fdm/jsbsim/aero/alpha-deg" = "aero/alpha-deg"\n'
                    '"alt_m" = { signal = "position/h-sl-ft", convert = "m->ft" }\n')
    mapping = load_column_mapping(path)
    assert dict(mapping.columns) == {"/fdm/jsbsim/aero/alpha-deg": "aero/alpha-deg", "alt_m": "position/h-sl-ft"}
    assert dict(mapping.units) == {"t": "ms->s", "alt_m": "m->ft"} and mapping.time_column == "t"
    both = parse_column_maps(["q=velocities/q-rad_sec:deg/s->rad/s", "T=time_s"], mapping)
    assert both.columns["q"] == "velocities/q-rad_sec" and both.units["q"] == "deg/s->rad/s"
    assert both.time_column == "T"
    with pytest.raises(AnalysisError, match=r"--map 'q': expected COLUMN=PROPERTY"):
        parse_column_maps(["q"])


@pytest.mark.parametrize("text, message", [
    ('time_colum = "t"\n', r"time_colum: unknown key 'time_colum' \(value 't'\); did you mean 'time_column'\?"),
    ('[columns]\n"alt_m" = { signal = "h", convert = "m->fts" }\n',
     r"columns\.alt_m\.convert: value 'm->fts' is not a valid choice; expected one of 'ft->m', .*did you mean 'm->ft'"),
    ('[columns]\n"alt_m" = { convert = "m->ft" }\n', r"columns\.alt_m\.signal: missing required key 'signal'"),
    ('[columns]\n"alt_m" = 5\n', r"columns\.alt_m: value 5 is not a table"),
    ("time_column = 1\n", r"time_column: value 1 is not a string; expected a column name"),
    ("[columns]\n", r"columns: no columns"),
], ids=["unknown-key", "unknown-conversion", "no-signal", "not-a-table", "time-column-type", "empty"])
def test_mapping_file_errors_name_file_key_and_value(tmp_path, text, message):
    path = tmp_path / "map.toml"
    path.write_text(text)
    with pytest.raises(AnalysisError, match=f"^{re.escape(str(path))}: {message}"):
        load_column_mapping(path)
    with pytest.raises(AnalysisError, match="no such mapping file"):
        load_column_mapping(tmp_path / "missing.toml")
