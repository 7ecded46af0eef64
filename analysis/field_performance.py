"""Take-off and landing distances (lab manual, experiment 7): measured from a trace, estimated
from the manual's formulas, and their scaling with weight and air density.

Measuring
    :func:`measure_takeoff` finds brake release, lift-off and the obstacle heights (35 ft, 50 ft)
    in a trace; :func:`measure_landing` finds the last descent through the obstacle height, the
    touchdown and the stop. Both read JSBSim property columns (names are keyword parameters, so a
    flight-test CSV with other names works too) and never import JSBSim.

Estimating
    The manual's closed forms, in SI units::

        V_stall = sqrt(2 W / (rho S C_Lmax))
        S_LO    = 1.44 W^2 / (g rho S C_Lmax [T - D - mu_r (W - L)])       V_LO = 1.2 V_stall
        S_L     = 1.69 W^2 / (g rho S C_Lmax [T_R + D + mu_r (W - L)])     V_T  = 1.3 V_stall

    with T, D and L taken at 0.7 V_LO (0.7 V_T): :func:`average_speed_mps` gives that point so the
    caller evaluates its forces where the formula wants them. Both are ``V^2 W / (2 g F)``: the
    distance to reach (or lose) V under a constant force F.

Scaling
    :func:`fit_power_law` fits y = c x^p on log-log axes; :func:`plot_scaling` draws a sweep
    against the manual's trend (S_LO ∝ W^2; S_LO ∝ 1/rho^2 when the net force ∝ rho).

Event conventions (see the functions for details)
    * A wheel is on the ground when its WOW flag is > 0.5. JSBSim clips a wheel's ``AGL-ft`` at 0
      while it is on the ground, so a contact instant (lift-off, touchdown) is found by extending
      the airborne side's height line (two airborne samples) down to zero, within the sample
      interval of the WOW change. All other crossings interpolate linearly between samples.
    * Distances are differences of the distance column: the path must run away from the point the
      distance is measured from (the column is a magnitude); a decrease of more than
      ``DISTANCE_DECREASE_TOL_M`` between the events raises :class:`AnalysisError`.
    * ``to_dict()`` gives JSON-safe dictionaries: height keys as strings, NaN as None.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from sortie.analysis.figures import new_figure, save_figure
from sortie.errors import AnalysisError
from sortie.io import jsonable
from sortie.trace import TIME_COLUMN
from sortie.units import FT, G0, KT

AVERAGE_SPEED_FRACTION = 0.7  # the manual evaluates T, D, L at 0.7 V_LO (0.7 V_T)
LIFTOFF_SPEED_FACTOR = 1.2  # V_LO = 1.2 V_stall
TOUCHDOWN_SPEED_FACTOR = 1.3  # V_T = 1.3 V_stall
WOW_THRESHOLD = 0.5
DISTANCE_DECREASE_TOL_M = 0.5  # ground-roll jitter allowed before the distance column is rejected

WOW_COLUMNS = ("gear/unit/WOW", "gear/unit[1]/WOW", "gear/unit[2]/WOW")  # nose, left main, right main
AGL_COLUMNS = ("gear/unit/AGL-ft", "gear/unit[1]/AGL-ft", "gear/unit[2]/AGL-ft")
DISTANCE_COLUMN = "position/distance-from-start-mag-mt"
AIRSPEED_COLUMN = "velocities/vt-fps"
GROUND_SPEED_COLUMN = "velocities/vg-fps"
MAIN_GEAR_UNITS = (1, 2)  # indices into the wheel columns


# ---------------------------------------------------------------------------------------------
# results




@dataclass(frozen=True)
class TakeoffPerformance:
    """A take-off measured from a trace. Distances from the brake-release position, times since
    brake release; heights are keys in feet, distances in metres."""

    brake_release_s: float  # trace time of brake release [s]
    ground_roll_m: float  # S_LO: brake release to lift-off, along the ground [m]
    liftoff_speed_mps: float  # V_LO, true airspeed at lift-off [m/s]
    liftoff_time_s: float  # lift-off, since brake release [s]
    distance_to_clear_m: dict[float, float]  # obstacle height [ft] -> distance to clear it [m] (NaN: not cleared)
    time_to_clear_s: dict[float, float]  # obstacle height [ft] -> time since brake release [s] (NaN: not cleared)
    heights_not_cleared_ft: tuple[float, ...]  # obstacle heights the trace never clears after lift-off
    bounce_count: int  # lift-offs followed by another ground contact before the final lift-off

    def air_distance_m(self, height_ft: float) -> float:
        """Lift-off to clearing ``height_ft`` [m] (NaN if not cleared)."""
        return self.distance_to_clear_m[float(height_ft)] - self.ground_roll_m

    def to_dict(self) -> dict:
        return jsonable(asdict(self))


@dataclass(frozen=True)
class LandingPerformance:
    """A landing measured from a trace. Times are trace times [s]; distances along the ground [m].

    When the trace ends before the ground speed falls below the stop speed, ``stopped`` is False and
    ``ground_roll_m``, ``total_distance_m`` and ``stop_time_s`` are NaN; the roll so far is in
    ``roll_distance_at_trace_end_m`` (a lower bound of the ground roll).
    """

    obstacle_height_ft: float
    stop_speed_kts: float
    obstacle_time_s: float  # last descent of the lowest wheel through the obstacle height [s]
    touchdown_time_s: float  # first main-wheel contact after that [s]
    stop_time_s: float  # ground speed falls below the stop speed [s] (NaN: not in the trace)
    touchdown_speed_mps: float  # V_T, true airspeed at touchdown [m/s]
    touchdown_ground_speed_mps: float  # ground speed at touchdown [m/s]
    air_distance_m: float  # obstacle to touchdown [m]
    ground_roll_m: float  # touchdown to stop [m] (NaN: not stopped)
    total_distance_m: float  # obstacle to stop [m] (NaN: not stopped)
    stopped: bool  # the trace reaches the stop speed
    roll_distance_at_trace_end_m: float  # touchdown to the trace's last sample [m]
    bounce_count: int  # times every wheel left the ground again after touchdown (before the stop)

    def to_dict(self) -> dict:
        return jsonable(asdict(self))


@dataclass(frozen=True)
class TakeoffEstimate:
    """The manual's take-off ground roll, with the inputs that produced it (SI)."""

    weight_n: float
    rho_kg_m3: float
    wing_area_m2: float
    cl_max: float
    thrust_n: float  # at 0.7 V_LO
    drag_n: float  # at 0.7 V_LO
    lift_n: float  # at 0.7 V_LO
    rolling_friction: float  # mu_r
    g: float  # [m/s^2]
    stall_speed_mps: float
    liftoff_speed_mps: float  # V_LO = 1.2 V_stall
    average_speed_mps: float  # 0.7 V_LO, where T, D, L belong
    net_force_n: float  # T - D - mu_r (W - L)
    ground_roll_m: float  # S_LO

    def to_dict(self) -> dict:
        return jsonable(asdict(self))


