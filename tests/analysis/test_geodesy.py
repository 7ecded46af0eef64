"""North/east distances on the WGS-84 ellipsoid from an origin, and small offsets from a point."""

from __future__ import annotations

import math

import pytest

from sortie.analysis.geodesy import LocalFrame, offset_position, radii_of_curvature_m


def test_local_frame_distances_on_the_ellipsoid():
    meridian_m, normal_m = radii_of_curvature_m(0.0)
    assert meridian_m == pytest.approx(6335439.327, abs=1e-3) and normal_m == 6378137.0  # WGS-84 at the equator
    frame = LocalFrame(0.0, 0.0)
    one_minute = math.radians(1.0 / 60.0)
    north, east = frame.north_east_m(one_minute, 0.0)
    assert north == pytest.approx(1842.90, abs=0.01) and east == 0.0  # a nautical mile is about one minute
    north, east = frame.north_east_m(0.0, -one_minute)
    assert north == 0.0 and east == pytest.approx(-1855.32, abs=0.01)  # west is negative
    # across the antimeridian the short way
    assert LocalFrame(0.0, math.pi).north_east_m(0.0, -math.pi + one_minute)[1] == pytest.approx(1855.32, abs=0.01)


def test_along_and_cross_track():
    frame = LocalFrame(0.0, 0.0, math.radians(90.0))  # flying east
    along, cross = frame.along_cross_m(100.0, 1000.0)  # 1 km east, 100 m north
    assert along == pytest.approx(1000.0) and cross == pytest.approx(-100.0)  # north is left of an eastbound track


@pytest.mark.parametrize("lat_deg", [0.0, 45.0, -60.0])
def test_an_offset_position_is_found_again_by_the_frame(lat_deg):
    lat, lon = math.radians(lat_deg), math.radians(10.0)
    lat1, lon1, h1 = offset_position(lat, lon, 0.0, 3.0, -4.0, 1.0)
    north, east = LocalFrame(lat, lon).north_east_m(lat1, lon1)
    # the frame takes the radii at the mean latitude, the offset at the start: O(d^2 / R) = 1e-6 m apart
    assert (north, east, h1) == pytest.approx((3.0, -4.0, -1.0), abs=1e-5)
    # at height the same offset is a smaller angle: its ground point is nearer (radius R + h)
    lat2, _, _ = offset_position(lat, lon, 1524.0, 3.0, 0.0, 0.0)
    meridian_m, _ = radii_of_curvature_m(lat)
    assert LocalFrame(lat, lon).north_east_m(lat2, lon)[0] == pytest.approx(3.0 * meridian_m / (meridian_m + 1524.0),
                                                                            abs=1e-6)
