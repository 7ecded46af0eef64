"""Multi-source comparison: differences to each source, the band they span, wrap-around, gaps."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from sortie.analysis.multi_source import KnownOutside, compare_to_sources, signal_band
from sortie.analysis.regression import Tolerance, ToleranceTable
from sortie.errors import AnalysisError

T = np.linspace(0.0, 10.0, 101)
ZERO = ToleranceTable(default=Tolerance(0.0, 0.0), kinds={})


def trace(time, **signals):
    return pd.DataFrame({"time_s": time, **{k.replace("__", "/"): v for k, v in signals.items()}})


def sources(offsets, time=T):
    return {f"sim-{i}": trace(time, x__h_ft=1000.0 + time + offset) for i, offset in enumerate(offsets)}


def test_within_the_band_reports_nearest_and_mean():
    report = compare_to_sources(trace(T, x__h_ft=1000.0 + T), sources([-2.0, 0.5, 3.0]), ZERO, (), "case")
    row = report.row("x/h_ft")
    assert report.passed and row.within and row.outside_max == 0.0 and row.time_outside_s is None
    assert row.max_abs_difference == pytest.approx({"sim-0": 2.0, "sim-1": 0.5, "sim-2": 3.0})
    assert (row.nearest_source, row.nearest_max_abs) == ("sim-1", pytest.approx(0.5))
    assert row.mean_max_abs == pytest.approx(0.5) and row.band_width_max == pytest.approx(5.0)


def test_outside_the_band_says_by_how_much_and_when():
    obtained = trace(T, x__h_ft=1000.0 + T + np.where(T >= 4.0, 4.0, 0.0))  # leaves the band at 4 s
    report = compare_to_sources(obtained, sources([-2.0, 0.5, 3.0]), ZERO, (), "case")
    row = report.row("x/h_ft")
    assert not report.passed and report.failing_signals == ("x/h_ft",)
    assert row.outside_max == pytest.approx(1.0) and row.time_outside_s == pytest.approx(4.0)
    assert "OUTSIDE" in report.format_table() and report.worst() == "1 outside x/h_ft"


def test_the_tolerance_widens_the_band():
    obtained = trace(T, x__h_ft=1000.0 + T + 3.5)
    widened = ToleranceTable(default=Tolerance(0.0, 0.0), kinds={"_ft": Tolerance(abs=0.6, rel=0.0)})
    assert compare_to_sources(obtained, sources([-2.0, 3.0]), widened, ()).passed
    assert not compare_to_sources(obtained, sources([-2.0, 3.0]), ZERO, ()).passed


def test_sources_that_agree_to_the_last_digit_leave_only_the_tolerance_floor():
    same = {name: trace(T, x__h_ft=1000.0 + T, x__v_fps=T) for name in ("sim-a", "sim-b")}  # a band of width 0
    obtained = trace(T, x__h_ft=1000.0 + T + 1e-9, x__v_fps=T)  # h a last digit off, v exact
    floor = ToleranceTable(default=Tolerance(0.0, 0.0), kinds={"_ft": Tolerance(abs=1e-4, rel=0.0)})
    report = compare_to_sources(obtained, same, floor, (), "case")
    row = report.row("x/h_ft")
    assert report.passed and row.within and row.within_by_floor
    assert row.outside_band_max == pytest.approx(1e-9, rel=1e-3) and row.band_width_max == 0.0
    assert report.floor_signals == ("x/h_ft",) and not report.row("x/v_fps").within_by_floor
    table = report.format_table()
    assert "1 within by the tolerance floor only" in table and "x/h_ft by 1e-09" in table and " floor " in table
    assert report.to_dict()["floor_signals"] == ["x/h_ft"]
    # with no floor the same run is outside; within the sources' band (not by the floor) it is plainly within
    assert compare_to_sources(obtained, same, ZERO, ()).failing_signals == ("x/h_ft",)
    spread = {"sim-a": same["sim-a"], "sim-b": trace(T, x__h_ft=1000.0 + T + 1e-8, x__v_fps=T)}
    assert compare_to_sources(obtained, spread, floor, ()).floor_signals == ()


def test_one_source_is_a_band_of_one():
    report = compare_to_sources(trace(T, x__h_ft=1000.0 + T), sources([1e-3]), ZERO, ())
    assert not report.passed and report.row("x/h_ft").outside_max == pytest.approx(1e-3)


def test_angles_wrap_across_the_turn():
    psi = "attitude/psi-deg"
    others = {"a": pd.DataFrame({"time_s": T, psi: 0.1}), "b": pd.DataFrame({"time_s": T, psi: 359.8})}
    report = compare_to_sources(pd.DataFrame({"time_s": T, psi: 359.9}), others, ZERO, (psi,))
    row = report.row(psi)
    assert row.within and row.max_abs_difference == pytest.approx({"a": 0.2, "b": 0.1})


LON = "position/long-gc-deg"


def longitude(time, offset_deg=0.0):
    """Eastward at 0.02 deg/s across the date line (at t = 5 s), in JSBSim's range [-180, 180)."""
    return (179.9 + 0.02 * time + offset_deg + 180.0) % 360.0 - 180.0