@dataclass(frozen=True)
class LandingEstimate:
    """The manual's landing ground roll, with the inputs that produced it (SI)."""

    weight_n: float
    rho_kg_m3: float
    wing_area_m2: float
    cl_max: float
    reverse_thrust_n: float  # T_R at 0.7 V_T, positive when it retards
    drag_n: float  # at 0.7 V_T
    lift_n: float  # at 0.7 V_T
    braking_friction: float  # mu_r with brakes
    g: float  # [m/s^2]
    stall_speed_mps: float
    touchdown_speed_mps: float  # V_T = 1.3 V_stall
    average_speed_mps: float  # 0.7 V_T, where T_R, D, L belong
    decelerating_force_n: float  # T_R + D + mu_r (W - L)
    ground_roll_m: float  # S_L

    def to_dict(self) -> dict:
        return jsonable(asdict(self))


@dataclass(frozen=True)
class PowerLawFit:
    """y = coefficient * x**exponent, least squares on log y against log x."""

    exponent: float
    coefficient: float
    r_squared: float  # on log y (1.0 when log y has no spread and the fit is exact)
    exponent_std: float  # standard error of the exponent (NaN with two points)
    n_points: int  # points used
    n_left_out: int  # pairs left out because x or y was NaN

    def predict(self, x) -> np.ndarray:
        return self.coefficient * np.asarray(x, dtype=float) ** self.exponent

    def to_dict(self) -> dict:
        return jsonable(asdict(self))


# ---------------------------------------------------------------------------------------------
# measuring


