"""Comparison of a trace with a reference history: per-signal tolerances, one report row per signal.

Pure: traces in (pandas DataFrames with a ``time_s`` column and one column per signal, JSBSim
property names verbatim), a :class:`RegressionReport` out. Nothing here imports the runner or
JSBSim, so a flight-test CSV can be compared without either (read it with
:func:`sortie.runner.record.csv_import.import_csv_reference`). The plot of a signal is
:func:`sortie.analysis.regression_plots.plot_signal_regression`.

The rules (``docs/regression.md``):

- The obtained trace is interpolated onto the reference's time base over the span both cover
  (``numpy.interp``); when both have the same time stamps nothing is interpolated.
- A signal passes when ``|obtained - reference| <= abs + rel * |reference|`` at every reference
  sample of the common span. Every angle (:func:`is_angle`: the name ends in an angle's unit) and
  every signal listed as one is compared by its wrapped difference, ``(d + 180) % 360 - 180`` (or
  the radian equivalent), and unwrapped before it is interpolated.
- A signal of the reference missing from the obtained trace, a signal of the obtained trace
  missing from the reference (unless ``allow_extra``), and spans that differ by more than one
  reference sample interval (row ``time_s``) are failures.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from types import MappingProxyType

import numpy as np
import pandas as pd

from sortie.errors import AnalysisError
from sortie.io import jsonable
from sortie.trace import TIME_COLUMN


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
# An angle's unit: the last "-" part of the name's last component, "deg", "rad" or "degrees"
# (aero/alpha-deg, position/long-gc-rad, fcs/heading-true-degrees); or a quantity's name then
# "_deg" / "_rad" (JSBSim's position/vrp-longitude_deg, guidance/target_wp_latitude_rad). Not a
# rate (-deg_sec, -rad_sec2), a temperature (-degF), nor a DAVE-ML gain per angle (-_deg for 1/deg,
# -deg_deg, -s_rad).
ANGLE_UNITS = ("deg", "rad", "degrees")
_UNIT_WORDS = frozenset({"deg", "rad", "sec", "frac", "nmi", "min"})


def is_angle(signal: str) -> bool:
    """Whether ``signal`` is an angle, by the unit its name ends in (see :data:`ANGLE_UNITS`).

    Every angle is compared by its wrapped difference: a difference of a whole turn is none. For an
    angle whose range spans less than half a turn (latitude, pitch, flight-path angle, sideslip,
    surface deflections) no two values lie more than half a turn apart, so the wrapped difference
    is the plain one; for the periodic ones (longitude, heading, bank, angle of attack) it is the
    only meaningful one.
    """
    last = signal.rsplit("/", 1)[-1]
    if "-" in last and last.rsplit("-", 1)[1] in ANGLE_UNITS:
        return True
    word, _, unit = last.rpartition("_")
    quantity = word.rsplit("-", 1)[-1].rsplit("_", 1)[-1]
    return unit in ("deg", "rad") and len(quantity) >= 3 and quantity.isalpha() and quantity not in _UNIT_WORDS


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
    wrapped: bool = False  # compared as an angle (wrapped difference)


def compare_traces(
    obtained: pd.DataFrame,
    reference: pd.DataFrame,
    tolerances: ToleranceTable | Mapping[str, Tolerance] | None = None,
    angle_signals: Iterable[str] = (),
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
        Further signals compared by their wrapped difference, besides every angle
        (:func:`is_angle`); the period is 360 for names ending in ``deg`` or ``degrees``, 2 pi otherwise.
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
    t_obt, t_ref = time_base(obtained, "obtained"), time_base(reference, "reference")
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
        rows.append(_row(aligned, tol, aligned.wrapped, aligned.interpolated))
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
    """One signal of both traces on the reference's time base over the common span (for plots).

    ``wrap_angle``: compare it as an angle even if its name does not say so (:func:`is_angle`).
    """
    t_obt, t_ref = time_base(obtained, "obtained"), time_base(reference, "reference")
    _, _, in_span = _span_row(t_obt, t_ref)
    return _align(obtained, reference, signal, t_obt, t_ref, in_span, tolerance, wrap_angle)


def _align(obtained, reference, signal, t_obt, t_ref, in_span, tol, wrap_angle) -> AlignedSignal:
    times = t_ref[in_span]
    ref = reference[signal].to_numpy(dtype=float)[in_span]
    obt = obtained[signal].to_numpy(dtype=float)
    period = _period(signal) if wrap_angle or is_angle(signal) else None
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
    return AlignedSignal(signal, times, obt, ref, error, tol.allowed(ref), interpolated, period is not None)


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


def time_base(trace: pd.DataFrame, label: str) -> np.ndarray:
    """The ``time_s`` column of a trace [s], checked to be strictly increasing; ``label`` names the trace."""
    if TIME_COLUMN not in trace.columns:
        raise AnalysisError(f"the {label} trace has no {TIME_COLUMN!r} column "
                            f"(columns: {', '.join(map(str, trace.columns[:8]))})")
    t = trace[TIME_COLUMN].to_numpy(dtype=float)
    if len(t) > 1 and not np.all(np.diff(t) > 0):
        raise AnalysisError(f"the {label} trace's {TIME_COLUMN!r} is not strictly increasing")
    return t


def _period(signal: str) -> float:
    return 360.0 if signal.endswith(("deg", "degrees")) else 2 * math.pi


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
