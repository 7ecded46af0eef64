"""Which logged signals are the pilot's inputs, and which surfaces a control system moves.

A trace logs each control channel twice: the pilot's command (``fcs/rudder-cmd-norm``) and
the surface position (``fcs/rudder-pos-deg``). On an open-loop aircraft the surface follows
the command alone (through its actuator), so the surface position is the exact input. On an
augmented aircraft a control system adds feedback of the states (the stock JSBSim 737's yaw
damper adds yaw rate to the rudder): the surface moves while its command is still, and
treating that surface as an exogenous input mixes the feedback into the fit. The aircraft as
the pilot flies it (what JSBSim's linearization describes: its inputs are the pilot commands
and its matrices include the control system) is then identified from the command.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from sortie.trace import find_signal, signal_values

COMMAND_STEMS = {"elevator": "fcs/elevator-cmd", "aileron": "fcs/aileron-cmd", "rudder": "fcs/rudder-cmd"}
MOVED = 1e-5  # a signal that moves less than this [rad, or normalised command] is not an input
STILL_S = 1.0  # a command unchanged this long has let its actuator settle
FEEDBACK_SHARE = 0.02  # surface motion while its command is still, as a fraction of its travel
PILOT = "pilot"
BARE_AIRFRAME = "bare-airframe"


@dataclass(frozen=True)
class Feedback:
    """A surface that moves while its pilot command is still: a control system in the loop."""

    channel: str
    surface: str  # the surface position's column
    command: str  # the pilot command's column
    share: float  # peak-to-peak motion while the command is still / the surface's whole travel
    follows: str  # the output that motion correlates with best
    correlation: float  # its correlation coefficient with that output
    r_squared: float  # of that motion regressed on all the axis's outputs

    def describe(self) -> str:
        return (f"{self.channel}: the surface ({self.surface}) moves while the pilot command ({self.command}) is "
                f"still, by {100 * self.share:.0f} % of its travel, following {self.follows} (correlation "
                f"{self.correlation:+.2f}; R² {self.r_squared:.2f} on the outputs): a control system feeds the "
                f"states back to it")


@dataclass(frozen=True)
class InputSelection:
    """The inputs of one axis's fit: values (from the first sample), their columns, what was found."""

    values: dict[str, np.ndarray]  # channel -> input, from its first sample
    columns: dict[str, str]  # channel -> the logged column used
    feedback: tuple[Feedback, ...]
    notes: tuple[str, ...]


def select_inputs(trace: pd.DataFrame, channels: dict[str, str], outputs: dict[str, np.ndarray], dt: float,
                  inputs: str = PILOT) -> InputSelection:
    """The inputs for identifying an axis, and the feedback the trace shows.

    Parameters
    ----------
    trace
        The trace (columns named by JSBSim property).
    channels
        Channel (``"rudder"``) -> the unit its surface is read in (``"rad"``).
    outputs
        The axis's outputs (from their first sample), for the feedback's correlation.
    dt
        The sample interval [s].
    inputs
        ``"pilot"``: the aircraft as the pilot flies it; a surface is the input where no feedback
        moves it (it carries the actuator's own motion exactly), its pilot command where a
        control system does. ``"bare-airframe"``: the surface positions, whatever moves them.
    """
    values, columns, feedback, notes = {}, {}, [], []
    for channel, unit in channels.items():
        surface = signal_values(trace, channel, unit, required=False)
        surface_found = find_signal(trace.columns, channel, unit)
        command_found = find_signal(trace.columns, COMMAND_STEMS[channel], "norm")
        command = signal_values(trace, COMMAND_STEMS[channel], "norm", required=False)
        loop = None
        if surface is not None and command is not None and np.isfinite(surface).all() and np.isfinite(command).all():
            loop = _feedback(channel, surface, command, outputs, dt, surface_found.column, command_found.column)
            if loop is not None:
                feedback.append(loop)
        elif surface is not None and np.ptp(surface) > MOVED:
            notes.append(f"{channel}: no pilot command logged ({COMMAND_STEMS[channel]}-norm): the surface position "
                         f"is the input and cannot be checked for feedback")
        still_surface = surface is not None and np.ptp(surface) <= MOVED
        if still_surface and command is not None and np.ptp(command) > MOVED:
            notes.append(f"{channel}: the surface ({surface_found.column}) did not move while the pilot command "
                         f"({command_found.column}) did: this model moves another surface; the command is the input")
        use_command = command is not None and (surface is None or still_surface or (loop is not None and inputs == PILOT))
        chosen, column = (command, command_found) if use_command else (surface, surface_found)
        if chosen is not None and not np.ptp(chosen) <= MOVED:  # non-finite values are kept, to be reported
            values[channel] = chosen - chosen[0]
            columns[channel] = column.column
    if feedback and inputs == BARE_AIRFRAME:
        listed = ", ".join(f.channel for f in feedback)
        notes.append(f"bare airframe from surface positions, but feedback moves {listed}: those inputs are "
                     f"correlated with the outputs, so the fit can mix the control system into the airframe; "
                     f"trust it only where the surfaces also carry independent excitation")
    elif feedback:
        listed = ", ".join(f"{f.channel} ({columns.get(f.channel, 'its command did not move: not an input')})" for f in feedback)
        notes.append(f"control system in the loop: identified as the pilot flies it, from the pilot commands of "
                     f"{listed}; the modes include the feedback, as JSBSim's linearization does "
                     f"(--bare-airframe identifies the airframe from the surfaces)")
    return InputSelection(values, columns, tuple(feedback), tuple(notes))