def measure_takeoff(trace: pd.DataFrame, brake_release_s: float = 0.0,
                    obstacle_heights_ft: Sequence[float] = (35.0, 50.0), *,
                    require_heights: bool = False,
                    wow_columns: Sequence[str] = WOW_COLUMNS, agl_columns: Sequence[str] = AGL_COLUMNS,
                    distance_column: str = DISTANCE_COLUMN, airspeed_column: str = AIRSPEED_COLUMN,
                    time_column: str = TIME_COLUMN) -> TakeoffPerformance:
    """Ground roll, lift-off speed and the distances to clear obstacle heights.

    Parameters
    ----------
    trace
        Samples in time order: ``time_column`` [s], the wheels' WOW flags (1.0 on the ground) and
        heights above the runway [ft], the distance along the ground [m], true airspeed [ft/s].
    brake_release_s
        Trace time of brake release [s]; the distances and times are measured from it. A wheel
        must be on the ground at the first sample at or after it. It may precede the first sample
        by up to one sample interval (a trace recorded from the first time step after t = 0); the
        brake-release position is then the first sample's.
    obstacle_heights_ft
        Heights the lowest wheel must clear [ft] (FAR: 35 ft jet transports, 50 ft others).
    require_heights
        Raise when an obstacle height is never cleared, instead of reporting it as NaN.
    wow_columns, agl_columns
        One column per wheel, in the same order (default nose, left main, right main).
    distance_column, airspeed_column, time_column
        Column names.

    Returns
    -------
    TakeoffPerformance

    Notes
    -----
    Lift-off is the last time the aircraft leaves the ground in the trace: the sample interval
    after the last sample with a wheel on the ground (at or after brake release). A bounce, an
    airborne stretch followed by another contact, is therefore not a lift-off; the bounces before
    the final lift-off are counted in ``bounce_count``. A trace that ends during a bounce's
    airborne stretch cannot tell it from a lift-off. The instant within the interval is where the
    lowest wheel's height reaches zero: the line through the first two airborne samples extended
    back (JSBSim clips the on-ground height at 0), kept within the interval; if a height below
    zero is recorded at the last on-ground sample, the two samples around the change are
    interpolated instead.

    An obstacle height is cleared the first time after lift-off the lowest wheel reaches it. A
    height the trace never reaches is NaN in ``distance_to_clear_m`` and ``time_to_clear_s`` and
    listed in ``heights_not_cleared_ft`` (so a take-off flown to 35 ft only still reports its
    ground roll and its 35-ft distance), unless ``require_heights`` asks for an error.

    Raises
    ------
    AnalysisError
        A column is missing or not finite, time does not increase, brake release is outside the
        trace or the aircraft is not on the ground then, it never lifts off (a wheel is on the
        ground at the last sample), a height is not cleared and ``require_heights`` is set, or
        the distance column decreases.
    """
    wow_columns, agl_columns = tuple(wow_columns), tuple(agl_columns)
    heights = _obstacle_heights(obstacle_heights_ft)
    data = _columns(trace, (time_column, *wow_columns, *agl_columns, distance_column, airspeed_column),
                    "take-off", len(wow_columns), len(agl_columns))
    t = data[time_column]
    wow = np.column_stack([data[c] for c in wow_columns]) > WOW_THRESHOLD
    h_low = np.column_stack([data[c] for c in agl_columns]).min(axis=1)  # lowest wheel [ft]
    distance, airspeed = data[distance_column], data[airspeed_column]
    on_ground = wow.any(axis=1)

    brake_release_s = float(brake_release_s)
    if not t[0] - (t[1] - t[0]) <= brake_release_s <= t[-1]:  # a trace may start one step after t = 0
        raise AnalysisError(f"brake_release_s = {brake_release_s:g} s is outside the trace "
                            f"({t[0]:g} s to {t[-1]:g} s)")
    start = int(np.searchsorted(t, brake_release_s, side="left"))
    if not on_ground[start]:
        raise AnalysisError(f"no wheel is on the ground at brake release (t = {t[start]:g} s): "
                            f"not a take-off from the runway")
    last_on = start + int(np.flatnonzero(on_ground[start:])[-1])
    if last_on == len(t) - 1:
        raise AnalysisError(f"the aircraft never lifts off: a wheel is on the ground at the end of the "
                            f"trace (t = {t[-1]:g} s)")
    bounces = int(np.count_nonzero(on_ground[start:last_on] & ~on_ground[start + 1:last_on + 1]))
    beyond = last_on + 2 if last_on + 2 < len(t) else None
    t_liftoff = _contact_time(t, h_low, last_on, last_on + 1, beyond)
    s_release = float(np.interp(brake_release_s, t, distance))

    distances, times, missing = {}, {}, []
    last_used = last_on + 1
    for height in heights:
        reached = np.flatnonzero(h_low[last_on + 1:] >= height)
        if len(reached) == 0:
            distances[height], times[height] = math.nan, math.nan
            missing.append(height)
            continue
        j = last_on + 1 + int(reached[0])
        t_clear = _crossing(t, h_low, j - 1, height)
        distances[height] = float(np.interp(t_clear, t, distance)) - s_release
        times[height] = t_clear - brake_release_s
        last_used = max(last_used, j)
    if missing and require_heights:
        raise AnalysisError(f"the lowest wheel never clears {', '.join(f'{h:g}' for h in missing)} ft after "
                            f"lift-off (highest after lift-off: {h_low[last_on + 1:].max():.1f} ft, "
                            f"trace ends at {t[-1]:g} s)")
    _check_distance_increases(t, distance, start, last_used, distance_column)
    return TakeoffPerformance(
        brake_release_s=brake_release_s,
        ground_roll_m=float(np.interp(t_liftoff, t, distance)) - s_release,
        liftoff_speed_mps=float(np.interp(t_liftoff, t, airspeed)) * FT,
        liftoff_time_s=t_liftoff - brake_release_s,
        distance_to_clear_m=distances,
        time_to_clear_s=times,
        heights_not_cleared_ft=tuple(missing),
        bounce_count=bounces,
    )


