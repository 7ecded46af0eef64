"""Units: each constant is one unit's value in SI units.

Multiply to convert into SI, divide to convert out of it: ``h_m = h_ft * FT``,
``h_ft = h_m / FT``, ``vt_fps = speed_kts * KT / FT``, ``alpha_rad = alpha_deg * DEG``.
The definitions are exact (international foot and pound, standard gravity).
"""

from __future__ import annotations

import math
from types import MappingProxyType

FT = 0.3048  # foot [m]
IN = 0.0254  # inch [m]
KT = 1852.0 / 3600.0  # knot, one nautical mile (1852 m) per hour [m/s]
LB = 0.45359237  # pound (mass) [kg]
G0 = 9.80665  # standard gravity [m/s^2]
LBF = LB * G0  # pound-force [N]
SLUG = LBF / FT  # slug, the mass that 1 lbf accelerates at 1 ft/s^2 [kg]
DEG = math.pi / 180.0  # degree [rad]

# Length units as JSBSim's XML ``unit`` attributes (and the aircraft tables) spell them [m].
XML_LENGTH_UNITS = MappingProxyType({"M": 1.0, "FT": FT, "IN": IN})
