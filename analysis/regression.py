"""Comparison of a trace with a reference history: per-signal tolerances, one report row per signal.

Pure: traces in (pandas DataFrames with a ``time_s`` column and one column per signal, JSBSim
property names verbatim), a :class:`RegressionReport` out. Nothing here imports the runner or
JSBSim, so a flight-test CSV can be compared without either (:func:`import_csv_reference`).

The rules (``docs/regression.md``):

- The obtained trace is interpolated onto the reference's time base over the span both cover
  (``numpy.interp``); when both have the same time stamps nothing is interpolated.
- A signal passes when ``|obtained - reference| <= abs + rel * |reference|`` at every reference
  sample of the common span. Angles listed as wrapping (headings, bank) are compared by their
  wrapped difference, ``(d + 180) % 360 - 180`` (or the radian equivalent).
- A signal of the reference missing from the obtained trace, a signal of the obtained trace
  missing from the reference (unless ``allow_extra``), and spans that differ by more than one
  reference sample interval (row ``time_s``) are failures.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pandas as pd

from sortie.errors import AnalysisError
from sortie.io import jsonable
from sortie.trace import TIME_COLUMN
from sortie.units import FT, KT, LBF


@dataclass(frozen=True)
class Tolerance:
    """Allowed error of one signal: ``|obtained - reference| <= abs + rel * |reference|``.

    ``abs`` is in the signal's own unit (the property name's suffix), ``rel`` is a fraction [-].
    """

    abs: float
    rel: float

    def __post_init__(self) -> None:
        for name in ("abs", "rel"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise AnalysisError(f"tolerance {name} = {value!r}: expected a finite number >= 0")

    def allowed(self, reference: np.ndarray) -> np.ndarray:
        """The allowed error at each reference value [signal unit]."""
        return self.abs + self.rel * np.abs(reference)


# Defaults per kind of signal, keyed by the unit suffix of the property name. JSBSim is
# deterministic: the same model, scenario, JSBSim build and machine give bit-identical traces. The
# tolerances leave room for another CPU or libm (last-bit differences that a 200-s run can grow
# by a few orders of magnitude): 1e-6 relative, plus an absolute floor of about 1e-6 of each
# unit's typical magnitude, for signals that pass through zero.
DEFAULT_TOLERANCE = Tolerance(abs=1e-9, rel=1e-6)
DEFAULT_KIND_TOLERANCES = MappingProxyType({
    "-deg": Tolerance(abs=1e-6, rel=1e-6),       # angles [deg]
    "-rad": Tolerance(abs=2e-8, rel=1e-6),       # angles [rad] (1e-6 deg)
    "-rad_sec": Tolerance(abs=2e-8, rel=1e-6),   # body rates [rad/s]
    "-deg_sec": Tolerance(abs=1e-6, rel=1e-6),   # rates [deg/s]
    "-ft": Tolerance(abs=1e-4, rel=1e-6),        # altitudes, distances [ft]
    "-mt": Tolerance(abs=3e-5, rel=1e-6),        # distances [m]
    "-fps": Tolerance(abs=1e-5, rel=1e-6),       # speeds [ft/s]
    "-kts": Tolerance(abs=1e-5, rel=1e-6),       # speeds [kt]
    "mach": Tolerance(abs=1e-8, rel=1e-6),       # velocities/mach [-]
    "-norm": Tolerance(abs=1e-9, rel=1e-6),      # normalised commands and positions [-]
    "-lbs": Tolerance(abs=1e-3, rel=1e-6),       # forces [lbf]
})
# Signals compared by their wrapped difference (their value jumps by a full turn at +-180 deg).
DEFAULT_WRAP_ANGLES = ("attitude/psi-deg", "attitude/psi-rad", "attitude/phi-deg", "attitude/phi-rad",
                       "flight-path/psi-gt-deg", "flight-path/psi-gt-rad", "attitude/heading-true-rad")


@dataclass(frozen=True)
class ToleranceTable:
    """Which tolerance applies to a signal: its own entry, else its kind (unit suffix), else the default.

    Parameters
    ----------
    default
        For signals with neither an entry nor a known suffix.
    kinds
        Unit suffix of the property name (``"-deg"``, ``"-ft"``, ``"mach"``) -> tolerance; the
        longest suffix that matches wins.
    signals
        Property name -> tolerance.
    """

    default: Tolerance = DEFAULT_TOLERANCE
    kinds: Mapping[str, Tolerance] = field(default_factory=lambda: DEFAULT_KIND_TOLERANCES)
    signals: Mapping[str, Tolerance] = field(default_factory=lambda: MappingProxyType({}))

    def for_signal(self, signal: str) -> Tolerance:
        """The tolerance of ``signal`` (a JSBSim property name)."""
        if signal in self.signals:
            return self.signals[signal]
        matches = [suffix for suffix in self.kinds if signal.endswith(suffix)]
        return self.kinds[max(matches, key=len)] if matches else self.default


@dataclass(frozen=True)
class SignalResult:
    """One report row: how far one signal moved from its reference.

    Errors are in the signal's unit; times [s] are on the reference's time base. For the row
    ``time_s`` the error is the larger of the start and end differences of the two spans and the
    tolerance one reference sample interval.
    """

    signal: str
    max_abs_error: float  # max |obtained - reference| (wrapped for angles); nan when not compared
    time_of_max_s: float | None
    rms_error: float
    first_exceedance_s: float | None  # first time the error exceeds the tolerance; None if never
    abs_tol: float
    rel_tol: float
    passed: bool
    note: str = ""

    def to_dict(self) -> dict:
        return jsonable(asdict(self), "regression report")


@dataclass(frozen=True)
class RegressionReport:
    """The comparison of one trace with its reference: one row per signal, and what could not be compared."""

    scenario: str
    passed: bool
    rows: tuple[SignalResult, ...]
    missing_signals: tuple[str, ...]  # in the reference, not in the obtained trace
    extra_signals: tuple[str, ...]  # in the obtained trace, not in the reference
    duration_mismatch: str | None  # the two spans, when they differ by more than a sample
    provenance_flags: tuple[str, ...] = ()  # what made the reference differs from this run

    @property
    def failing_signals(self) -> tuple[str, ...]:
        """Signals (and ``time_s``) that failed, in row order."""
        return tuple(row.signal for row in self.rows if not row.passed)

    def row(self, signal: str) -> SignalResult:
        """The row of ``signal``."""
        for row in self.rows:
            if row.signal == signal:
                return row
        raise KeyError(f"{signal!r} is not in the report of {self.scenario!r}")

    def to_dict(self) -> dict:
        return {
            "scenario": self.scenario,
            "passed": self.passed,
            "rows": [row.to_dict() for row in self.rows],
            "missing_signals": list(self.missing_signals),
            "extra_signals": list(self.extra_signals),
            "duration_mismatch": self.duration_mismatch,
            "provenance_flags": list(self.provenance_flags),
            "failing_signals": list(self.failing_signals),
        }

    def to_pandas(self) -> pd.DataFrame:
        """One row per signal."""
        return pd.DataFrame([asdict(row) for row in self.rows])

    def format_table(self, failing_only: bool = False) -> str:
        """The report as plain text: a header line, flags, then one line per signal."""
        verdict = "PASS" if self.passed else f"FAIL ({len(self.failing_signals)} failing)"
        lines = [f"{self.scenario}: {verdict}"]
        lines += [f"  flag: {flag}" for flag in self.provenance_flags]
        if self.duration_mismatch:
            lines.append(f"  duration: {self.duration_mismatch}")
        if self.extra_signals:
            lines.append(f"  extra signals (not in the reference): {', '.join(self.extra_signals)}")
        rows = [row for row in self.rows if not (failing_only and row.passed)]
        if rows:
            width = max(len("signal"), *(len(row.signal) for row in rows))
            lines.append(f"  {'signal':<{width}}  {'max |err|':>11}  {'at [s]':>8}  {'rms':>10}  "
                         f"{'first > tol':>11}  {'abs tol':>9}  {'rel tol':>9}  result")
            for row in rows:
                lines.append(
                    f"  {row.signal:<{width}}  {_num(row.max_abs_error, '11.4g')}  {_num(row.time_of_max_s, '8.3f')}  "
                    f"{_num(row.rms_error, '10.3g')}  {_num(row.first_exceedance_s, '11.3f')}  "
                    f"{row.abs_tol:9.2g}  {row.rel_tol:9.2g}  {'pass' if row.passed else 'FAIL'}"
                    + (f"  {row.note}" if row.note else ""))
        return "\n".join(lines)


@dataclass(frozen=True)
class AlignedSignal:
    """A signal of both traces on the reference's time base (the common span only)."""

    signal: str
    time_s: np.ndarray
    obtained: np.ndarray
    reference: np.ndarray
    error: np.ndarray  # obtained - reference, wrapped for angles
    allowed: np.ndarray  # abs + rel * |reference|
    interpolated: bool = False  # the obtained trace was interpolated onto the reference's time stamps


