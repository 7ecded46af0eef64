"""The bounds of a flight condition and how a number's bounds read in a message: one owner for
scenario files (through :mod:`sortie.schema`) and command options alike, light enough to import at
the command line's start-up."""

from __future__ import annotations

import os

# The one set of bounds of a flight condition, for scenario files (and so sweeps) and command options alike:
# Mach up to 10 (the bound `sortie trim` always had), altitude from below the lowest
# dry land (-1 412 ft, the Dead Sea) to 1e6 ft, above which JSBSim's standard atmosphere no longer
# changes (its density stays 3.6e-23 slug/ft^3, measured at 1e6, 1e7 and 1e8 ft).
MACH_RANGE = (0.0, 10.0)
ALTITUDE_FT_RANGE = (-2000.0, 1.0e6)
GAMMA_DEG_RANGE = (-90.0, 90.0)  # flight-path angle


def range_text(low: float | None, high: float | None, low_open: bool = False, high_open: bool = False) -> str:
    """`` in [low, high]``, `` > low``, `` <= high``... (empty without bounds): what a number must be."""
    if low is not None and high is not None:
        return f" in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    if low is not None:
        return f" {'>' if low_open else '>='} {low:g}"
    if high is not None:
        return f" {'<' if high_open else '<='} {high:g}"
    return ""


# Local worker processes: each holds its own JSBSim and its case's trace; beyond a few per CPU they
# only contend for the cores and memory (a mistyped --workers 2000 would fork 2000 interpreters).
WORKERS_PER_CPU = 4


def max_local_workers() -> int:
    """The most local worker processes a sweep or study starts: :data:`WORKERS_PER_CPU` per CPU."""
    return WORKERS_PER_CPU * (os.cpu_count() or 1)