def test_a_longitude_across_the_date_line_has_the_band_of_an_angle():
    fine, coarse = np.linspace(0.0, 10.0, 401), np.linspace(0.0, 10.0, 41)  # other rates: interpolated
    others = {"a": trace(coarse, **{"position__long-gc-deg": longitude(coarse, 1e-4)}),
              "b": trace(fine, **{"position__long-gc-deg": longitude(fine, -2e-4)}),
              "c": trace(coarse, **{"position__long-gc-deg": longitude(coarse, 3e-4) + 360.0})}  # [0, 360)
    row = compare_to_sources(trace(T, **{"position__long-gc-deg": longitude(T)}), others, ZERO).row(LON)
    assert row.within and "wrap" in row.note
    assert row.max_abs_difference == pytest.approx({"a": 1e-4, "b": 2e-4, "c": 3e-4}, rel=1e-6)
    assert row.band_width_max == pytest.approx(5e-4, rel=1e-6) and row.mean_max_abs < 1e-4
    # wrong by 0.01 deg only within 0.3 s of the crossing: outside the band there, by 0.01 - 3e-4
    wrong = longitude(T) + np.where(np.abs(T - 5.0) < 0.3, 0.01, 0.0)
    report = compare_to_sources(trace(T, **{"position__long-gc-deg": wrong}), others, ZERO)
    row = report.row(LON)
    assert not report.passed and row.outside_max == pytest.approx(0.01 - 3e-4, rel=1e-6)
    assert 4.5 <= row.time_outside_s <= 5.0  # the coarse sources blur the step by one of their samples


def test_sources_at_other_rates_and_with_gaps():
    fine = np.linspace(0.0, 10.0, 1001)
    mixed = {"coarse": trace(T, x__h_ft=1000.0 + T - 1.0), "fine": trace(fine, x__h_ft=1000.0 + fine + 1.0),
             "short": trace(T[:50], x__h_ft=1000.0 + T[:50] + 5.0)}  # ends at 4.9 s
    band = signal_band(trace(T, x__h_ft=1000.0 + T), mixed, "x/h_ft", Tolerance(0.0, 0.0))
    assert np.isnan(band.differences["short"][60]) and band.upper[60] == pytest.approx(1.0)
    assert band.upper[10] == pytest.approx(5.0)
    report = compare_to_sources(trace(T, x__h_ft=1000.0 + T), mixed, ZERO, ())
    assert report.passed and report.row("x/h_ft").sources == ("coarse", "fine", "short")


def test_a_signal_only_some_sources_have_and_one_the_trace_lacks():
    partial = {"a": trace(T, x__h_ft=1000.0 + T, x__v_fps=T), "b": trace(T, x__h_ft=1000.0 + T)}
    report = compare_to_sources(trace(T, x__h_ft=1000.0 + T, x__v_fps=T), partial, ZERO, ())
    assert report.row("x/v_fps").sources == ("a",) and report.passed
    lacking = compare_to_sources(trace(T, x__h_ft=1000.0 + T), partial, ZERO, ())
    assert not lacking.passed and lacking.missing_signals == ("x/v_fps",)


def test_nan_in_the_obtained_trace_is_outside():
    values = 1000.0 + T
    values[70:] = np.nan
    row = compare_to_sources(trace(T, x__h_ft=values), sources([-1.0, 1.0]), ZERO, ()).row("x/h_ft")
    assert not row.within and row.time_outside_s == pytest.approx(7.0) and "NaN" in row.note


def test_obtained_trace_ending_early_fails():
    report = compare_to_sources(trace(T[:51], x__h_ft=1000.0 + T[:51]), sources([-1.0, 1.0]), ZERO, ())
    assert not report.passed and "ends at 5.000 s" in report.span_note


def test_report_tables():
    report = compare_to_sources(trace(T, x__h_ft=1000.0 + T), sources([-2.0, 0.5]), ZERO, (), "case")
    frame = report.to_pandas()
    assert list(frame["signal"]) == ["x/h_ft"] and frame.loc[0, "diff sim-0"] == pytest.approx(2.0)
    assert report.to_dict()["rows"][0]["max_abs_difference"] == pytest.approx({"sim-0": 2.0, "sim-1": 0.5})


def test_no_sources_is_an_error():
    with pytest.raises(AnalysisError, match="no sources"):
        compare_to_sources(trace(T, x__h_ft=T), {}, ZERO)


# known outside: strict, like a strict xfail

OUT_BY_1 = trace(T, x__h_ft=1000.0 + T + 4.0)  # 1 ft above the band [-2, 3]
BAND = sources([-2.0, 0.5, 3.0])


