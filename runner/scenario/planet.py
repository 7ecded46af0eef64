"""The planet a scenario flies on, as data: JSBSim's defaults, a JSBSim planet file read, what is physical.

JSBSim 1.3's ``FGInertial`` holds the planet: the semimajor and semiminor axes of its ellipsoid
(``<semimajor_axis>`` / ``<equatorial_radius>``, ``<semiminor_axis>`` / ``<polar_radius>``), the
rotation rate about its polar axis (``<rotation_rate>``), the gravitational parameter (``<GM>``)
and the second zonal harmonic (``<J2>``), each read from a ``<planet>`` file
(``FGFDMExec::LoadPlanet``) when given there, else its constructor's Earth. No JSBSim here: the
runner writes or loads the file (:func:`sortie.runner.flight.fdm.load_planet`).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

# FGInertial's constructor (JSBSim 1.3): the WGS-84 ellipsoid, rotation rate, GM and J2
WGS84_SEMIMAJOR_FT = 20925646.32546
WGS84_SEMIMINOR_FT = 20855486.5951
EARTH_ROTATION_RAD_S = 7.292115e-5
EARTH_GM_FT3_S2 = 14.0764417572e15
EARTH_J2 = 1.08262982e-3

# A planet file's elements (JSBSim's FGInertial::Load): element -> (value's name, unit it is converted to)
PLANET_ELEMENTS = {
    "semimajor_axis": "semimajor_axis_ft", "equatorial_radius": "semimajor_axis_ft",
    "semiminor_axis": "semiminor_axis_ft", "polar_radius": "semiminor_axis_ft",
    "rotation_rate": "rotation_rate_rad_s", "GM": "gm_ft3_s2", "J2": "j2",
}
# JSBSim's own conversion factors (FGXMLElement's table) for the units these elements take
_UNITS = {
    "semimajor_axis_ft": {"FT": 1.0, "M": 3.2808399, "KM": 3280.8399, "CM": 0.032808399, "IN": 1.0 / 12.0},
    "semiminor_axis_ft": {"FT": 1.0, "M": 3.2808399, "KM": 3280.8399, "CM": 0.032808399, "IN": 1.0 / 12.0},
    "rotation_rate_rad_s": {"RAD/SEC": 1.0, "DEG/SEC": math.pi / 180.0},
    "gm_ft3_s2": {"FT3/SEC2": 1.0, "M3/SEC2": 35.3146667},
}


class PlanetFileError(ValueError):
    """A planet file that is not a JSBSim ``<planet>``; the message names the file, the element and the value."""


def read_planet_file(path: Path) -> dict[str, float]:
    """The values a JSBSim ``<planet>`` file gives, in sortie's units (``semimajor_axis_ft`` ...).

    Elements it leaves out keep JSBSim's defaults (not in the result); a semimajor axis without a
    semiminor one keeps JSBSim's default semiminor axis, as JSBSim does.

    Raises
    ------
    PlanetFileError
        Not XML, a root that is not ``<planet>``, a value that is not a number, or a unit JSBSim
        does not convert to the element's.
    """
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise PlanetFileError(f"{path}: not a readable XML file ({exc})") from None
    if root.tag != "planet":
        raise PlanetFileError(f"{path}: the root element is <{root.tag}>; expected <planet>")
    values: dict[str, float] = {}
    for element, name in PLANET_ELEMENTS.items():
        node = root.find(element)
        if node is None or name in values:  # JSBSim reads semimajor_axis before equatorial_radius
            continue
        text = (node.text or "").strip()
        try:
            value = float(text)
        except ValueError:
            raise PlanetFileError(f"{path}: <{element}> {text!r} is not a number") from None
        unit = node.get("unit")
        if unit is not None:
            factors = _UNITS.get(name, {})
            if unit not in factors:
                raise PlanetFileError(f"{path}: <{element} unit={unit!r}> is not a unit JSBSim converts it from; "
                                      f"expected one of {', '.join(repr(u) for u in factors) or 'none (no unit)'}")
            value *= factors[unit]
        values[name] = value
    return values


def planet_problem(semimajor_axis_ft: float, semiminor_axis_ft: float, gm_ft3_s2: float, j2: float,
                   rotation_rate_rad_s: float) -> tuple[str, str] | None:
    """What is not physical about a planet, as (the value's name, why and what was expected); None if it is.

    Positive finite axes with the semiminor no longer than the semimajor (an oblate ellipsoid or a
    sphere: JSBSim's geodesy), a positive GM, a J2 in [0, 1) (an oblate planet's), and a rotation
    slow enough that the equator stays bound: ``omega^2 a < GM / a^2``.
    """
    finite = {"semimajor_axis_ft": semimajor_axis_ft, "semiminor_axis_ft": semiminor_axis_ft,
              "gm_ft3_s2": gm_ft3_s2, "j2": j2, "rotation_rate_rad_s": rotation_rate_rad_s}
    for name, value in finite.items():
        if not math.isfinite(value):
            return name, f"{value!r} is not finite; expected a finite number"
    for name in ("semimajor_axis_ft", "semiminor_axis_ft", "gm_ft3_s2"):
        if finite[name] <= 0:
            return name, f"{finite[name]!r} is not positive; expected a number > 0"
    if semiminor_axis_ft > semimajor_axis_ft:
        return "semiminor_axis_ft", (f"{semiminor_axis_ft!r} is longer than the semimajor axis {semimajor_axis_ft!r}; "
                                     f"expected a semiminor axis <= the semimajor one (an oblate planet or a sphere)")
    if not 0.0 <= j2 < 1.0:
        return "j2", f"{j2!r} is not an oblate planet's; expected a number in [0, 1)"
    limit = math.sqrt(gm_ft3_s2 / semimajor_axis_ft**3)
    if abs(rotation_rate_rad_s) >= limit:
        return "rotation_rate_rad_s", (f"{rotation_rate_rad_s!r} rad/s spins the equator off the planet "
                                       f"(omega^2 a >= GM / a^2); expected |rate| < {limit:.6g} rad/s")
    return None
