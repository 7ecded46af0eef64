"""Comparison of a trace with several histories of the same case (other simulations, other tools).

Pure, like :mod:`sortie.analysis.regression`: traces in (``time_s`` and one column per signal,
JSBSim property names verbatim), a :class:`MultiSourceReport` out; no runner, no JSBSim. The
rules (``docs/regression.md``, "Multi-source references"):

- Each source is compared on its own time stamps over the span it shares with the obtained trace
  (the obtained trace interpolated onto them): ``d_i = source_i - obtained``, wrapped for angles
  (every signal :func:`~sortie.analysis.regression.is_angle` names one, and those listed), so the
  band of an angle is that of its wrapped differences: across the date line or north, fractions of
  a degree, not a turn.
- The band the sources span is, at each obtained time stamp, ``[min_i d_i, max_i d_i]`` (each
  ``d_i`` interpolated there, from the sources that have the signal and cover that time). The
  obtained value lies in the band, widened by the signal's tolerance ``abs + rel * |obtained|``,
  when ``min_i d_i - tol <= 0 <= max_i d_i + tol``. With one source the band is that source.
- Per signal the report gives the largest difference to each source, to the nearest source (the
  smallest of those), to the sources' mean, the band's largest width, how far outside the widened
  band the obtained value gets and when it first leaves it, and how far outside the sources' own
  band: a signal within only by its tolerance (the floor) is listed as such (``floor_signals``).
- A signal may be declared *known outside* (:class:`KnownOutside`: a bound and a cause). Strict,
  like a strict xfail: outside by no more than the bound it passes, reported with its cause;
  further outside it fails; within the band it fails too (the declaration is stale). The band and
  the tolerances are not widened by it. Likewise a run may be declared to end up to so many seconds
  before the longest source (sources that wrote more than the case's duration).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, replace
from types import MappingProxyType

import numpy as np
import pandas as pd

from sortie.analysis.regression import (
    Tolerance,
    ToleranceTable,
    align_signal,
    is_angle,
    time_base,
)
from sortie.errors import AnalysisError
from sortie.io import jsonable
from sortie.trace import TIME_COLUMN


@dataclass(frozen=True)
class KnownOutside:
    """A signal known to lie outside its widened band: by at most ``by`` [the signal's unit], for ``cause``."""

    by: float
    cause: str

    def __post_init__(self) -> None:
        if not (isinstance(self.by, (int, float)) and math.isfinite(self.by) and self.by > 0):
            raise AnalysisError(f"known outside by {self.by!r}: expected a finite number > 0")
        if not isinstance(self.cause, str) or not self.cause.strip():
            raise AnalysisError(f"known outside cause {self.cause!r}: expected a non-empty string")


# BandResult.result: the row's verdict
WITHIN, OUTSIDE, KNOWN, BEYOND_KNOWN, STALE_KNOWN = "within", "outside", "known outside", "beyond known", "stale known"


@dataclass(frozen=True)
class BandResult:
    """One signal: the obtained trace against every source that has it. Differences in the signal's unit."""

    signal: str
    sources: tuple[str, ...]  # the sources that have the signal
    max_abs_difference: Mapping[str, float]  # source -> max |source - obtained|
    nearest_source: str | None  # the source with the smallest max |difference|
    nearest_max_abs: float  # that smallest max |difference|
    mean_max_abs: float  # max |mean of the sources - obtained|
    band_width_max: float  # max of (max_i d_i - min_i d_i): how far the sources disagree
    outside_max: float  # max distance of the obtained value outside the widened band (0: always within)
    time_outside_s: float | None  # first time outside the widened band; None if never
    abs_tol: float
    rel_tol: float
    within: bool  # within the widened band everywhere (a known-outside declaration does not change it)
    note: str = ""
    known: KnownOutside | None = None  # declared known outside (manifest ``known_outside``)
    outside_band_max: float = 0.0  # max distance of the obtained value outside the sources' own band (not widened)

    @property
    def within_by_floor(self) -> bool:
        """Within only because of the tolerance floor: outside the sources' own band, by less than the
        tolerance (where the sources agree to the last digit, a last-digit difference)."""
        return self.within and self.outside_band_max > 0

    @property
    def result(self) -> str:
        """``within``, ``outside``, ``known outside`` (by no more than its bound: passes), ``beyond known``
        (further outside than its bound) or ``stale known`` (declared known outside but within)."""
        if self.known is None:
            return WITHIN if self.within else OUTSIDE
        if self.within:
            return STALE_KNOWN
        return KNOWN if self.outside_max <= self.known.by else BEYOND_KNOWN

    @property
    def passed(self) -> bool:
        return self.result in (WITHIN, KNOWN)

    def explanation(self) -> str:
        """What a known-outside declaration says of this row ("" without one)."""
        if self.known is None:
            return ""
        bound = f"{self.known.by:.3g}"
        return {KNOWN: f"outside (known: {self.known.cause}; by <= {bound})",
                BEYOND_KNOWN: f"outside by more than its known bound {bound} (known: {self.known.cause})",
                STALE_KNOWN: "listed as known outside but now within: remove it from the manifest"}[self.result]

    def to_dict(self) -> dict:
        data = asdict(self)
        data["max_abs_difference"] = dict(self.max_abs_difference)
        data["sources"] = list(self.sources)
        data["result"] = self.result
        data["passed"] = self.passed
        data["within_by_floor"] = self.within_by_floor
        return jsonable(data, "multi-source report")


@dataclass(frozen=True)
class MultiSourceReport:
    """The comparison of one trace with the sources of a multi-source reference."""

    scenario: str
    sources: tuple[str, ...]
    rows: tuple[BandResult, ...]
    missing_signals: tuple[str, ...]  # in a source, not in the obtained trace
    span_note: str | None = None  # the obtained trace ends before a source does
    provenance_flags: tuple[str, ...] = ()  # where the sources came from (reported, never a failure)
    unmatched_known: tuple[str, ...] = ()  # declared known outside, but no source has them (a failure)
    span_short_s: float = 0.0  # how far the obtained trace ends before the last source ends [s] (0: it covers all)
    span_known: KnownOutside | None = None  # declared: the run may end up to ``by`` s before the last source

    @property
    def span_result(self) -> str:
        """As :attr:`BandResult.result` for the span: ``within`` (the run covers every source), ``outside``
        (it ends earlier), ``known outside``, ``beyond known`` or ``stale known``."""
        short = self.span_note is not None
        if self.span_known is None:
            return OUTSIDE if short else WITHIN
        if not short:
            return STALE_KNOWN
        return KNOWN if self.span_short_s <= self.span_known.by else BEYOND_KNOWN

    @property
    def span_passed(self) -> bool:
        return self.span_result in (WITHIN, KNOWN)

    @property
    def passed(self) -> bool:
        return (not self.missing_signals and self.span_passed and not self.unmatched_known
                and all(row.passed for row in self.rows))

    @property
    def failing_signals(self) -> tuple[str, ...]:
        return tuple(row.signal for row in self.rows if not row.passed) + self.missing_signals + self.unmatched_known

    @property
    def known_outside_signals(self) -> tuple[str, ...]:
        """The signals outside their band by no more than their declared bound (they pass)."""
        return tuple(row.signal for row in self.rows if row.result == KNOWN)

    @property
    def floor_signals(self) -> tuple[str, ...]:
        """The signals within only by their tolerance floor (:attr:`BandResult.within_by_floor`): outside
        the band the sources span, by less than the manifest's tolerance (they pass)."""
        return tuple(row.signal for row in self.rows if row.within_by_floor and row.known is None)

    @property
    def has_known(self) -> bool:
        """Something passes only because it is declared: a known-outside signal or a known early end."""
        return bool(self.known_outside_signals) or self.span_result == KNOWN

    def worst(self) -> str:
        """The failing signal furthest outside its band ("outside signal"), else the stale declarations
        ("stale known signal"), else the known one furthest outside ("outside signal (known)"), else "within"."""
        failing = [row for row in self.rows if not row.passed and not row.within]
        stale = [row.signal for row in self.rows if row.result == STALE_KNOWN] + list(self.unmatched_known) + (
            ["early end"] if self.span_result == STALE_KNOWN else [])
        known = [row for row in self.rows if row.result == KNOWN]
        if failing:
            row = max(failing, key=lambda r: r.outside_max)
            return f"{row.outside_max:.3g} outside {row.signal}"
        if stale:
            return "stale known " + ", ".join(stale)
        if known:
            row = max(known, key=lambda r: r.outside_max)
            return f"{row.outside_max:.3g} outside {row.signal} (known)"
        return "within"

    def row(self, signal: str) -> BandResult:
        for row in self.rows:
            if row.signal == signal:
                return row
        raise KeyError(f"{signal!r} is not in the report of {self.scenario!r}")

    def to_dict(self) -> dict:
        return {"scenario": self.scenario, "passed": self.passed, "sources": list(self.sources),
                "rows": [row.to_dict() for row in self.rows], "missing_signals": list(self.missing_signals),
                "span_note": self.span_note, "provenance_flags": list(self.provenance_flags),
                "span_short_s": self.span_short_s, "span_result": self.span_result,
                "span_known": asdict(self.span_known) if self.span_known else None,
                "unmatched_known": list(self.unmatched_known), "failing_signals": list(self.failing_signals),
                "known_outside_signals": list(self.known_outside_signals),
                "floor_signals": list(self.floor_signals)}

    def to_pandas(self) -> pd.DataFrame:
        """One row per signal; the differences to each source as columns ``diff <source>``."""
        records = []
        for row in self.rows:
            record = {k: v for k, v in asdict(row).items() if k not in ("max_abs_difference", "sources", "known")}
            record["sources"] = len(row.sources)
            record.update(result=row.result, passed=row.passed, known_by=row.known.by if row.known else math.nan,
                          known_cause=row.known.cause if row.known else None)
            record.update({f"diff {name}": row.max_abs_difference.get(name, math.nan) for name in self.sources})
            records.append(record)
        return pd.DataFrame(records)

    def format_table(self, failing_only: bool = False) -> str:
        """Plain text: a header line, then one line per signal (differences to each source, the band).

        With ``failing_only`` the rows that are not plainly within: the failing ones and the known outside.
        A line lists the signals within only by their tolerance floor, with how far outside the sources'
        band each lies; their rows read ``floor``.
        """
        known, floor = self.known_outside_signals, self.floor_signals
        verdict = ("PASS" if self.passed else f"FAIL ({len(self.failing_signals)} failing)") + (
            f", {len(known)} known outside" if known else "") + (f", {len(floor)} within by the tolerance floor only"
                                                                 if floor else "")
        lines = [f"{self.scenario}: {verdict} against {len(self.sources)} sources ({', '.join(self.sources)})"]
        if floor:
            lines.append("  within by the tolerance floor only (outside the sources' band by less than the manifest's "
                         "tolerance): " + ", ".join(f"{row.signal} by {row.outside_band_max:.3g}" for row in self.rows
                                                    if row.signal in floor))
        lines += [f"  flag: {flag}" for flag in self.provenance_flags]
        if self.span_note or self.span_known:
            lines.append(f"  span: {self.span_note or 'the obtained trace covers every source'}"
                         + (f"  {self._span_explanation()}" if self.span_known else ""))
        if self.missing_signals:
            lines.append(f"  missing from the obtained trace: {', '.join(self.missing_signals)}")
        if self.unmatched_known:
            lines.append(f"  listed as known outside but compared with no source: {', '.join(self.unmatched_known)} "
                         f"(remove them from the manifest)")
        rows = [row for row in self.rows if not (failing_only and row.result == WITHIN)]
        if rows:
            width = max(len("signal"), *(len(row.signal) for row in rows))
            lines.append(f"  {'signal':<{width}}  {'nearest':>10}  {'(source)':<8}  {'to mean':>10}  {'band':>10}  "
                         f"{'outside':>10}  {'from [s]':>8}  {'abs tol':>8}  {'rel tol':>8}  result  per source")
            for row in rows:
                per_source = " ".join(f"{name}:{value:.3g}" for name, value in row.max_abs_difference.items())
                lines.append(
                    f"  {row.signal:<{width}}  {row.nearest_max_abs:10.3g}  {row.nearest_source or '-':<8}  "
                    f"{row.mean_max_abs:10.3g}  {row.band_width_max:10.3g}  {row.outside_max:10.3g}  "
                    f"{'-' if row.time_outside_s is None else format(row.time_outside_s, '8.2f'):>8}  "
                    f"{row.abs_tol:8.2g}  {row.rel_tol:8.2g}  {_result_text(row)}  {per_source}"
                    + (f"  ({row.note})" if row.note else "") + (f"  {row.explanation()}" if row.known else ""))
        return "\n".join(lines)

    def _span_explanation(self) -> str:
        known = self.span_known
        return {KNOWN: f"(known: {known.cause}; by <= {known.by:g} s)",
                BEYOND_KNOWN: f"ends {self.span_short_s:.3g} s early, more than its known bound {known.by:g} s "
                              f"(known: {known.cause})",
                STALE_KNOWN: "listed as a known early end but the run now covers every source: "
                             "remove it from the manifest"}[self.span_result]


_RESULT_TEXT = {WITHIN: "within", OUTSIDE: "OUTSIDE", KNOWN: "known", BEYOND_KNOWN: "BEYOND", STALE_KNOWN: "STALE"}


def _result_text(row: BandResult) -> str:
    return "floor " if row.result == WITHIN and row.within_by_floor else _RESULT_TEXT[row.result]


@dataclass(frozen=True)
class SignalBand:
    """One signal on the obtained trace's time stamps: the obtained value and the sources around it (for plots)."""

    signal: str
    time_s: np.ndarray
    obtained: np.ndarray
    differences: Mapping[str, np.ndarray]  # source -> source - obtained (NaN outside its span)
    allowed: np.ndarray  # the widening: abs + rel * |obtained|
    wrapped: bool = False  # an angle: the differences are wrapped

    @property
    def lower(self) -> np.ndarray:
        return _nan_reduce(np.fmin, self.differences.values(), len(self.time_s))

    @property
    def upper(self) -> np.ndarray:
        return _nan_reduce(np.fmax, self.differences.values(), len(self.time_s))


def signal_band(obtained: pd.DataFrame, sources: Mapping[str, pd.DataFrame], signal: str, tolerance: Tolerance,
                wrap_angle: bool = False) -> SignalBand:
    """The sources of one signal about the obtained trace, on the obtained trace's time stamps.

    ``wrap_angle``: compare it as an angle even if its name does not say so (:func:`is_angle`).
    """
    t_obt = time_base(obtained, "obtained")
    values = obtained[signal].to_numpy(dtype=float)
    differences = {}
    for name, source in sources.items():
        if signal not in source.columns or source[signal].isna().all():
            continue
        aligned = align_signal(obtained, source, signal, tolerance, wrap_angle)
        if len(aligned.time_s) == 0:
            continue
        d = -aligned.error  # source - obtained, wrapped for angles
        good = ~np.isnan(d)
        inside = (t_obt >= aligned.time_s[0] - 1e-9) & (t_obt <= aligned.time_s[-1] + 1e-9)
        on_obtained = np.full(len(t_obt), np.nan)
        if good.sum() >= 1:
            on_obtained[inside] = np.interp(t_obt[inside], aligned.time_s[good], d[good])
        differences[name] = on_obtained
    return SignalBand(signal, t_obt, values, MappingProxyType(differences), tolerance.allowed(values),
                      wrap_angle or is_angle(signal))


def compare_to_sources(
    obtained: pd.DataFrame,
    sources: Mapping[str, pd.DataFrame],
    tolerances: ToleranceTable | None = None,
    angle_signals: Iterable[str] = (),
    scenario: str = "",
    known_outside: Mapping[str, KnownOutside] | None = None,
    known_early_end: KnownOutside | None = None,
) -> MultiSourceReport:
    """Compare ``obtained`` with each of ``sources`` and with the band they span, signal by signal.

    Parameters
    ----------
    obtained
        The trace under test: ``time_s`` [s] and one column per signal.
    sources
        Source name -> trace (any sampling, any subset of the signals; NaN where a source has no value).
    tolerances
        How far beyond the band the obtained value may lie, per signal (default: the regression
        defaults per kind, far below any physical difference between simulations).
    angle_signals
        Further signals compared by their wrapped difference, besides every angle
        (:func:`~sortie.analysis.regression.is_angle`).
    scenario
        Name put in the report.
    known_outside
        Signal -> its declared known exceedance: passes when outside by no more than its bound,
        fails when further out or within (stale); a signal no source has fails too.
    known_early_end
        The obtained trace may end up to ``by`` seconds before the last source ends (strict in the
        same way: a run that ends earlier, or covers every source, fails).

    Raises
    ------
    AnalysisError
        No sources, or a trace without an increasing ``time_s`` column.
    """
    if not sources:
        raise AnalysisError(f"{scenario or 'multi-source comparison'}: no sources to compare with")
    table = tolerances or ToleranceTable()
    wrap = frozenset(angle_signals)
    known = dict(known_outside or {})
    t_obt = time_base(obtained, "obtained")
    signals = list(dict.fromkeys(c for s in sources.values() for c in s.columns if c != TIME_COLUMN))
    missing = tuple(s for s in signals if s not in obtained.columns)
    span_note, short_s = None, 0.0
    ends = {name: float(time_base(s, f"source {name}")[-1]) for name, s in sources.items() if len(s)}
    late = {name: end for name, end in ends.items() if len(t_obt) and end > t_obt[-1] + _sample(sources[name])}
    if late:
        span_note = (f"the obtained trace ends at {t_obt[-1]:.3f} s, before "
                     + ", ".join(f"{name} ({end:.3f} s)" for name, end in late.items()))
        short_s = max(late.values()) - float(t_obt[-1])
    rows = []
    for signal in signals:
        if signal in missing:
            continue
        tol = table.for_signal(signal)
        band = signal_band(obtained, sources, signal, tol, signal in wrap)
        rows.append(replace(_band_row(band, tol), known=known.get(signal)))
    unmatched = tuple(signal for signal in known if signal not in signals)
    return MultiSourceReport(scenario=scenario, sources=tuple(sources), rows=tuple(rows), missing_signals=missing,
                             span_note=span_note, unmatched_known=unmatched, span_short_s=short_s,
                             span_known=known_early_end)


def _band_row(band: SignalBand, tol: Tolerance) -> BandResult:
    notes = ["angle compared with wrap-around"] if band.wrapped else []
    if not band.differences:
        return BandResult(band.signal, (), {}, None, math.nan, math.nan, math.nan, math.nan, None,
                          tol.abs, tol.rel, False, "no source covers the obtained span")
    per_source = {name: float(np.nanmax(np.abs(d))) for name, d in band.differences.items()}
    nearest = min(per_source, key=per_source.get)
    stacked = np.vstack(list(band.differences.values()))
    covered = ~np.all(np.isnan(stacked), axis=0)
    mean = np.full(len(band.time_s), np.nan)
    mean[covered] = np.nanmean(stacked[:, covered], axis=0)
    lower, upper = band.lower, band.upper
    allowed = np.where(np.isnan(band.allowed), 0.0, band.allowed)
    outside = np.maximum(0.0, np.maximum(lower - allowed, -(upper + allowed)))
    outside = np.where(covered, outside, 0.0)
    outside_band = np.where(covered, np.maximum(0.0, np.maximum(lower, -upper)), 0.0)
    nan_obtained = covered & np.isnan(band.obtained)
    if nan_obtained.any():
        notes.append(f"NaN in the obtained trace from {band.time_s[np.argmax(nan_obtained)]:.3f} s")
        outside = np.where(nan_obtained, np.inf, outside)
    leaving = outside > 0
    return BandResult(
        signal=band.signal, sources=tuple(band.differences), max_abs_difference=per_source,
        nearest_source=nearest, nearest_max_abs=per_source[nearest],
        mean_max_abs=float(np.nanmax(np.abs(mean))) if covered.any() else math.nan,
        band_width_max=float(np.nanmax(upper - lower)) if covered.any() else math.nan,
        outside_max=float(np.max(outside)) if len(outside) else 0.0,
        time_outside_s=float(band.time_s[np.argmax(leaving)]) if leaving.any() else None,
        abs_tol=tol.abs, rel_tol=tol.rel, within=not bool(leaving.any()), note="; ".join(notes),
        outside_band_max=float(np.nanmax(outside_band)) if len(outside_band) else 0.0,
    )


def _nan_reduce(function, arrays, length: int) -> np.ndarray:
    result = np.full(length, np.nan)
    for array in arrays:
        result = function(result, array)  # fmin/fmax ignore NaN where the other has a value
    return result


def _sample(trace: pd.DataFrame) -> float:
    t = trace[TIME_COLUMN].to_numpy(dtype=float)
    return float(np.median(np.diff(t))) * (1 + 1e-6) + 1e-9 if len(t) > 1 else 1e-9