def measure_landing(trace: pd.DataFrame, obstacle_height_ft: float = 50.0, stop_speed_kts: float = 1.0, *,
                    wow_columns: Sequence[str] = WOW_COLUMNS, agl_columns: Sequence[str] = AGL_COLUMNS,
                    main_gear_units: Sequence[int] = MAIN_GEAR_UNITS,
                    distance_column: str = DISTANCE_COLUMN, airspeed_column: str = AIRSPEED_COLUMN,
                    ground_speed_column: str = GROUND_SPEED_COLUMN,
                    time_column: str = TIME_COLUMN) -> LandingPerformance:
    """Air distance from the obstacle height, touchdown speed and ground roll to a stop.

    Parameters
    ----------
    trace
        Samples in time order: ``time_column`` [s], WOW flags and wheel heights [ft], distance
        along the ground [m], true airspeed and ground speed [ft/s].
    obstacle_height_ft
        The height the approach starts from [ft] (FAR: 50 ft).
    stop_speed_kts
        The roll ends when the ground speed falls below this [kt].
    wow_columns, agl_columns
        One column per wheel, same order (default nose, left main, right main).
    main_gear_units
        Indices of the main wheels in those columns (default the left and right main).
    distance_column, airspeed_column, ground_speed_column, time_column
        Column names.

    Returns
    -------
    LandingPerformance

    Notes
    -----
    The approach starts at the first sample where the lowest wheel is at or above the obstacle
    height. Touchdown is the first main-wheel contact (either main WOW) after that; its instant is
    found like lift-off's (the lowest main wheel's descent line through the last two airborne
    samples extended to zero, within the sample interval). The air distance runs from the last
    descent of the lowest wheel through the obstacle height before touchdown. A bounce after
    touchdown does not move the touchdown (the ground roll is counted from the first contact); it
    is counted in ``bounce_count``. The ground roll ends at the first time after touchdown the
    ground speed falls below ``stop_speed_kts``; if the trace ends first, ``stopped`` is False and
    the ground roll, total distance and stop time are NaN.

    Raises
    ------
    AnalysisError
        A column is missing or not finite, time does not increase, the lowest wheel is never at the
        obstacle height, no main wheel touches down after it, or the distance column decreases.
    """
    wow_columns, agl_columns = tuple(wow_columns), tuple(agl_columns)
    obstacle_height_ft = _obstacle_heights((obstacle_height_ft,))[0]
    stop_speed_kts = float(stop_speed_kts)
    if not math.isfinite(stop_speed_kts) or stop_speed_kts <= 0:
        raise AnalysisError(f"stop_speed_kts must be a positive number, got {stop_speed_kts!r}")
    main = tuple(main_gear_units)
    if not main or any(not isinstance(i, (int, np.integer)) or not 0 <= i < len(wow_columns) for i in main):
        raise AnalysisError(f"main_gear_units {main!r} must index the wheel columns (0 to {len(wow_columns) - 1})")
    data = _columns(trace, (time_column, *wow_columns, *agl_columns, distance_column, airspeed_column,
                            ground_speed_column), "landing", len(wow_columns), len(agl_columns))
    t = data[time_column]
    wow = np.column_stack([data[c] for c in wow_columns]) > WOW_THRESHOLD
    agl = np.column_stack([data[c] for c in agl_columns])
    h_low, h_main = agl.min(axis=1), agl[:, list(main)].min(axis=1)
    on_ground, main_on = wow.any(axis=1), wow[:, list(main)].any(axis=1)
    distance, airspeed, ground_speed = data[distance_column], data[airspeed_column], data[ground_speed_column]

    above = np.flatnonzero(h_low >= obstacle_height_ft)
    if len(above) == 0:
        raise AnalysisError(f"the lowest wheel is never at {obstacle_height_ft:g} ft (highest: {h_low.max():.1f} ft): "
                            f"the trace does not start the landing from the obstacle height")
    first_above = int(above[0])
    contacts = np.flatnonzero(main_on[first_above + 1:])
    if len(contacts) == 0:
        raise AnalysisError(f"no main wheel touches down after the lowest wheel was at {obstacle_height_ft:g} ft "
                            f"(t = {t[first_above]:g} s; trace ends at {t[-1]:g} s)")
    touch = first_above + 1 + int(contacts[0])
    descents = np.flatnonzero((h_low[first_above:touch] >= obstacle_height_ft)
                              & (h_low[first_above + 1:touch + 1] < obstacle_height_ft))
    if len(descents) == 0:
        raise AnalysisError(f"the lowest wheel is still at or above {obstacle_height_ft:g} ft when a main wheel "
                            f"touches down (t = {t[touch]:g} s): the wheel heights and WOW flags disagree")
    cross = first_above + int(descents[-1])
    t_obstacle = _crossing(t, h_low, cross, obstacle_height_ft)
    beyond = touch - 2 if touch - 2 >= first_above else None
    t_touch = _contact_time(t, h_main, touch, touch - 1, beyond)

    stop_fps = stop_speed_kts * KT / FT
    slow = np.flatnonzero(ground_speed[touch:] < stop_fps)
    stopped = len(slow) > 0
    if stopped:
        j = touch + int(slow[0])
        t_stop = t_touch if j == touch else max(t_touch, _crossing(t, ground_speed, j - 1, stop_fps))
        end = j
    else:
        t_stop, end = math.nan, len(t) - 1
    _check_distance_increases(t, distance, cross, end, distance_column)
    bounces = int(np.count_nonzero(on_ground[touch:end] & ~on_ground[touch + 1:end + 1]))

    s_obstacle = float(np.interp(t_obstacle, t, distance))
    s_touch = float(np.interp(t_touch, t, distance))
    ground_roll = float(np.interp(t_stop, t, distance)) - s_touch if stopped else math.nan
    return LandingPerformance(
        obstacle_height_ft=obstacle_height_ft,
        stop_speed_kts=stop_speed_kts,
        obstacle_time_s=t_obstacle,
        touchdown_time_s=t_touch,
        stop_time_s=t_stop,
        touchdown_speed_mps=float(np.interp(t_touch, t, airspeed)) * FT,
        touchdown_ground_speed_mps=float(np.interp(t_touch, t, ground_speed)) * FT,
        air_distance_m=s_touch - s_obstacle,
        ground_roll_m=ground_roll,
        total_distance_m=s_touch - s_obstacle + ground_roll,
        stopped=stopped,
        roll_distance_at_trace_end_m=float(distance[-1]) - s_touch,
        bounce_count=bounces,
    )


