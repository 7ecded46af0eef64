"""Vacuum drop, release lead and miss distance (lab manual experiment 6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sortie.analysis.ballistics import (
    miss_distance,
    release_lead_m,
    release_time_s,
    vacuum_drop,
    vacuum_fall_time_s,
    vacuum_trajectory,
)
from sortie.errors import AnalysisError


def test_the_lab_manuals_worked_cases():
    # y0 = 5 m, v0 = 10 m/s, theta = 0, g = 9.81: the MATLAB code's t_flight = (-b - sqrt(b^2 - 4ac)) / 2a
    a, b, c = -9.81 / 2, 0.0, 5.0
    t_flight = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    drop = vacuum_drop(5.0, 10.0, 0.0, 9.81)
    assert drop.fall_time_s == pytest.approx(t_flight, rel=1e-15) and drop.fall_time_s == pytest.approx(1.009637, rel=1e-6)
    assert drop.range_m == pytest.approx(10.0 * t_flight, rel=1e-15)
    # case 2, v0 = 0: straight down
    still = vacuum_drop(5.0, 0.0, 0.0, 9.81)
    assert still.range_m == 0.0 and still.impact_angle_deg == pytest.approx(90.0)


@pytest.mark.parametrize("gamma_deg", [-20.0, 0.0, 15.0], ids=["dive", "level", "climb"])
def test_a_drop_lands_where_the_parabola_meets_the_ground(gamma_deg):
    height_m, speed_m_s, g = 1500.0, 120.0, 9.80665
    gamma = math.radians(gamma_deg)
    drop = vacuum_drop(height_m, speed_m_s, gamma, g)
    x, y = vacuum_trajectory(height_m, speed_m_s, gamma, g, np.array([0.0, drop.fall_time_s]))
    assert y[0] == height_m and abs(y[1]) < 1e-9 and x[1] == pytest.approx(drop.range_m, rel=1e-14)
    # energy: v^2 = V^2 + 2 g y0; the path is steeper than the release by the fall
    assert drop.impact_speed_m_s == pytest.approx(math.sqrt(speed_m_s**2 + 2 * g * height_m), rel=1e-12)
    assert drop.impact_angle_deg > -gamma_deg
    # a climbing release falls longer than a level one, a diving one shorter
    level = vacuum_fall_time_s(height_m, speed_m_s, 0.0, g)
    assert np.sign(drop.fall_time_s - level) == np.sign(gamma_deg)


def test_impossible_drops_are_refused():
    with pytest.raises(AnalysisError, match="height"):
        vacuum_fall_time_s(-1.0, 100.0, 0.0, 9.81)
    with pytest.raises(AnalysisError, match="g > 0"):
        vacuum_fall_time_s(100.0, 100.0, 0.0, 0.0)


def test_released_with_the_lead_the_store_meets_the_target():
    carrier_m_s, target_m_s, fall_s, travel_m, gap0_m = 100.0, 10.0, 18.0, 1700.0, 2500.0
    lead = release_lead_m(travel_m, fall_s, target_m_s)
    assert lead == pytest.approx(1700.0 - 180.0)
    t_release = release_time_s(gap0_m, carrier_m_s, target_m_s, lead)
    store_at_impact = carrier_m_s * t_release + travel_m
    target_at_impact = gap0_m + target_m_s * (t_release + fall_s)
    assert store_at_impact == pytest.approx(target_at_impact, abs=1e-9)
    # a target coming towards the carrier needs a longer lead; one that outruns it is never reached
    assert release_lead_m(travel_m, fall_s, -10.0) > release_lead_m(travel_m, fall_s, 0.0) == travel_m
    assert release_time_s(gap0_m, 100.0, 120.0, lead) == math.inf


def test_miss_distance_signs():
    miss = miss_distance(2003.0, -4.0, 2000.0)
    assert (miss.along_track_m, miss.cross_track_m, miss.distance_m) == (3.0, -4.0, 5.0)
    assert miss_distance(1990.0, 0.0, 2000.0).along_track_m == -10.0  # short
