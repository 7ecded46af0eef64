"""Fewer points to draw, every peak kept: a long history reduced to its envelope.

A line of a million samples draws no better than one of a few thousand on a panel a few hundred
pixels wide, but it costs memory and time. :func:`envelope_indices` keeps, in each of a few
thousand equal bins of samples, the sample of the lowest and of the highest value (and the first
NaN, so a gap stays a gap), with the first and last samples: the line drawn through them, in time
order, touches every extreme the full line touches.

:func:`reduce_chunks` does the same for a whole trace read chunk by chunk: the rows it keeps are
those that keep every column's envelope, so a long run is plotted from a few thousand rows a
signal without ever being in memory whole.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

MAX_POINTS = 4000  # drawn per line at most (about 2 bins a pixel on the widest panel)


def envelope_indices(*signals: np.ndarray, max_points: int = MAX_POINTS) -> np.ndarray:
    """Sorted indices of the samples to draw so that each signal keeps every bin's extremes.

    Parameters
    ----------
    signals
        One or more 1-D arrays of the same length (for an x-y line, both coordinates).
    max_points
        About the most indices returned per signal; a signal at most this long is kept whole.

    Returns
    -------
    numpy.ndarray
        Indices into the signals, increasing, the first and the last sample included.
    """
    n = signals[0].size
    if n <= max_points:
        return np.arange(n)
    bins = max(1, max_points // 3)  # up to three samples a bin: its minimum, maximum and first NaN
    size = -(-n // bins)
    offsets = np.arange(bins) * size
    kept = [np.array([0, n - 1])]
    for values in signals:
        values = np.asarray(values, dtype=np.float64)
        padded = np.pad(values, (0, bins * size - n), mode="edge").reshape(bins, size)
        missing = np.isnan(padded)
        kept.append(offsets + np.argmin(np.where(missing, np.inf, padded), axis=1))
        kept.append(offsets + np.argmax(np.where(missing, -np.inf, padded), axis=1))
        has_gap = missing.any(axis=1)
        kept.append((offsets + np.argmax(missing, axis=1))[has_gap])
    return np.unique(np.minimum(np.concatenate(kept), n - 1))


class ColumnTable(dict):
    """Columns by name (name -> values), looked up as a DataFrame's are: ``table.columns``, ``table[name]``."""

    @property
    def columns(self) -> list[str]:
        return list(self)


def reduce_chunks(chunks: Iterable[dict[str, np.ndarray]], total_rows: int,
                  max_points: int = MAX_POINTS) -> ColumnTable:
    """The rows of a trace, read chunk by chunk, that keep the envelope of every column.

    Each chunk keeps its share of ``max_points`` (by its rows) of every column's envelope
    (:func:`envelope_indices`); the rows kept are the union over the columns, so every column's
    extremes in every bin are kept with the other columns' values at the same instants.

    Parameters
    ----------
    chunks
        Consecutive row blocks of one trace, each column name -> values (the same names in each).
    total_rows
        Rows of the whole trace (shares the points out among the chunks).
    max_points
        About the most rows kept per column.
    """
    pieces: list[dict[str, np.ndarray]] = []
    for chunk in chunks:
        rows = len(next(iter(chunk.values()), ()))
        share = max(3, math.ceil(max_points * rows / max(total_rows, 1)))
        kept = envelope_indices(*chunk.values(), max_points=share) if rows else np.arange(0)
        pieces.append({name: np.asarray(values)[kept] for name, values in chunk.items()})
    names = list(pieces[0]) if pieces else []
    return ColumnTable({name: np.concatenate([piece[name] for piece in pieces]) for name in names})