def _obstacle_heights(heights: Sequence[float]) -> tuple[float, ...]:
    values = tuple(dict.fromkeys(float(h) for h in heights))
    if not values or any(not math.isfinite(h) or h <= 0 for h in values):
        raise AnalysisError(f"obstacle heights must be positive numbers [ft], got {tuple(heights)!r}")
    return values


def _columns(trace: pd.DataFrame, names: Sequence[str], what: str, n_wow: int, n_agl: int) -> dict[str, np.ndarray]:
    """The named columns as float arrays, checked: present, finite, time increasing."""
    if n_wow == 0 or n_wow != n_agl:
        raise AnalysisError(f"wow_columns and agl_columns need one entry per wheel, in the same order; "
                            f"got {n_wow} and {n_agl}")
    missing = [n for n in dict.fromkeys(names) if n not in trace.columns]
    if missing:
        raise AnalysisError(f"the {what} measurement needs column(s) {', '.join(map(repr, missing))}, which the "
                            f"trace lacks (pass the trace's names as keyword arguments)")
    if len(trace) < 2:
        raise AnalysisError(f"the trace has {len(trace)} sample(s): the {what} measurement needs two or more")
    data = {}
    for name in dict.fromkeys(names):
        values = trace[name].to_numpy(dtype=float)
        if not np.isfinite(values).all():
            raise AnalysisError(f"column {name!r} has non-finite values (first at row {int(np.argmin(np.isfinite(values)))})")
        data[name] = values
    if not (np.diff(data[names[0]]) > 0).all():
        raise AnalysisError(f"column {names[0]!r} must increase strictly")
    return data


