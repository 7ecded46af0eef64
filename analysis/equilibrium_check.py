"""Did the aircraft come back? The state a response ends in, against the trim it started from.

Modes fitted about one trim describe a response that returns to it. A response that settles
somewhere else (a new airspeed after an elevator step; a steady banked turn after an aileron
pulse that left the surface off trim) holds the modes of neither point, and a fit averages
them. This module checks every state the modes describe (airspeed and angle of attack; bank
angle, yaw and heading rate, sideslip) for an end that is both off the start and steady, and
each surface for an offset from its trim once its command is back: an offset (hysteresis,
friction) stays put while the states move; feedback follows a state. A lateral end off the
start counts as another equilibrium where a surface offset holds it there: with every surface
back, a steady bank is a near-neutral spiral's, which the linear model shows too (the F-18's
aileron pulse ends 3.6 deg banked with a 576-s spiral).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from sortie.analysis.control_inputs import COMMAND_STEMS
from sortie.trace import TIME_COLUMN, find_signal, signal_values

END_S = 2.0  # the end state: the mean over the record's last seconds
STEADY_FRACTION = 0.2  # the last fifth of the record: a steady end changes by less than STEADY_SHARE of its offset
STEADY_SHARE = 0.25
# off the start by more than this, and steady: the shipped pulses end within 0.9 % of their airspeed
# and 0.03 deg of angle of attack; the F-18's elevator step 14 % and 4.5 deg away
LIMITS = {
    "airspeed": ("fraction", 0.02),
    "alpha": ("rad", math.radians(1.0)),
    "phi": ("rad", math.radians(2.0)),
    "r": ("rad_sec", math.radians(0.5)),
    "psi_rate": ("rad_sec", math.radians(0.5)),
    "beta": ("rad", math.radians(0.5)),
}
AXIS_STATES = {"longitudinal": ("airspeed", "alpha"), "lateral": ("phi", "r", "psi_rate", "beta")}
AXIS_SURFACES = {"longitudinal": ("elevator",), "lateral": ("aileron", "rudder")}
SURFACE_OFFSET_RAD = math.radians(0.01)  # a surface this close to its trim is back
# once its command is back, a surface that moves by less than this share of its offset over the
# record's last fifth holds an offset; one that moves more follows the states (feedback)
OFFSET_STILL_SHARE = 0.1


@dataclass(frozen=True)
class SurfaceOffset:
    """A surface off its trim at the end, with its command back at trim."""

    channel: str
    column: str
    offset_deg: float  # end minus start
    kind: str  # "offset": it stays put (hysteresis, friction); "feedback": it follows the states
    motion_deg: float  # its peak-to-peak motion over the record's last fifth


@dataclass(frozen=True)
class EquilibriumCheck:
    """Where one axis's states end against where they started, and the surfaces left off trim."""

    axis: str
    end_offsets: dict[str, float]  # state -> end minus start (airspeed as a fraction; angles [rad], rates [rad/s])
    steady: dict[str, bool]  # state -> its end is steady
    surfaces: tuple[SurfaceOffset, ...]
    reasons: tuple[str, ...]  # why the response is at another equilibrium (empty: it came back)
    notes: tuple[str, ...] = ()  # an end off the start that a linear model shows too

    @property
    def moved(self) -> bool:
        return bool(self.reasons)

    def to_dict(self) -> dict:
        return asdict(self) | {"moved": self.moved}


def check_equilibrium(trace: pd.DataFrame, axis: str) -> EquilibriumCheck:
    """The equilibrium check of one axis ("longitudinal" or "lateral") of a trace."""
    time_s = trace[TIME_COLUMN].to_numpy(dtype=float)
    dt = float(np.median(np.diff(time_s))) if len(time_s) > 1 else 1.0
    end = max(1, int(round(END_S / dt)))
    tail = max(2, int(len(time_s) * STEADY_FRACTION))
    offsets, steady = {}, {}
    for state in AXIS_STATES[axis]:
        values = _state(trace, state, time_s)
        if values is None:
            continue
        offset = float(np.mean(values[-end:]) - values[0])
        if state == "airspeed":
            offset = offset / values[0] if values[0] > 1.0 else 0.0  # perturbations only: no airspeed to compare
            change = float(np.ptp(values[-tail:]) / values[0]) if values[0] > 1.0 else 0.0
        else:
            change = float(np.ptp(values[-tail:]))
        offsets[state] = offset
        steady[state] = change <= STEADY_SHARE * abs(offset)
    surfaces = tuple(s for s in (_surface_offset(trace, c, end, tail) for c in AXIS_SURFACES[axis]) if s is not None)
    # a longitudinal step's new trim is reached through a slow phugoid: off is enough there
    moved = [s for s, o in offsets.items() if abs(o) > LIMITS[s][1] and (steady[s] or axis == "longitudinal")]
    stuck = [f"{s.channel} {s.offset_deg:+.3g} deg off its trim and still (an offset: hysteresis or friction, not "
             f"feedback)" for s in surfaces if s.kind == "offset"]
    reasons, notes = [], []
    listed = ", ".join(_describe(s, offsets[s]) for s in moved)
    if moved and (axis == "longitudinal" or stuck):
        reasons.append(f"another equilibrium: the response ends {listed} from where it started (a linear model "
                       f"about one trim returns to it)" + (f", with {'; '.join(stuck)}" if stuck else "")
                       + ": the fit averages the modes of both")
    elif moved:  # every surface back at trim: a near-neutral spiral holds a bank as a linear model does
        notes.append(f"the response ends {listed} from where it started, steady, with every surface back at trim: "
                     f"a near-neutral spiral (the linear model holds such a bank too)")
    return EquilibriumCheck(axis, offsets, steady, surfaces, tuple(reasons), tuple(notes))


def _state(trace, state, time_s):
    if state == "psi_rate":
        psi = signal_values(trace, "psi", "rad", required=False)
        if psi is None or len(psi) < 3:
            return None
        return np.gradient(np.unwrap(psi), time_s)
    unit = "fps" if state == "airspeed" else LIMITS[state][0]
    return signal_values(trace, state, unit, required=False)


def _surface_offset(trace, channel, end, tail):
    unit = "rad"
    surface = signal_values(trace, channel, unit, required=False)
    command_found = find_signal(trace.columns, COMMAND_STEMS[channel], "norm")
    if surface is None or command_found is None or not np.all(np.isfinite(surface)):
        return None
    command = trace[command_found.column].to_numpy(dtype=float)
    if abs(command[-1] - command[0]) > 1e-9 or np.ptp(command) <= 1e-9:
        return None  # a command not back at trim (a step), or never moved: no offset to tell
    offset = float(np.mean(surface[-end:]) - surface[0])
    if abs(offset) <= SURFACE_OFFSET_RAD:
        return None
    motion = float(np.ptp(surface[-tail:]))
    kind = "offset" if motion <= OFFSET_STILL_SHARE * abs(offset) else "feedback"
    return SurfaceOffset(channel, find_signal(trace.columns, channel, unit).column, math.degrees(offset), kind,
                         math.degrees(motion))


def _describe(state, offset):
    if state == "airspeed":
        return f"airspeed {100 * offset:+.1f} %"
    name = {"phi": "bank", "r": "yaw rate", "psi_rate": "heading rate", "beta": "sideslip", "alpha": "alpha"}[state]
    unit = "deg/s" if LIMITS[state][0] == "rad_sec" else "deg"
    return f"{name} {math.degrees(offset):+.2f} {unit}"