def compare_traces(
    obtained: pd.DataFrame,
    reference: pd.DataFrame,
    tolerances: ToleranceTable | Mapping[str, Tolerance] | None = None,
    angle_signals: Iterable[str] = DEFAULT_WRAP_ANGLES,
    scenario: str = "",
    allow_extra: bool = False,
) -> RegressionReport:
    """Compare ``obtained`` with ``reference``, signal by signal, on the reference's time base.

    Parameters
    ----------
    obtained, reference
        Traces: ``time_s`` [s] and one column per signal. The reference may be sampled at another
        rate; its time base is the one compared on.
    tolerances
        A :class:`ToleranceTable`, or signal -> :class:`Tolerance` (other signals get the
        defaults per kind); None: the defaults per kind.
    angle_signals
        Signals compared by their wrapped difference; the period is 360 for names ending in
        ``-deg``, 2 pi otherwise.
    scenario
        Name put in the report.
    allow_extra
        Signals of ``obtained`` that the reference lacks are listed but do not fail (for a
        reference imported from another tool, which has only a few of the signals).

    Returns
    -------
    RegressionReport
        Row ``time_s`` first (the spans), then the reference's signals in its order, then the
        extra signals.

    Raises
    ------
    AnalysisError
        A trace has no ``time_s`` column, or a time column that is not increasing.
    """
    table = _tolerance_table(tolerances)
    wrap = frozenset(angle_signals)
    t_obt, t_ref = _time(obtained, "obtained"), _time(reference, "reference")
    ref_signals = [c for c in reference.columns if c != TIME_COLUMN]
    obt_signals = [c for c in obtained.columns if c != TIME_COLUMN]
    missing = tuple(s for s in ref_signals if s not in obtained.columns)
    extra = tuple(s for s in obt_signals if s not in reference.columns)

    span_row, mismatch, in_span = _span_row(t_obt, t_ref)
    rows = [span_row]
    for signal in ref_signals:
        tol = table.for_signal(signal)
        if signal in missing:
            rows.append(SignalResult(signal, math.nan, None, math.nan, None, tol.abs, tol.rel, False,
                                     "missing from the obtained trace"))
            continue
        aligned = _align(obtained, reference, signal, t_obt, t_ref, in_span, tol, signal in wrap)
        rows.append(_row(aligned, tol, signal in wrap, aligned.interpolated))
    for signal in extra:
        tol = table.for_signal(signal)
        rows.append(SignalResult(signal, math.nan, None, math.nan, None, tol.abs, tol.rel, allow_extra,
                                 "not in the reference"))
    passed = all(row.passed for row in rows)
    return RegressionReport(scenario=scenario, passed=passed, rows=tuple(rows), missing_signals=missing,
                            extra_signals=extra, duration_mismatch=mismatch)