def _crossing(t: np.ndarray, y: np.ndarray, i: int, level: float) -> float:
    """Time at which y reaches ``level`` between samples i and i + 1 (linear, kept in the interval)."""
    if y[i + 1] == y[i]:
        return float(t[i + 1])
    fraction = min(1.0, max(0.0, (level - y[i]) / (y[i + 1] - y[i])))
    return float(t[i] + fraction * (t[i + 1] - t[i]))


def _contact_time(t: np.ndarray, h: np.ndarray, ground: int, air: int, beyond: int | None) -> float:
    """The instant a wheel height reaches zero between the adjacent samples ``ground`` (on the ground)
    and ``air`` (airborne); ``beyond`` is the next airborne sample on the far side of ``air``, or None.

    A negative height at ``ground`` (a trace that records it unclipped): interpolate the two samples.
    Otherwise extend the line through ``air`` and ``beyond`` to zero, kept in the interval; without a
    rising line there, interpolate the two samples (the on-ground sample's time for a clipped 0).
    """
    low, high = sorted((float(t[ground]), float(t[air])))
    if h[ground] >= 0 and beyond is not None and h[beyond] > h[air] > 0:
        zero = t[air] - h[air] * (t[beyond] - t[air]) / (h[beyond] - h[air])
        return float(min(high, max(low, zero)))
    if h[air] <= h[ground]:
        return float(t[air])
    fraction = min(1.0, max(0.0, -h[ground] / (h[air] - h[ground])))
    return float(t[ground] + fraction * (t[air] - t[ground]))


def _check_distance_increases(t: np.ndarray, distance: np.ndarray, first: int, last: int, name: str) -> None:
    segment = distance[first:last + 1]
    drop = np.maximum.accumulate(segment) - segment
    if len(segment) and drop.max() > DISTANCE_DECREASE_TOL_M:
        at = first + int(np.argmax(drop))
        raise AnalysisError(f"column {name!r} decreases by {drop.max():.2f} m (at t = {t[at]:g} s) between the "
                            f"events: the path must run straight away from the point it is measured from")


# ---------------------------------------------------------------------------------------------
# the manual's estimates


def _positive(**values: float) -> None:
    for name, value in values.items():
        if not (isinstance(value, (int, float, np.floating, np.integer)) and math.isfinite(value) and value > 0):
            raise AnalysisError(f"{name} must be a positive number, got {value!r}")


def _finite(**values: float) -> None:
    for name, value in values.items():
        if not (isinstance(value, (int, float, np.floating, np.integer)) and math.isfinite(value)):
            raise AnalysisError(f"{name} must be a finite number, got {value!r}")


def stall_speed_mps(weight_n: float, rho_kg_m3: float, wing_area_m2: float, cl_max: float) -> float:
    """V_stall = sqrt(2 W / (rho S C_Lmax)) [m/s]."""
    _positive(weight_n=weight_n, rho_kg_m3=rho_kg_m3, wing_area_m2=wing_area_m2, cl_max=cl_max)
    return math.sqrt(2.0 * weight_n / (rho_kg_m3 * wing_area_m2 * cl_max))


def average_speed_mps(v_mps: float) -> float:
    """0.7 V [m/s]: the speed at which the manual evaluates T, D and L for the ground roll."""
    return AVERAGE_SPEED_FRACTION * float(v_mps)