def axis_moved(trace: pd.DataFrame, channels: dict[str, str], inputs: str = PILOT) -> bool:
    """Whether the inputs of the channels moved: for ``"pilot"`` a logged pilot command (else the
    surface), for ``"bare-airframe"`` a surface. A surface that only feedback moves (its pilot
    command still) does not make an axis the pilot flew."""
    for channel, unit in channels.items():
        surface = signal_values(trace, channel, unit, required=False)
        command = signal_values(trace, COMMAND_STEMS[channel], "norm", required=False)
        values = surface if inputs == BARE_AIRFRAME or command is None else command
        if values is not None and np.ptp(values) > MOVED:
            return True
    return False


def _feedback(channel, surface, command, outputs, dt, surface_column, command_column) -> Feedback | None:
    """The surface's motion while its command has been still for :data:`STILL_S`, if it is feedback."""
    travel = np.ptp(surface)
    if travel <= MOVED:
        return None
    changed = np.r_[False, np.abs(np.diff(command)) > 1e-12]
    window = max(1, int(round(STILL_S / dt)))
    still = np.convolve(changed, np.ones(window + 1), mode="full")[: len(command)] == 0
    if still.sum() < window:
        return None
    design = np.column_stack([command[still], np.ones(still.sum())])
    coefficients, *_ = np.linalg.lstsq(design, surface[still], rcond=None)
    motion = surface[still] - design @ coefficients
    share = float(np.ptp(motion) / travel)
    if share < FEEDBACK_SHARE or np.ptp(motion) <= MOVED:
        return None
    # feedback follows the states within a still stretch; an offset (hysteresis, friction) only
    # differs between stretches, each of them still: it is not feedback
    stretch = np.cumsum(np.r_[True, np.diff(np.flatnonzero(still)) > 1])
    within = max(float(np.ptp(motion[stretch == k])) for k in np.unique(stretch))
    if within < FEEDBACK_SHARE * travel:
        return None
    states = np.column_stack(list(outputs.values()))[still]
    states = states - states.mean(axis=0)
    centred = motion - motion.mean()
    fitted, *_ = np.linalg.lstsq(states, centred, rcond=None)
    r_squared = float(1.0 - np.var(centred - states @ fitted) / np.var(centred))
    with np.errstate(invalid="ignore", divide="ignore"):
        correlations = [float(np.corrcoef(centred, states[:, j])[0, 1]) if np.ptp(states[:, j]) > 0 else 0.0
                        for j in range(states.shape[1])]
    best = int(np.nanargmax(np.abs(correlations)))
    return Feedback(channel, surface_column, command_column, share, list(outputs)[best], correlations[best], r_squared)