def align_signal(
    obtained: pd.DataFrame,
    reference: pd.DataFrame,
    signal: str,
    tolerance: Tolerance,
    wrap_angle: bool = False,
) -> AlignedSignal:
    """One signal of both traces on the reference's time base over the common span (for plots)."""
    t_obt, t_ref = _time(obtained, "obtained"), _time(reference, "reference")
    _, _, in_span = _span_row(t_obt, t_ref)
    return _align(obtained, reference, signal, t_obt, t_ref, in_span, tolerance, wrap_angle)


def _align(obtained, reference, signal, t_obt, t_ref, in_span, tol, wrap_angle) -> AlignedSignal:
    times = t_ref[in_span]
    ref = reference[signal].to_numpy(dtype=float)[in_span]
    obt = obtained[signal].to_numpy(dtype=float)
    period = _period(signal) if wrap_angle else None
    on_reference_base = (t_obt >= times[0]) & (t_obt <= times[-1]) if len(times) else np.zeros(len(t_obt), bool)
    if _same_times(t_obt[on_reference_base], times):  # same time stamps (one may be longer): no interpolation
        obt = obt[on_reference_base]
        interpolated = False
    else:
        interpolated = True
        if period is not None:  # unwrap before interpolating, so a jump of a full turn is not smeared
            obt = _unwrap(obt, period)
        obt = np.interp(times, t_obt, obt) if len(times) else np.empty(0)
    error = obt - ref
    if period is not None:
        error = (error + period / 2) % period - period / 2
    return AlignedSignal(signal, times, obt, ref, error, tol.allowed(ref), interpolated)


