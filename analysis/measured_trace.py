"""Measured histories onto the fixed time step the fits need: uneven sampling and gaps.

A flight-test or another tool's history is often not on sortie's fixed step: its clock jitters,
its time stamps are printed with few digits (JSBSim's CSV output), samples drop out, or a
sensor reports NaN for a while. The output-error fit (:mod:`sortie.analysis.identification`)
and the spectra (:mod:`sortie.analysis.frequency_response`) need every signal at every step, so
:func:`regularise_trace`

- puts the history on the grid of its mean step (gaps left out) by linear interpolation when every step is
  within :data:`JITTER_FRACTION` of it (jitter, rounded time stamps);
- treats a step of 1.5 steps or more as missing samples, and bridges those and NaN runs
  by linear interpolation when they last at most ``max_gap_s``;
- drops leading and trailing rows where a signal is NaN;

and refuses, naming the column and the time, what it cannot do without inventing data: steps
shorter than half the step (mixed rates), and gaps longer than ``max_gap_s``. What it did is
in :attr:`RegularTrace.notes`. Bridged samples count as measurements in the fit; a few per cent
of them move the fit's error bars by about as much (they are smoother than the noise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from sortie.analysis.regression import time_base
from sortie.errors import AnalysisError
from sortie.trace import TIME_COLUMN

JITTER_FRACTION = 0.5  # steps within this fraction of the mean step are jitter, not missing samples
UNIFORM_RTOL = 1e-6  # steps within this relative spread already are a fixed step
DEFAULT_MAX_GAP_S = 0.5  # the longest gap bridged by interpolation [s]


@dataclass(frozen=True)
class RegularTrace:
    """A history on a fixed time step, and what was done to put it there."""

    trace: pd.DataFrame
    dt_s: float
    resampled: bool  # put on the fixed grid by interpolation (jitter or missing samples)
    bridged: dict[str, int]  # column -> samples bridged by interpolation (gaps, NaN)
    notes: tuple[str, ...]


def regularise_trace(trace: pd.DataFrame, max_gap_s: float = DEFAULT_MAX_GAP_S, label: str = "measured") -> RegularTrace:
    """``trace`` on the fixed step of its mean sample interval (gaps left out), gaps up to ``max_gap_s`` bridged.

    Parameters
    ----------
    trace
        :data:`~sortie.trace.TIME_COLUMN` [s], strictly increasing, and signals (NaN where missing).
    max_gap_s
        The longest run of missing samples (NaN, or a step of 1.5 steps or more) bridged by
        linear interpolation [s].
    label
        Names the trace in messages (its file).

    Raises
    ------
    AnalysisError
        Too few samples, a time column with NaN or not increasing, steps shorter than half the
        step (mixed rates), a gap longer than ``max_gap_s``, or a column with no finite value.
    """
    if TIME_COLUMN in trace.columns and trace[TIME_COLUMN].isna().any():
        row = int(np.flatnonzero(trace[TIME_COLUMN].isna().to_numpy())[0])
        raise AnalysisError(f"{label}: {TIME_COLUMN!r} is NaN at row {row}; expected a time at every sample")
    time_s = time_base(trace, label)
    if len(time_s) < 3:
        raise AnalysisError(f"{label}: {len(time_s)} samples; expected a sampled history (many samples)")
    steps = np.diff(time_s)
    # the mean of the steps that are not gaps: a clock printed coarsely steps unevenly about it
    median = float(np.median(steps))
    dt = float(np.mean(steps[steps < (1 + JITTER_FRACTION) * median]))
    short = np.flatnonzero(steps < (1 - JITTER_FRACTION) * dt)
    if len(short):
        i = int(short[0])
        raise AnalysisError(f"{label}: samples {steps[i]:.6g} s apart at {time_s[i]:.6g} s against a mean step of "
                            f"{dt:.6g} s: mixed sample rates; expected one rate (resample the history first)")
    notes = []
    uniform = bool(np.allclose(steps, dt, rtol=UNIFORM_RTOL, atol=1e-9))
    signals = [c for c in trace.columns if c != TIME_COLUMN]
    if uniform:
        grid, values = time_s, {c: trace[c].to_numpy(dtype=float) for c in signals}
    else:
        missing = int(np.sum(np.round(steps[steps >= (1 + JITTER_FRACTION) * dt] / dt) - 1))
        jitter = float(np.max(np.abs(steps[steps < (1 + JITTER_FRACTION) * dt] - dt)))
        grid = time_s[0] + dt * np.arange(int(round((time_s[-1] - time_s[0]) / dt)) + 1)
        values = {c: _onto_grid(time_s, trace[c].to_numpy(dtype=float), grid, dt) for c in signals}
        notes.append(f"resampled onto a fixed step of {dt:.6g} s by linear interpolation (steps jitter by up to "
                     f"{jitter:.3g} s" + (f"; {missing} samples missing" if missing else "") + ")")
    table = pd.DataFrame({TIME_COLUMN: grid, **values})
    table = _trim_ends(table, signals, label, notes)
    bridged = {}
    limit = int(np.floor(max_gap_s / dt + 1e-9))
    for column in signals:
        v = table[column].to_numpy(dtype=float, copy=True)
        bad = np.isnan(v)
        if not bad.any():
            continue
        for start, end in _runs(bad):
            if end - start > limit:
                t = table[TIME_COLUMN].to_numpy()
                raise AnalysisError(f"{label}: column {column!r} has no value from {t[start]:.6g} to {t[end - 1]:.6g} s "
                                    f"({end - start} samples, {(end - start) * dt:.3g} s), longer than the "
                                    f"{max_gap_s:g} s bridged by interpolation; expected shorter gaps "
                                    f"(cut the record, or allow longer gaps)")
        good = ~bad
        v[bad] = np.interp(np.flatnonzero(bad), np.flatnonzero(good), v[good])
        table[column] = v
        bridged[column] = int(bad.sum())
    if bridged:
        listed = ", ".join(f"{c} {n}" for c, n in bridged.items())
        notes.append(f"gaps bridged by linear interpolation (samples per column): {listed}")
    return RegularTrace(table, dt, not uniform, bridged, tuple(notes))


def _onto_grid(time_s: np.ndarray, values: np.ndarray, grid: np.ndarray, dt: float) -> np.ndarray:
    """Linear interpolation onto ``grid``; NaN where a neighbour is NaN or inside a missing-samples gap."""
    good = np.isfinite(values)
    out = np.interp(grid, time_s[good], values[good]) if good.any() else np.full(len(grid), np.nan)
    # a grid point is measured where both samples around it are, and they are one step apart
    right = np.clip(np.searchsorted(time_s, grid, side="left"), 1, len(time_s) - 1)
    left = right - 1
    exact = np.isclose(time_s[right], grid, rtol=0, atol=1e-9 * max(1.0, abs(grid[-1])))
    spanned = (time_s[right] - time_s[left]) < (1 + JITTER_FRACTION) * dt
    measured = exact & good[right] | spanned & good[left] & good[right]
    out[~measured] = np.nan
    return out


def _trim_ends(table: pd.DataFrame, signals: list[str], label: str, notes: list[str]) -> pd.DataFrame:
    finite = np.isfinite(table[signals].to_numpy(dtype=float))
    for column, ok in zip(signals, finite.T):
        if not ok.any():
            raise AnalysisError(f"{label}: column {column!r} has no finite value; expected numbers")
    first = max(int(np.argmax(ok)) for ok in finite.T)
    last = min(len(ok) - 1 - int(np.argmax(ok[::-1])) for ok in finite.T)
    if last <= first:
        raise AnalysisError(f"{label}: no span where every column has values; expected overlapping signals")
    if first > 0 or last < len(table) - 1:
        t = table[TIME_COLUMN].to_numpy()
        notes.append(f"cut to {t[first]:.6g}-{t[last]:.6g} s, where every column has values")
    return table.iloc[first:last + 1].reset_index(drop=True)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, end) index pairs of the runs of True in ``mask``, end exclusive."""
    edges = np.diff(np.r_[0, mask.astype(int), 0])
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))
