"""The trace contract: the time column, and signals looked up by quantity and unit.

A trace is a table (a pandas DataFrame) with the time column :data:`TIME_COLUMN` [s] and one
column per signal named by its JSBSim property verbatim. A property's suffix is its unit
(``aero/alpha-deg``, ``velocities/q-rad_sec``, ``position/h-sl-ft``; see :data:`UNIT_SUFFIXES`),
so a quantity is found in whichever unit the trace holds it and converted to the unit asked for::

    alpha_rad = signal_values(trace, "alpha", "rad")  # aero/alpha-rad, else aero/alpha-deg * DEG
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

from sortie.errors import AnalysisError
from sortie.units import DEG, FT, KT, LBF, SLUG

if TYPE_CHECKING:
    import numpy as np
    import pandas as pd

TIME_COLUMN = "time_s"

# JSBSim's unit suffixes: suffix -> (dimension, the unit's value in SI units)
UNIT_SUFFIXES = MappingProxyType({
    "rad": ("angle", 1.0),
    "deg": ("angle", DEG),
    "rad_sec": ("angular rate", 1.0),
    "deg_sec": ("angular rate", DEG),
    "mt": ("length", 1.0),
    "ft": ("length", FT),
    "fps": ("speed", FT),
    "kts": ("speed", KT),
    "norm": ("normalised value", 1.0),
    "lbs": ("force", LBF),
    "slugs_ft3": ("density", SLUG / FT**3),
})
# The unit symbol of each suffix, as a trace file's column metadata states it ("1": a pure number)
UNIT_SYMBOLS = MappingProxyType({
    "rad": "rad", "deg": "deg", "rad_sec": "rad/s", "deg_sec": "deg/s", "mt": "m", "ft": "ft", "fps": "ft/s",
    "kts": "kt", "norm": "1", "lbs": "lbf", "slugs_ft3": "slug/ft^3",
})
# Quantities by name: (dimension, the property stems that can supply it, preferred first). A
# pure number's property has no unit suffix; ask for it with ``unit=None``.
QUANTITIES = MappingProxyType({
    "alpha": ("angle", ("aero/alpha",)),
    "beta": ("angle", ("aero/beta",)),
    "phi": ("angle", ("attitude/phi",)),
    "theta": ("angle", ("attitude/theta",)),
    "psi": ("angle", ("attitude/psi",)),
    "gamma": ("angle", ("flight-path/gamma",)),
    "p": ("angular rate", ("velocities/p",)),
    "q": ("angular rate", ("velocities/q",)),
    "r": ("angular rate", ("velocities/r",)),
    "elevator": ("angle", ("fcs/elevator-pos",)),
    "aileron": ("angle", ("fcs/aileron-pos", "fcs/left-aileron-pos")),
    "rudder": ("angle", ("fcs/rudder-pos",)),
    "throttle": ("normalised value", ("fcs/throttle-cmd",)),
    "airspeed": ("speed", ("velocities/vt", "velocities/u")),  # body-axis u where vt is not logged
    "altitude": ("length", ("position/h-sl",)),
    "mach": ("pure number", ("velocities/mach",)),
})


@dataclass(frozen=True)
class Signal:
    """Where a trace holds a quantity: the column, and the factor that converts it to the unit asked for."""

    column: str
    factor: float


def signal_columns(quantity: str, unit: str | None) -> tuple[str, ...]:
    """The columns that can supply ``quantity`` in ``unit``, preferred first.

    Parameters
    ----------
    quantity
        A name of :data:`QUANTITIES` (``"alpha"``), or a JSBSim property stem without its unit
        suffix (``"velocities/vg"``).
    unit
        A suffix of :data:`UNIT_SUFFIXES` (``"rad"``, ``"fps"``); None for a property without one.

    Returns
    -------
    tuple of str
        For each stem, the property in ``unit`` first, then in the other units of its dimension.

    Raises
    ------
    AnalysisError
        Unknown quantity or unit, or a unit of another dimension than the quantity's.
    """
    if quantity in QUANTITIES:
        dimension, stems = QUANTITIES[quantity]
    elif "/" in quantity:
        dimension, stems = None, (quantity,)
    else:
        raise AnalysisError(f"unknown quantity {quantity!r}: expected one of {', '.join(QUANTITIES)}, "
                            f"or a JSBSim property stem such as 'velocities/vg'")
    if unit is None:
        if dimension not in (None, "pure number"):
            raise AnalysisError(f"{quantity} is {_article(dimension)} {dimension}: ask for it in "
                                f"{_units_of(dimension)}")
        return stems
    if unit not in UNIT_SUFFIXES:
        raise AnalysisError(f"unknown unit {unit!r} for {quantity}: expected one of {', '.join(UNIT_SUFFIXES)} "
                            f"(JSBSim's property suffixes), or None for a property without one")
    unit_dimension = UNIT_SUFFIXES[unit][0]
    if dimension is not None and unit_dimension != dimension:
        wanted = "with unit=None" if dimension == "pure number" else f"in {_units_of(dimension)}"
        raise AnalysisError(f"{quantity} is {_article(dimension)} {dimension}, not {_article(unit_dimension)} "
                            f"{unit_dimension} ({unit!r}): ask for it {wanted}")
    suffixes = (unit, *(s for s, (d, _) in UNIT_SUFFIXES.items() if d == unit_dimension and s != unit))
    return tuple(f"{stem}-{suffix}" for stem in stems for suffix in suffixes)


def find_signal(columns: Iterable[str], quantity: str, unit: str | None) -> Signal | None:
    """The first of :func:`signal_columns` that ``columns`` holds, with its conversion; None if none.

    The factor is 1.0 exactly when the column is already in ``unit``.
    """
    present = set(columns)
    for column in signal_columns(quantity, unit):
        if column in present:
            if unit is None:
                return Signal(column, 1.0)
            return Signal(column, UNIT_SUFFIXES[column.rsplit("-", 1)[1]][1] / UNIT_SUFFIXES[unit][1])
    return None


def signal_values(trace: pd.DataFrame, quantity: str, unit: str | None, required: bool = True) -> np.ndarray | None:
    """A quantity's values from a trace [float64], converted to ``unit``.

    Parameters
    ----------
    trace
        Columns named by JSBSim property.
    quantity, unit
        As for :func:`signal_columns`.
    required
        Raise when the trace lacks the quantity (else return None).

    Raises
    ------
    AnalysisError
        The trace lacks the quantity and it is required, or as :func:`signal_columns`.
    """
    found = find_signal(trace.columns, quantity, unit)
    if found is None:
        if required:
            raise AnalysisError(f"trace lacks the {quantity} signal ({' or '.join(signal_columns(quantity, unit))})")
        return None
    return trace[found.column].to_numpy(dtype=float) * found.factor


def column_metadata(column: str) -> dict[str, str]:
    """A trace column's ``unit`` (a symbol of :data:`UNIT_SYMBOLS`, ``"1"`` for a pure number,
    ``"unknown"`` for a suffix outside the vocabulary) and ``description``, as trace files carry them."""
    if column == TIME_COLUMN:
        return {"unit": "s", "description": "simulation time"}
    leaf = column.rsplit("/", 1)[-1]
    if "-" not in leaf:  # velocities/mach, aero/coefficient/CL, gear/unit/WOW
        return {"unit": "1", "description": f"JSBSim property {column} (a pure number)"}
    suffix = leaf.rsplit("-", 1)[1]
    if suffix not in UNIT_SUFFIXES:
        return {"unit": "unknown", "description": f"JSBSim property {column} (unit suffix {suffix!r} not known to sortie)"}
    return {"unit": UNIT_SYMBOLS[suffix], "description": f"JSBSim property {column} ({UNIT_SUFFIXES[suffix][0]})"}


def _units_of(dimension: str) -> str:
    return " or ".join(repr(s) for s, (d, _) in UNIT_SUFFIXES.items() if d == dimension)


def _article(word: str) -> str:
    return "an" if word[0] in "aeiou" else "a"