def takeoff_estimate(weight_n: float, rho_kg_m3: float, wing_area_m2: float, cl_max: float, thrust_n: float,
                     drag_n: float, lift_n: float, rolling_friction: float,
                     g: float = G0) -> TakeoffEstimate:
    """The manual's lift-off distance S_LO = 1.44 W^2 / (g rho S C_Lmax [T - D - mu_r (W - L)]).

    Parameters
    ----------
    weight_n
        Weight W [N].
    rho_kg_m3
        Air density [kg/m^3].
    wing_area_m2
        Wing area S [m^2].
    cl_max
        Maximum lift coefficient in the take-off configuration [-].
    thrust_n, drag_n, lift_n
        T, D, L at 0.7 V_LO [N] (:func:`average_speed_mps` of ``liftoff_speed_mps``).
    rolling_friction
        Rolling friction coefficient mu_r [-].
    g
        Gravity [m/s^2].

    Raises
    ------
    AnalysisError
        A non-positive W, rho, S, C_Lmax or g, a negative mu_r, a non-finite force, or a net
        accelerating force T - D - mu_r (W - L) <= 0: the aircraft cannot accelerate to V_LO.
    """
    _positive(g=g)
    _finite(thrust_n=thrust_n, drag_n=drag_n, lift_n=lift_n, rolling_friction=rolling_friction)
    if rolling_friction < 0:
        raise AnalysisError(f"rolling_friction must be >= 0, got {rolling_friction!r}")
    v_stall = stall_speed_mps(weight_n, rho_kg_m3, wing_area_m2, cl_max)
    net = thrust_n - drag_n - rolling_friction * (weight_n - lift_n)
    if net <= 0:
        raise AnalysisError(f"net accelerating force T - D - mu_r (W - L) = {net:.6g} N <= 0 "
                            f"(T = {thrust_n:g} N, D = {drag_n:g} N, mu_r = {rolling_friction:g}, W = {weight_n:g} N, "
                            f"L = {lift_n:g} N): the aircraft cannot take off")
    v_lo = LIFTOFF_SPEED_FACTOR * v_stall
    ground_roll = LIFTOFF_SPEED_FACTOR ** 2 * weight_n ** 2 / (g * rho_kg_m3 * wing_area_m2 * cl_max * net)
    return TakeoffEstimate(
        weight_n=float(weight_n), rho_kg_m3=float(rho_kg_m3), wing_area_m2=float(wing_area_m2), cl_max=float(cl_max),
        thrust_n=float(thrust_n), drag_n=float(drag_n), lift_n=float(lift_n),
        rolling_friction=float(rolling_friction), g=float(g), stall_speed_mps=v_stall, liftoff_speed_mps=v_lo,
        average_speed_mps=average_speed_mps(v_lo), net_force_n=float(net), ground_roll_m=float(ground_roll))


def landing_estimate(weight_n: float, rho_kg_m3: float, wing_area_m2: float, cl_max: float,
                     reverse_thrust_n: float, drag_n: float, lift_n: float, braking_friction: float,
                     g: float = G0) -> LandingEstimate:
    """The manual's landing ground roll S_L = 1.69 W^2 / (g rho S C_Lmax [T_R + D + mu_r (W - L)]).

    Parameters
    ----------
    weight_n
        Weight W [N].
    rho_kg_m3
        Air density [kg/m^3].
    wing_area_m2
        Wing area S [m^2].
    cl_max
        Maximum lift coefficient in the landing configuration [-].
    reverse_thrust_n, drag_n, lift_n
        T_R (positive when it retards; 0 without reversers), D, L at 0.7 V_T [N].
    braking_friction
        Friction coefficient with brakes mu_r [-].
    g
        Gravity [m/s^2].

    Raises
    ------
    AnalysisError
        A non-positive W, rho, S, C_Lmax or g, a negative mu_r, a non-finite force, or a
        decelerating force T_R + D + mu_r (W - L) <= 0: the aircraft would not stop.
    """
    _positive(g=g)
    _finite(reverse_thrust_n=reverse_thrust_n, drag_n=drag_n, lift_n=lift_n, braking_friction=braking_friction)
    if braking_friction < 0:
        raise AnalysisError(f"braking_friction must be >= 0, got {braking_friction!r}")
    v_stall = stall_speed_mps(weight_n, rho_kg_m3, wing_area_m2, cl_max)
    force = reverse_thrust_n + drag_n + braking_friction * (weight_n - lift_n)
    if force <= 0:
        raise AnalysisError(f"decelerating force T_R + D + mu_r (W - L) = {force:.6g} N <= 0 "
                            f"(T_R = {reverse_thrust_n:g} N, D = {drag_n:g} N, mu_r = {braking_friction:g}, "
                            f"W = {weight_n:g} N, L = {lift_n:g} N): the aircraft would not stop")
    v_t = TOUCHDOWN_SPEED_FACTOR * v_stall
    ground_roll = TOUCHDOWN_SPEED_FACTOR ** 2 * weight_n ** 2 / (g * rho_kg_m3 * wing_area_m2 * cl_max * force)
    return LandingEstimate(
        weight_n=float(weight_n), rho_kg_m3=float(rho_kg_m3), wing_area_m2=float(wing_area_m2), cl_max=float(cl_max),
        reverse_thrust_n=float(reverse_thrust_n), drag_n=float(drag_n), lift_n=float(lift_n),
        braking_friction=float(braking_friction), g=float(g), stall_speed_mps=v_stall, touchdown_speed_mps=v_t,
        average_speed_mps=average_speed_mps(v_t), decelerating_force_n=float(force), ground_roll_m=float(ground_roll))


