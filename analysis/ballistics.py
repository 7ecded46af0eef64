"""A store dropped in vacuum over flat ground (the lab manual's experiment 6), and release for a hit.

From a release at height y0 with speed V at flight-path angle theta (positive up), with constant
gravity g and no air:

    y(t) = y0 + V sin(theta) t - g t^2 / 2,    x(t) = V cos(theta) t.

For a target moving along the track at constant speed V_T, a store that falls for T_f and travels
X_f forward hits it when released with the target X_f - V_T T_f ahead (the release lead).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from sortie.errors import AnalysisError


@dataclass(frozen=True)
class VacuumDrop:
    """Where and how a store released in vacuum meets the ground."""

    fall_time_s: float
    range_m: float  # horizontal distance from the release point
    impact_speed_m_s: float
    impact_angle_deg: float  # below the horizon, > 0

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Miss:
    """Where a store lands relative to its target."""

    along_track_m: float  # > 0: beyond the target (long), < 0: short of it
    cross_track_m: float  # > 0: right of the track
    distance_m: float  # total

    def to_dict(self) -> dict:
        return asdict(self)


def vacuum_fall_time_s(height_m: float, speed_m_s: float, gamma_rad: float, g_m_s2: float) -> float:
    """Time [s] until y(t) = 0: the positive root of y0 + V sin(theta) t - g t^2 / 2.

    Raises
    ------
    AnalysisError
        ``height_m`` < 0 or ``g_m_s2`` <= 0.
    """
    if not height_m >= 0.0 or not g_m_s2 > 0.0:
        raise AnalysisError(f"need height >= 0 and g > 0, not height {height_m} m, g {g_m_s2} m/s^2")
    climb = speed_m_s * math.sin(gamma_rad)
    return (climb + math.sqrt(climb * climb + 2.0 * g_m_s2 * height_m)) / g_m_s2


def vacuum_drop(height_m: float, speed_m_s: float, gamma_rad: float, g_m_s2: float) -> VacuumDrop:
    """Fall time, range, impact speed and angle of a vacuum drop (see the module's formulas)."""
    fall_s = vacuum_fall_time_s(height_m, speed_m_s, gamma_rad, g_m_s2)
    horizontal = speed_m_s * math.cos(gamma_rad)
    vertical = speed_m_s * math.sin(gamma_rad) - g_m_s2 * fall_s
    return VacuumDrop(fall_time_s=fall_s, range_m=horizontal * fall_s, impact_speed_m_s=math.hypot(horizontal, vertical),
                      impact_angle_deg=math.degrees(math.atan2(-vertical, horizontal)))


def vacuum_trajectory(height_m: float, speed_m_s: float, gamma_rad: float, g_m_s2: float,
                      time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Range x(t) and height y(t) [m] at the times [s] since release."""
    t = np.asarray(time_s, dtype=float)
    return (speed_m_s * math.cos(gamma_rad) * t,
            height_m + speed_m_s * math.sin(gamma_rad) * t - 0.5 * g_m_s2 * t * t)


def release_lead_m(forward_travel_m: float, fall_time_s: float, target_speed_m_s: float) -> float:
    """How far ahead of the carrier the target must be at release [m]: X_f - V_T T_f.

    Parameters
    ----------
    forward_travel_m
        The store's travel along the track from release to impact, X_f [m].
    fall_time_s
        Its fall time T_f [s].
    target_speed_m_s
        The target's speed along the track, V_T [m/s] (< 0: towards the carrier).
    """
    return forward_travel_m - target_speed_m_s * fall_time_s


def release_time_s(gap_m: float, carrier_speed_m_s: float, target_speed_m_s: float, lead_m: float) -> float:
    """When the gap between a carrier and its target, closing at constant speeds, equals the lead [s].

    ``gap_m`` is the target's distance ahead of the carrier at time 0 [m]; the result is negative
    when the gap was already below the lead, infinite when the carrier does not close on the target.
    """
    closing = carrier_speed_m_s - target_speed_m_s
    return (gap_m - lead_m) / closing if closing > 0.0 else math.inf


def miss_distance(impact_along_m: float, impact_cross_m: float, target_along_m: float) -> Miss:
    """The miss of an impact at (along, cross) track [m] against a target on the track at ``target_along_m``."""
    along = impact_along_m - target_along_m
    return Miss(along_track_m=along, cross_track_m=impact_cross_m, distance_m=math.hypot(along, impact_cross_m))
