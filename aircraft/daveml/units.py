"""DAVE-ML unit names (S-119's spelling) and how they convert, for the boundaries of a model.

Inside a model every variable keeps the unit its file gives it (the calculations assume it);
where a variable meets JSBSim or another model, its value is converted by these factors.
"""

from __future__ import annotations

from types import MappingProxyType

from sortie.errors import DaveMLError
from sortie.units import DEG, FT, IN, KT, LBF, SLUG

# unit -> (dimension, value of one unit in SI (or in the dimension's base))
UNITS = MappingProxyType({
    "nd": ("1", 1.0), "frac": ("1", 1.0), "pct": ("1", 0.01),
    "deg": ("angle", DEG), "rad": ("angle", 1.0),
    "deg_s": ("angle/s", DEG), "rad_s": ("angle/s", 1.0),
    "_deg": ("1/angle", 1.0 / DEG), "_rad": ("1/angle", 1.0),
    "ft": ("length", FT), "m": ("length", 1.0), "in": ("length", IN), "nmi": ("length", 1852.0),
    "ft2": ("area", FT**2), "m2": ("area", 1.0),
    "ft_s": ("speed", FT), "m_s": ("speed", 1.0), "nmi_h": ("speed", KT), "kt": ("speed", KT),
    "s": ("time", 1.0), "sec": ("time", 1.0),
    "lbf": ("force", LBF), "N": ("force", 1.0),
    "ftlbf": ("moment", LBF * FT), "Nm": ("moment", 1.0),
    "slug": ("mass", SLUG), "kg": ("mass", 1.0),
    "slugft2": ("inertia", SLUG * FT**2), "kgm2": ("inertia", 1.0),
})


def conversion_factor(from_unit: str, to_unit: str, *, where: str) -> float:
    """Multiply a value in ``from_unit`` by this to have it in ``to_unit``.

    Raises
    ------
    DaveMLError
        A unit is not known, or the two are of different dimensions.
    """
    if from_unit == to_unit:
        return 1.0
    for unit in (from_unit, to_unit):
        if unit not in UNITS:
            raise DaveMLError(f"{where}: unit {unit!r} is not known; known units: {', '.join(UNITS)}")
    (from_dimension, from_si), (to_dimension, to_si) = UNITS[from_unit], UNITS[to_unit]
    if from_dimension != to_dimension:
        raise DaveMLError(f"{where}: cannot convert {from_unit!r} ({from_dimension}) to {to_unit!r} ({to_dimension})")
    return from_si / to_si