def test_a_known_outside_signal_within_its_bound_passes_and_says_why():
    plain = compare_to_sources(OUT_BY_1, BAND, ZERO, (), "case")
    report = compare_to_sources(OUT_BY_1, BAND, ZERO, (), "case", {"x/h_ft": KnownOutside(1.5, "the density aloft")})
    row = report.row("x/h_ft")
    assert report.passed and report.failing_signals == () and report.known_outside_signals == ("x/h_ft",)
    assert row.passed and row.result == "known outside" and not row.within  # the band is not widened
    assert row.outside_max == plain.row("x/h_ft").outside_max == pytest.approx(1.0)
    table = report.format_table(failing_only=True)
    assert "PASS, 1 known outside" in table and "outside (known: the density aloft; by <= 1.5)" in table
    assert report.worst() == "1 outside x/h_ft (known)"
    data = report.to_dict()
    assert data["passed"] and data["known_outside_signals"] == ["x/h_ft"]
    assert data["rows"][0]["known"] == {"by": 1.5, "cause": "the density aloft"}
    assert data["rows"][0]["result"] == "known outside" and data["rows"][0]["outside_max"] == pytest.approx(1.0)
    assert report.to_pandas().loc[0, "known_cause"] == "the density aloft"


def test_a_known_outside_signal_beyond_its_bound_fails():
    report = compare_to_sources(OUT_BY_1, BAND, ZERO, (), "case", {"x/h_ft": KnownOutside(0.5, "the density aloft")})
    row = report.row("x/h_ft")
    assert not report.passed and report.failing_signals == ("x/h_ft",) and row.result == "beyond known"
    assert "outside by more than its known bound 0.5" in report.format_table(failing_only=True)
    assert report.worst() == "1 outside x/h_ft"


def test_a_known_outside_signal_now_within_fails_as_stale():
    within = trace(T, x__h_ft=1000.0 + T)
    report = compare_to_sources(within, BAND, ZERO, (), "case", {"x/h_ft": KnownOutside(1.5, "the density aloft")})
    assert not report.passed and report.failing_signals == ("x/h_ft",)
    assert report.row("x/h_ft").result == "stale known" and report.row("x/h_ft").within
    assert "listed as known outside but now within: remove it from the manifest" in report.format_table(True)
    assert report.worst() == "stale known x/h_ft"


def test_an_unlisted_signal_outside_still_fails_beside_a_known_one():
    obtained = trace(T, x__h_ft=1000.0 + T + 4.0, x__v_fps=T + 1.0)
    both = {name: source.assign(**{"x/v_fps": T}) for name, source in BAND.items()}
    report = compare_to_sources(obtained, both, ZERO, (), "case", {"x/h_ft": KnownOutside(1.5, "the density aloft")})
    assert not report.passed and report.failing_signals == ("x/v_fps",) and report.known_outside_signals == ("x/h_ft",)
    assert report.row("x/v_fps").result == "outside" and "FAIL (1 failing), 1 known outside" in report.format_table()


def test_a_known_outside_signal_no_source_has_fails():
    report = compare_to_sources(trace(T, x__h_ft=1000.0 + T), BAND, ZERO, (), "case",
                                {"x/typo_ft": KnownOutside(1.0, "a cause")})
    assert not report.passed and report.unmatched_known == ("x/typo_ft",) and report.failing_signals == ("x/typo_ft",)
    assert "compared with no source: x/typo_ft" in report.format_table()


@pytest.mark.parametrize("by, cause", [(0.0, "a cause"), (-1.0, "a cause"), (float("nan"), "a cause"), (1.0, " ")])
def test_a_known_outside_needs_a_positive_bound_and_a_cause(by, cause):
    with pytest.raises(AnalysisError, match="expected a"):
        KnownOutside(by, cause)


def test_a_known_early_end_passes_within_its_bound_and_fails_beyond_or_stale():
    short = trace(T[:51], x__h_ft=1000.0 + T[:51])  # ends at 5 s, the sources at 10 s
    known = compare_to_sources(short, sources([-1.0, 1.0]), ZERO, (), "case", known_early_end=KnownOutside(6.0, "wrote more"))
    assert known.passed and known.span_result == "known outside" and known.span_short_s == pytest.approx(5.0)
    assert "ends at 5.000 s" in known.span_note and "(known: wrote more; by <= 6 s)" in known.format_table()
    assert known.to_dict()["span_known"] == {"by": 6.0, "cause": "wrote more"}
    beyond = compare_to_sources(short, sources([-1.0, 1.0]), ZERO, (), "case", known_early_end=KnownOutside(4.0, "wrote more"))
    assert not beyond.passed and beyond.span_result == "beyond known" and "more than its known bound 4 s" in beyond.format_table()
    full = compare_to_sources(trace(T, x__h_ft=1000.0 + T), sources([-1.0, 1.0]), ZERO, (), "case",
                              known_early_end=KnownOutside(6.0, "wrote more"))
    assert not full.passed and full.span_result == "stale known" and "remove it from the manifest" in full.format_table()
