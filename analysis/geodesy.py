"""Positions on the WGS-84 ellipsoid (JSBSim's Earth) as north/east distances from an origin.

A point's north and east distances are those of the ground point under it, measured along the
ellipsoid from the origin (meridian arc and parallel at the mean latitude): what a map of the
area shows, independent of the point's height. Accurate to O(d^3 / R^2) over a distance d: well
under a millimetre over the few kilometres of a bomb run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

WGS84_A_M = 6378137.0  # equatorial radius [m] (JSBSim: 20925646.32546 ft)
WGS84_F = 1.0 / 298.257223563  # flattening [-]
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)  # first eccentricity squared [-]


def radii_of_curvature_m(lat_rad: float) -> tuple[float, float]:
    """Meridian and prime-vertical radii of curvature (M, N) at a geodetic latitude [m]."""
    w = math.sqrt(1.0 - WGS84_E2 * math.sin(lat_rad) ** 2)
    return WGS84_A_M * (1.0 - WGS84_E2) / w**3, WGS84_A_M / w


@dataclass(frozen=True)
class LocalFrame:
    """North/east/along-track distances from an origin on the ground, with a reference track.

    Parameters
    ----------
    lat0_rad, lon0_rad
        The origin's geodetic latitude and longitude [rad].
    track_rad
        Direction of the along-track axis, clockwise from north [rad]; the cross-track axis
        points to its right.
    """

    lat0_rad: float
    lon0_rad: float
    track_rad: float = 0.0

    def north_east_m(self, lat_rad: float, lon_rad: float) -> tuple[float, float]:
        """North and east distance [m] of the ground point at geodetic (lat, lon) [rad]."""
        lat_mid = 0.5 * (lat_rad + self.lat0_rad)
        m, n = radii_of_curvature_m(lat_mid)
        dlon = (lon_rad - self.lon0_rad + math.pi) % (2.0 * math.pi) - math.pi
        return (lat_rad - self.lat0_rad) * m, dlon * n * math.cos(lat_mid)

    def along_cross_m(self, north_m: float, east_m: float) -> tuple[float, float]:
        """Along-track and cross-track (right of the track) distances [m] of a north/east point."""
        c, s = math.cos(self.track_rad), math.sin(self.track_rad)
        return north_m * c + east_m * s, -north_m * s + east_m * c


def offset_position(lat_rad: float, lon_rad: float, h_m: float, north_m: float, east_m: float,
                    down_m: float) -> tuple[float, float, float]:
    """The geodetic position (lat [rad], lon [rad], height [m]) of a small NED offset [m] from a point."""
    m, n = radii_of_curvature_m(lat_rad)
    return (lat_rad + north_m / (m + h_m), lon_rad + east_m / ((n + h_m) * math.cos(lat_rad)), h_m - down_m)
