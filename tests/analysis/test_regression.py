"""Comparison of traces with references: tolerances, alignment, angles, missing signals, the plot."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from sortie.analysis.regression import (
    Tolerance,
    ToleranceTable,
    align_signal,
    compare_traces,
    is_angle,
)
from sortie.analysis.regression_plots import plot_signal_regression
from sortie.errors import AnalysisError


def make_trace(rate_hz: float = 40.0, duration_s: float = 20.0) -> pd.DataFrame:
    t = np.arange(0.0, duration_s + 0.5 / rate_hz, 1.0 / rate_hz)
    return pd.DataFrame({
        "time_s": t,
        "aero/alpha-deg": 3.0 + 0.5 * np.exp(-0.3 * t) * np.sin(2.0 * t),
        "velocities/q-rad_sec": 0.01 * np.exp(-0.3 * t) * np.cos(2.0 * t),
        "position/h-sl-ft": 5000.0 + 10.0 * np.sin(0.1 * t),
        "attitude/psi-deg": np.full_like(t, 90.0),
    })


def test_identical_traces_pass_with_zero_errors():
    trace = make_trace()
    report = compare_traces(trace, trace.copy(), scenario="s")
    assert report.passed
    assert report.failing_signals == ()
    assert [row.signal for row in report.rows] == ["time_s", *trace.columns[1:]]
    assert all(row.max_abs_error == 0.0 and row.first_exceedance_s is None for row in report.rows)


def test_a_bump_on_one_signal_fails_naming_it_with_max_time_and_first_exceedance():
    reference = make_trace()
    obtained = reference.copy()
    t = obtained["time_s"].to_numpy()
    bump = 0.2 * np.exp(-((t - 5.0) / 0.5) ** 2)  # peak 0.2 deg at t = 5 s
    obtained["aero/alpha-deg"] += bump
    tol = Tolerance(abs=0.01, rel=0.0)
    report = compare_traces(obtained, reference, {"aero/alpha-deg": tol})
    assert not report.passed
    assert report.failing_signals == ("aero/alpha-deg",)
    row = report.row("aero/alpha-deg")
    assert_allclose(row.max_abs_error, 0.2, rtol=1e-9)
    assert row.time_of_max_s == pytest.approx(5.0)
    # the bump first exceeds 0.01: 0.2 exp(-x^2) = 0.01 at x = sqrt(ln 20), 0.5 x before 5 s (to a sample)
    expected_first = 5.0 - 0.5 * math.sqrt(math.log(20.0))
    assert row.first_exceedance_s == pytest.approx(expected_first, abs=1.0 / 40.0)
    assert_allclose(row.rms_error, np.sqrt(np.mean(bump**2)), rtol=1e-9)
    assert (row.abs_tol, row.rel_tol) == (0.01, 0.0)
    assert "aero/alpha-deg" in report.format_table(failing_only=True)


def test_relative_tolerance_scales_with_the_reference():
    reference = make_trace()
    obtained = reference.copy()
    obtained["position/h-sl-ft"] *= 1 + 5e-7  # 2.5e-3 ft at 5000 ft: inside rel 1e-6
    assert compare_traces(obtained, reference).passed
    obtained["position/h-sl-ft"] = reference["position/h-sl-ft"] * (1 + 5e-6)
    report = compare_traces(obtained, reference)
    assert report.failing_signals == ("position/h-sl-ft",)


def test_heading_wraps_around():
    reference = make_trace()
    obtained = reference.copy()
    reference["attitude/psi-deg"] = 359.9999999
    obtained["attitude/psi-deg"] = -0.0000001
    report = compare_traces(obtained, reference)
    assert report.passed
    assert report.row("attitude/psi-deg").max_abs_error < 1e-6
    assert "wrap" in report.row("attitude/psi-deg").note
    # a name that does not say it is an angle is compared plainly: the same numbers are 360 apart ...
    for trace in (reference, obtained):
        trace["fcs/heading-command"] = trace.pop("attitude/psi-deg")
    unwrapped = compare_traces(obtained, reference)
    assert unwrapped.failing_signals == ("fcs/heading-command",)
    assert unwrapped.row("fcs/heading-command").max_abs_error == pytest.approx(360.0)
    # ... until it is listed as one (the manifest's wrap_angles): its period is then 2 pi, not 360
    listed = compare_traces(obtained, reference, angle_signals=("fcs/heading-command",))
    assert listed.row("fcs/heading-command").max_abs_error == pytest.approx(360.0 - 2 * math.pi * 57)


@pytest.mark.parametrize(("signal", "angle"), [
    ("position/long-gc-deg", True), ("position/lat-geod-rad", True), ("aero/alpha-deg", True),
    ("attitude/heading-true-rad", True), ("fcs/elevator-pos-rad", True), ("position/vrp-longitude_deg", True),
    ("fcs/heading-true-degrees", True), ("orbital/true-anomaly-deg", True),
    ("guidance/target_wp_latitude_rad", True), ("daveml/control/phi-deg", True),
    ("daveml/control/latdLQR11-_deg", False), ("daveml/control/phiCmdChiErrGain-deg_deg", False),
    ("daveml/aero/clp-s_rad", False), ("daveml/control/chiCmdYErrGain-deg_ft", False),
    ("aero/alphadot-deg_sec", False), ("velocities/p-rad_sec", False), ("accelerations/pdot-rad_sec2", False),
    ("propulsion/engine/egt-degF", False), ("position/radius-to-vehicle-ft", False), ("fcs/heading-command", False),
], ids=lambda value: value if isinstance(value, str) else "")
def test_an_angle_is_known_by_its_unit(signal, angle):
    assert is_angle(signal) is angle


def test_a_longitude_across_the_date_line_is_compared_as_an_angle():
    # eastward at 0.02 deg/s through 180 deg: the longitude jumps from +180 to -180 at t = 5 s
    reference, obtained = make_trace(rate_hz=10.0), make_trace(rate_hz=40.0)  # interpolated
    for trace in (reference, obtained):
        trace["position/long-gc-deg"] = (179.9 + 0.02 * trace["time_s"] + 180.0) % 360.0 - 180.0
    report = compare_traces(obtained, reference)
    assert report.passed, report.format_table()
    assert report.row("position/long-gc-deg").max_abs_error < 1e-9
    # wrong by 0.01 deg for half a second about the crossing only: fails there, and only there
    near = (obtained["time_s"] > 4.75) & (obtained["time_s"] < 5.25)
    obtained.loc[near, "position/long-gc-deg"] += 0.01
    row = compare_traces(obtained, reference).row("position/long-gc-deg")
    assert not row.passed and row.max_abs_error == pytest.approx(0.01) and 4.75 < row.first_exceedance_s < 5.25


def test_heading_that_crosses_north_interpolates_without_smearing():
    reference = make_trace(rate_hz=10.0)
    obtained = make_trace(rate_hz=40.0)
    for trace in (reference, obtained):
        trace["attitude/psi-deg"] = (355.0 + trace["time_s"]) % 360.0  # 1 deg/s through north at t = 5 s
    report = compare_traces(obtained, reference)
    assert report.passed, report.format_table()


def test_missing_and_extra_signals_fail():
    reference = make_trace()
    obtained = reference.drop(columns=["velocities/q-rad_sec"])
    obtained["fcs/elevator-cmd-norm"] = 0.0
    report = compare_traces(obtained, reference)
    assert not report.passed
    assert report.missing_signals == ("velocities/q-rad_sec",)
    assert report.extra_signals == ("fcs/elevator-cmd-norm",)
    assert set(report.failing_signals) == {"velocities/q-rad_sec", "fcs/elevator-cmd-norm"}
    # an imported reference has a few signals only: extras are listed, not failures
    lenient = compare_traces(obtained, reference, allow_extra=True)
    assert lenient.failing_signals == ("velocities/q-rad_sec",)


@pytest.mark.parametrize("duration_s", [15.0, 25.0], ids=["shorter", "longer"])
def test_duration_mismatch_fails(duration_s):
    reference = make_trace(duration_s=20.0)
    obtained = make_trace(duration_s=duration_s)
    report = compare_traces(obtained, reference)
    assert not report.passed
    assert report.duration_mismatch is not None
    assert report.failing_signals == ("time_s",)  # the common span itself agrees
    assert report.row("time_s").max_abs_error == pytest.approx(5.0)


def test_one_sample_shorter_is_not_a_duration_mismatch():
    reference = make_trace()
    report = compare_traces(reference.iloc[:-1], reference)
    assert report.passed and report.duration_mismatch is None


def test_noise_within_tolerance_passes():
    reference = make_trace()
    obtained = reference.copy()
    rng = np.random.default_rng(1)
    for column in obtained.columns[1:]:
        obtained[column] += 1e-10 * rng.standard_normal(len(obtained))  # below every default floor (2e-8 rad/s)
    report = compare_traces(obtained, reference)
    assert report.passed, report.format_table()
    assert report.row("aero/alpha-deg").max_abs_error > 0


def test_reference_at_another_rate_is_compared_on_its_time_base():
    obtained = make_trace(rate_hz=40.0)
    reference = make_trace(rate_hz=10.0)
    tol = ToleranceTable(kinds={"-deg": Tolerance(1e-3, 0.0), "-rad_sec": Tolerance(1e-4, 0.0),
                                "-ft": Tolerance(1e-3, 0.0)})
    report = compare_traces(obtained, reference, tol)
    assert report.passed, report.format_table()
    assert "interpolated" in report.row("aero/alpha-deg").note
    aligned = align_signal(obtained, reference, "aero/alpha-deg", Tolerance(1e-3, 0.0))
    assert len(aligned.time_s) == len(reference)


def test_nan_in_one_trace_fails():
    reference = make_trace()
    obtained = reference.copy()
    obtained.loc[100, "aero/alpha-deg"] = np.nan
    report = compare_traces(obtained, reference)
    assert report.failing_signals == ("aero/alpha-deg",)
    assert report.row("aero/alpha-deg").first_exceedance_s == pytest.approx(reference["time_s"][100])


def test_tolerance_lookup_order():
    table = ToleranceTable(default=Tolerance(1.0, 0.0), kinds={"-deg": Tolerance(2.0, 0.0), "-rad_sec": Tolerance(3.0, 0.0)},
                           signals={"aero/alpha-deg": Tolerance(4.0, 0.0)})
    assert table.for_signal("aero/alpha-deg").abs == 4.0
    assert table.for_signal("aero/beta-deg").abs == 2.0
    assert table.for_signal("velocities/q-rad_sec").abs == 3.0
    assert table.for_signal("aero/coefficient/CL").abs == 1.0
    with pytest.raises(AnalysisError, match="abs"):
        Tolerance(-1.0, 0.0)


def test_report_to_dict_is_json_ready():
    import json

    reference = make_trace()
    obtained = reference.drop(columns=["aero/alpha-deg"])
    data = compare_traces(obtained, reference, scenario="s").to_dict()
    json.dumps(data, allow_nan=False)
    assert data["missing_signals"] == ["aero/alpha-deg"] and data["passed"] is False


def test_plot_of_a_failing_signal(tmp_path):
    reference = make_trace()
    obtained = reference.copy()
    obtained["aero/alpha-deg"] += 0.1
    aligned = align_signal(obtained, reference, "aero/alpha-deg", Tolerance(1e-6, 1e-6))
    path = plot_signal_regression(aligned, tmp_path / "aero_alpha-deg.png")
    assert path.name == "aero_alpha-deg.png" and path.stat().st_size > 10_000