def _row(aligned: AlignedSignal, tol: Tolerance, wrapped: bool, interpolated: bool) -> SignalResult:
    notes = []
    if wrapped:
        notes.append("angle compared with wrap-around")
    if interpolated:
        notes.append("interpolated onto the reference's time base")
    error, times = aligned.error, aligned.time_s
    if len(error) == 0:
        return SignalResult(aligned.signal, math.nan, None, math.nan, None, tol.abs, tol.rel, False,
                            "; ".join(notes + ["no common time span"]))
    nan_obt, nan_ref = np.isnan(aligned.obtained), np.isnan(aligned.reference)
    both_nan = nan_obt & nan_ref
    magnitude = np.where(both_nan, 0.0, np.abs(error))  # NaN in one of the two counts as a failure
    magnitude = np.where(np.isnan(magnitude), np.inf, magnitude)
    if np.any(nan_obt != nan_ref):
        notes.append(f"NaN in one trace only, first at {times[np.argmax(nan_obt != nan_ref)]:.3f} s")
    allowed = np.where(np.isnan(aligned.allowed), 0.0, aligned.allowed)
    exceeding = magnitude > allowed
    i_max = int(np.argmax(magnitude))
    finite = magnitude[np.isfinite(magnitude)]
    rms = float(np.sqrt(np.mean(finite**2))) if len(finite) == len(magnitude) else math.inf
    return SignalResult(
        signal=aligned.signal,
        max_abs_error=float(magnitude[i_max]),
        time_of_max_s=float(times[i_max]),
        rms_error=rms,
        first_exceedance_s=float(times[np.argmax(exceeding)]) if exceeding.any() else None,
        abs_tol=tol.abs,
        rel_tol=tol.rel,
        passed=not bool(exceeding.any()),
        note="; ".join(notes),
    )


def _span_row(t_obt: np.ndarray, t_ref: np.ndarray) -> tuple[SignalResult, str | None, np.ndarray]:
    """The ``time_s`` row, the mismatch text (or None) and the reference samples in the common span."""
    dt = float(np.median(np.diff(t_ref))) if len(t_ref) > 1 else 0.0
    start_error = abs(t_obt[0] - t_ref[0]) if len(t_obt) and len(t_ref) else math.inf
    end_error = abs(t_obt[-1] - t_ref[-1]) if len(t_obt) and len(t_ref) else math.inf
    slack = 1e-9 * max(1.0, float(np.max(np.abs(t_ref))) if len(t_ref) else 1.0)
    if len(t_obt) and len(t_ref):
        in_span = (t_ref >= t_obt[0] - slack) & (t_ref <= t_obt[-1] + slack)
    else:
        in_span = np.zeros(len(t_ref), dtype=bool)
    worst = max(start_error, end_error)
    passed = worst <= dt * (1 + 1e-6) + slack
    mismatch = None
    note = ""
    if not passed:
        mismatch = (f"obtained {_span(t_obt)}, reference {_span(t_ref)}: "
                    f"{'shorter' if len(t_obt) and len(t_ref) and t_obt[-1] < t_ref[-1] else 'different'}"
                    f" by {worst:.4g} s")
        note = mismatch
    at = None if not (len(t_obt) and len(t_ref)) else float(t_ref[0] if start_error >= end_error else t_ref[-1])
    row = SignalResult(TIME_COLUMN, float(worst), at, math.nan, None if passed else at, dt, 0.0, bool(passed), note)
    return row, mismatch, in_span