# ---------------------------------------------------------------------------------------------
# scaling


def fit_power_law(x, y) -> PowerLawFit:
    """Fit y = c x^p by least squares on log y = log c + p log x.

    Pairs where x or y is NaN (a sweep case without a value) are left out and counted.

    Raises
    ------
    AnalysisError
        x and y differ in length, a value is infinite or not positive, fewer than two pairs are
        left, or x takes a single value.
    """
    x, y = np.asarray(x, dtype=float).ravel(), np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise AnalysisError(f"x and y must have the same length, got {len(x)} and {len(y)}")
    keep = ~(np.isnan(x) | np.isnan(y))
    x, y = x[keep], y[keep]
    for name, values in (("x", x), ("y", y)):
        bad = np.flatnonzero(~np.isfinite(values) | (values <= 0))
        if len(bad):
            raise AnalysisError(f"a power law needs positive finite {name}; got {name} = {values[bad[0]]!r}")
    n = len(x)
    if n < 2 or np.ptp(x) == 0:
        raise AnalysisError(f"a power law needs two or more distinct x values; got {n} point(s)")
    log_x, log_y = np.log(x), np.log(y)
    dx = log_x - log_x.mean()
    sxx = float(dx @ dx)
    exponent = float(dx @ (log_y - log_y.mean()) / sxx)
    intercept = float(log_y.mean() - exponent * log_x.mean())
    residual = log_y - (intercept + exponent * log_x)
    ssr = float(residual @ residual)
    sst = float(((log_y - log_y.mean()) ** 2).sum())
    r_squared = 1.0 - ssr / sst if sst > 0 else 1.0
    exponent_std = math.sqrt(ssr / (n - 2) / sxx) if n > 2 else math.nan
    return PowerLawFit(exponent=exponent, coefficient=math.exp(intercept), r_squared=r_squared,
                       exponent_std=exponent_std, n_points=n, n_left_out=int(np.count_nonzero(~keep)))


def plot_scaling(x, y, expected_exponent: float, x_label: str, y_label: str, title: str, path: Path | str, *,
                 trend_label: str | None = None) -> Path:
    """Write a log-log PNG of y against x: the points, the fitted power law and the manual's trend.

    Parameters
    ----------
    x, y
        The sweep's parameter and result (e.g. weight [N] and S_LO [m]); NaN pairs are left out.
    expected_exponent
        The manual's exponent (2 for S_LO against W, -2 against rho); its line passes through the
        geometric mean of the points.
    x_label, y_label, title
        Axis labels (with units) and the figure's title.
    path
        Where the PNG goes (written atomically).
    trend_label
        Legend text for the manual's line (default "manual: ∝ x^p").

    Returns
    -------
    Path
        ``path``.
    """
    fit = fit_power_law(x, y)
    x, y = np.asarray(x, dtype=float).ravel(), np.asarray(y, dtype=float).ravel()
    keep = ~(np.isnan(x) | np.isnan(y))
    x, y = x[keep], y[keep]
    expected_exponent = float(expected_exponent)
    figure = new_figure((6.4, 4.8))
    ax = figure.subplots()
    line_x = np.geomspace(x.min(), x.max(), 100)
    spread = f" ± {fit.exponent_std:.3f}" if math.isfinite(fit.exponent_std) else ""
    ax.plot(x, y, "o", label=f"measured ({fit.n_points} points)")
    ax.plot(line_x, fit.predict(line_x), "-", label=f"fit: ∝ x^{fit.exponent:.3f}{spread} (r² = {fit.r_squared:.4f})")
    x_mean, y_mean = math.exp(np.log(x).mean()), math.exp(np.log(y).mean())
    ax.plot(line_x, y_mean * (line_x / x_mean) ** expected_exponent, "--",
            label=trend_label or f"manual: ∝ x^{expected_exponent:g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    ax.grid(True, which="both", linewidth=0.4, alpha=0.5)
    ax.legend(fontsize=8)
    ax.set_title(title + (f" ({fit.n_left_out} without a value left out)" if fit.n_left_out else ""))
    return save_figure(figure, path)