def _span(t: np.ndarray) -> str:
    return f"{t[0]:.3f}-{t[-1]:.3f} s ({len(t)} samples)" if len(t) else "empty"


def _same_times(a: np.ndarray, b: np.ndarray) -> bool:
    return len(a) == len(b) and bool(np.array_equal(a, b))


def _time(trace: pd.DataFrame, label: str) -> np.ndarray:
    if TIME_COLUMN not in trace.columns:
        raise AnalysisError(f"the {label} trace has no {TIME_COLUMN!r} column "
                            f"(columns: {', '.join(map(str, trace.columns[:8]))})")
    t = trace[TIME_COLUMN].to_numpy(dtype=float)
    if len(t) > 1 and not np.all(np.diff(t) > 0):
        raise AnalysisError(f"the {label} trace's {TIME_COLUMN!r} is not strictly increasing")
    return t


def _period(signal: str) -> float:
    return 360.0 if signal.endswith("-deg") else 2 * math.pi


def _unwrap(values: np.ndarray, period: float) -> np.ndarray:
    good = ~np.isnan(values)
    out = values.copy()
    out[good] = np.unwrap(values[good], period=period)
    return out


def _tolerance_table(tolerances) -> ToleranceTable:
    if tolerances is None:
        return ToleranceTable()
    if isinstance(tolerances, ToleranceTable):
        return tolerances
    return ToleranceTable(signals=MappingProxyType(dict(tolerances)))


def _num(value: float | None, spec: str) -> str:
    width = int(re.match(r"\d+", spec).group())
    return f"{'-':>{width}}" if value is None or (isinstance(value, float) and math.isnan(value)) else format(value, spec)




# --- references from other tools -------------------------------------------------------------

UNIT_CONVERSIONS: Mapping[str, Callable[[np.ndarray], np.ndarray]] = MappingProxyType({
    "ft->m": lambda x: x * FT,
    "m->ft": lambda x: x / FT,
    "deg->rad": np.deg2rad,
    "rad->deg": np.rad2deg,
    "kts->m/s": lambda x: x * KT,
    "m/s->kts": lambda x: x / KT,
    "kts->fps": lambda x: x * KT / FT,
    "fps->kts": lambda x: x * FT / KT,
    "m/s->fps": lambda x: x / FT,
    "fps->m/s": lambda x: x * FT,
    "km/h->kts": lambda x: x / 3.6 / KT,
    "deg/s->rad/s": np.deg2rad,
    "rad/s->deg/s": np.rad2deg,
    "ms->s": lambda x: x / 1000.0,
    "percent->norm": lambda x: x / 100.0,
    "lbs->N": lambda x: x * LBF,
    "N->lbs": lambda x: x / LBF,
    "none": lambda x: x,
})


def import_csv_reference(
    csv_path: Path | str,
    mapping: Mapping[str, str],
    units: Mapping[str, str] | None = None,
    time_column: str = "Time",
) -> pd.DataFrame:
    """Read a history written by another tool as a reference trace.

    Parameters
    ----------
    csv_path
        CSV file with a header row (flight test, another simulator, JSBSim's own CSV output).
    mapping
        CSV column -> JSBSim property name (the signal it is compared with). Columns not named
        are dropped.
    units
        CSV column -> conversion into the property's unit, one of :data:`UNIT_CONVERSIONS`
        (``"m->ft"``, ``"rad->deg"``, ``"kts->fps"`` ...). The time column may be converted too
        (``"ms->s"``).
    time_column
        The CSV's time column [s, unless converted]; it becomes ``time_s``.

    Returns
    -------
    pandas.DataFrame
        ``time_s`` then the mapped signals, float64, in the mapping's order.

    Raises
    ------
    AnalysisError
        The file cannot be read, a named column is missing, a conversion is unknown, two
        columns map to one signal, or a value is not a number.
    """
    csv_path = Path(csv_path)
    units = dict(units or {})
    try:
        table = pd.read_csv(csv_path, skipinitialspace=True)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise AnalysisError(f"{csv_path}: cannot read the CSV file ({exc})") from None
    table.columns = [str(c).strip() for c in table.columns]
    wanted = [time_column, *(c for c in mapping if c != time_column)]
    absent = [c for c in wanted + list(units) if c not in table.columns]
    if absent:
        raise AnalysisError(f"{csv_path}: no column {', '.join(map(repr, absent))}; the columns are "
                            f"{', '.join(map(repr, table.columns))}")
    for column, conversion in units.items():
        if conversion not in UNIT_CONVERSIONS:
            raise AnalysisError(f"{csv_path}: column {column!r}: unknown unit conversion {conversion!r}; "
                                f"expected one of {', '.join(UNIT_CONVERSIONS)}")
    targets = [mapping[c] for c in wanted[1:]]
    repeated = sorted({t for t in targets if targets.count(t) > 1} | ({TIME_COLUMN} & set(targets)))
    if repeated:
        raise AnalysisError(f"{csv_path}: several columns map to {', '.join(map(repr, repeated))}")
    out = {}
    for column, target in zip(wanted, [TIME_COLUMN, *targets]):
        try:
            values = pd.to_numeric(table[column], errors="raise").to_numpy(dtype=float)
        except (ValueError, TypeError) as exc:
            raise AnalysisError(f"{csv_path}: column {column!r} is not numeric ({exc})") from None
        out[target] = UNIT_CONVERSIONS[units[column]](values) if column in units else values
    trace = pd.DataFrame(out)
    _time(trace, f"{csv_path}")
    return trace


# --- plots and CI output -----------------------------------------------------------------------

def plot_signal_regression(aligned: AlignedSignal, path: Path | str, title: str = "") -> Path:
    """Overlay (reference and obtained) and difference with the tolerance band, as one PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from sortie.analysis.linear_plots import save_figure

    figure = Figure(figsize=(9.0, 6.0), dpi=100, layout="constrained")
    FigureCanvasAgg(figure)
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    top.plot(aligned.time_s, aligned.reference, color="0.3", linewidth=1.6, label="reference")
    top.plot(aligned.time_s, aligned.obtained, color="tab:red", linewidth=0.9, linestyle="--", label="obtained")
    top.set_ylabel(aligned.signal)
    top.legend(loc="best")
    top.set_title(title or aligned.signal)
    bottom.plot(aligned.time_s, aligned.error, color="tab:red", linewidth=0.9, label="obtained - reference")
    bottom.fill_between(aligned.time_s, -aligned.allowed, aligned.allowed, color="tab:green", alpha=0.25,
                        label="tolerance")
    exceeding = np.abs(aligned.error) > aligned.allowed
    if exceeding.any():
        first = aligned.time_s[np.argmax(exceeding)]
        for axes in (top, bottom):
            axes.axvline(first, color="tab:orange", linewidth=0.8, linestyle=":")
    bottom.set_xlabel("time [s]")
    bottom.set_ylabel("difference")
    bottom.legend(loc="best")
    for axes in (top, bottom):
        axes.grid(linewidth=0.4, alpha=0.5)
    return save_figure(figure, path)


def sanitise_signal_name(signal: str) -> str:
    """A file name for a signal's plot: ``aero/alpha-deg`` -> ``aero_alpha-deg``."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", signal).strip("_") or "signal"


def write_junit(reports: Sequence[RegressionReport], path: Path | str, suite: str = "sortie check") -> Path:
    """Write a JUnit XML file: one test case per scenario, failures listing the failing signals."""
    path = Path(path)
    failures = sum(not r.passed for r in reports)
    root = ET.Element("testsuites", name=suite, tests=str(len(reports)), failures=str(failures))
    suite_element = ET.SubElement(root, "testsuite", name=suite, tests=str(len(reports)),
                                  failures=str(failures), errors="0")
    for report in reports:
        case = ET.SubElement(suite_element, "testcase", classname="sortie.check", name=report.scenario)
        if not report.passed:
            failure = ET.SubElement(case, "failure", type="RegressionMismatch",
                                    message="failing signals: " + ", ".join(report.failing_signals))
            failure.text = report.format_table(failing_only=True)
        if report.provenance_flags:
            ET.SubElement(case, "system-out").text = "\n".join(report.provenance_flags)
    path.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path
