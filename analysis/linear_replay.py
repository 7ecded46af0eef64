"""Does the linear model describe the flight? Fly it with the trace's own inputs and compare.

A mode fitted to a trace is compared with a linearization's; the comparison only means something
where the linear model, driven by the same pilot inputs, gives the same response as the trace.
This module simulates ``dx/dt = A x + B u`` (zero initial perturbation, the inputs' change from
their first sample, linear between samples) and scores each output as an identification fit is
scored: ``1 - var(trace - linear) / var(trace)``, with the initial perturbation estimated as a
fit estimates its initial conditions (MATLAB's ``compare`` does the same), penalised as a small
perturbation of the trim (and named where it is not one). Where it falls short it says which outputs and
gives the reasons it can find: the trace starting away from the model's trim point, or states
the linear model freezes (control-system states it has none for, engine states).

Pure numerics: the model comes from anywhere (:mod:`sortie.analysis.linear_model`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd
from scipy import signal

from sortie.analysis.linear_model import LinearModel
from sortie.analysis.linear_modes import classify_modes
from sortie.errors import AnalysisError
from sortie.trace import TIME_COLUMN, find_signal

# The linear response must explain this share of each compared output's variance for the linear
# model to describe the flight (the shipped cases replay at 0.99 and better; see docs/identification.md).
DESCRIBES_FRACTION = 0.95
# the reference named where the flight without inputs (the baseline companion) leaves the trim
LEFT_THE_TRIM = "none: the flight without inputs leaves the trim"
# The trace's first sample against the model's trim point: beyond these the two are not one condition.
START_TOLERANCE = {"fps": 0.005, "rad": math.radians(0.1), "rad_sec": math.radians(0.1), "ft": 50.0}
# an extra state whose 1 % change moves no rigid-body state's derivative by more than this [the
# state's unit / s] acts on nothing: the linearization has left its effect out (the stock c172p's
# propeller speed: 2e-11 to 3e-10 per rpm, where the flight's thrust changes 0.26 lbf per rpm)
DECOUPLED_BELOW = 1e-6
# The initial perturbation the replay estimates is a small perturbation of the trim: each state's is
# penalised in units of these [the state's unit; "fps" a share of the trim airspeed, any other unit a
# share of the trim value, at least 1], and named where it comes out beyond one (the stock c172p's
# unpenalised estimate moved the airspeed by -309 ft/s to fit a 0.1 ft/s phugoid better)
PERTURBATION_SCALE = {"fps": 0.01, "rad": math.radians(1.0), "rad_sec": math.radians(1.0), "ft": 50.0}
OTHER_PERTURBATION_SHARE = 0.01
# a perturbation of one scale costs as much as a misfit of this share of an output's spread over the
# whole record (each output's residual is scaled by its spread)
PERTURBATION_PENALTY = 0.1
UNSTABLE_ABOVE = 1e-3  # [1/s] a slower divergence (time to double beyond ten minutes) is no flight's concern
# states of the rigid body (by property stem): any other state (an engine's speed) is extra to it
RIGID_BODY_STEMS = ("velocities/vt", "aero/alpha", "attitude/theta", "velocities/q", "aero/beta", "attitude/phi",
                    "velocities/p", "attitude/psi", "velocities/r", "position/lat-gc", "position/long-gc",
                    "position/h-sl")


@dataclass(frozen=True)
class LinearReplay:
    """The linear model flown with the trace's inputs, against the trace."""

    fit_fraction: dict[str, float]  # per compared output: 1 - var(trace - linear) / var(trace)
    describes_flight: bool  # every compared output at DESCRIBES_FRACTION or better
    reasons: tuple[str, ...]  # why it does not, where found
    start_offsets: dict[str, float]  # trace's first sample minus the model's trim, per state [the state's unit]
    inputs: tuple[str, ...]  # the model's inputs driven from the trace
    extra_states: tuple[str, ...]  # states beyond the rigid body's (engine speeds)
    initial_state: dict[str, float] = field(default_factory=dict)  # the fitted initial perturbation, per state
    decoupled_states: tuple[str, ...] = ()  # extra states the model's rigid body does not feel
    # states whose fitted initial perturbation is beyond PERTURBATION_SCALE: the trace does not start
    # at (a small perturbation of) the trim, per state [the state's unit]
    large_initial_states: dict[str, float] = field(default_factory=dict)
    response: pd.DataFrame = field(repr=False, compare=False, default=None)  # the linear response, as a trace

    def to_dict(self) -> dict:
        return {"fit_fraction": dict(self.fit_fraction), "describes_flight": self.describes_flight,
                "threshold": DESCRIBES_FRACTION, "reasons": list(self.reasons),
                "start_offsets": dict(self.start_offsets), "inputs": list(self.inputs),
                "extra_states": list(self.extra_states), "initial_state": dict(self.initial_state),
                "decoupled_states": list(self.decoupled_states),
                "large_initial_states": dict(self.large_initial_states)}


def linear_response(model: LinearModel, trace: pd.DataFrame, outputs: dict[str, str] | None = None
                    ) -> tuple[pd.DataFrame, tuple[str, ...], dict[str, float]]:
    """The model's response to the trace's inputs as a trace: the trim point (``condition['x0']``)
    plus the perturbation, under the model's output names; the trace's ``fcs/`` columns copied (so
    the response can be identified as the trace is). With ``outputs`` (quantity -> unit), the
    initial perturbation that best fits those outputs' change from their first sample is estimated
    (least squares, each output scaled by its spread), as a fit estimates its initial conditions:
    a trace that starts a little off the model's trim is not held against the model.

    Returns the response, the model inputs found in the trace, and the initial perturbation per state.

    Raises
    ------
    AnalysisError
        The trace has no time column, is not uniformly sampled, or holds none of the model's inputs.
    """
    if TIME_COLUMN not in trace.columns:
        raise AnalysisError(f"trace has no {TIME_COLUMN!r} column")
    time_s = trace[TIME_COLUMN].to_numpy(dtype=float)
    time_s = time_s - time_s[0]
    if len(time_s) < 2 or not np.allclose(np.diff(time_s), time_s[1] - time_s[0], rtol=1e-6, atol=1e-9):
        raise AnalysisError("trace is not uniformly sampled: the linear model cannot be flown on its time base")
    driven = [name for name in model.input_names if name in trace.columns]
    if not driven:
        raise AnalysisError(f"trace holds none of the linear model's inputs ({', '.join(model.input_names)})")
    u = np.zeros((len(time_s), len(model.input_names)))
    for k, name in enumerate(model.input_names):
        if name in trace.columns:
            values = trace[name].to_numpy(dtype=float)
            u[:, k] = values - values[0]
    y, free = _simulate(model, time_s, u)
    initial = np.zeros(model.n_states)
    if outputs:
        initial = _initial_perturbation(model, trace, outputs, y, free)
        with np.errstate(over="ignore", invalid="ignore"):
            y = y + free @ initial
    if not np.all(np.isfinite(y)):
        raise AnalysisError("the linear model's response diverged to non-finite values over the trace")
    trim = model.condition.get("x0", {})
    columns = {TIME_COLUMN: trace[TIME_COLUMN].to_numpy(dtype=float)}
    for j, name in enumerate(model.output_names):
        columns[name] = y[:, j] + float(trim.get(name, 0.0))
    columns.update({c: trace[c].to_numpy() for c in trace.columns if c.startswith("fcs/") and c not in columns})
    return pd.DataFrame(columns), tuple(driven), dict(zip(model.state_names, initial.tolist()))


def replay_linear_model(model: LinearModel, trace: pd.DataFrame, outputs: dict[str, str]) -> LinearReplay:
    """Fly ``model`` with the trace's inputs and score its response against the trace.

    Parameters
    ----------
    model
        A linear model whose states, inputs and outputs are JSBSim properties (C = I as
        JSBSim's linearization gives), with its trim point in ``condition['x0']``.
    trace
        The flight, with the model's input columns (the pilot commands).
    outputs
        Quantity (``"alpha"``) -> the unit it is compared in (``"rad"``), as
        :mod:`sortie.analysis.identification` names them.
    """
    response, driven, initial = linear_response(model, trace, outputs)
    fractions = {}
    for quantity, unit in outputs.items():
        flown, linear = _values(trace, quantity, unit), _values(response, quantity, unit)
        if flown is None or linear is None:
            continue
        flown, linear = flown - flown[0], linear - linear[0]
        variance = float(np.var(flown))
        if variance > 0:
            fractions[quantity] = 1.0 - float(np.var(flown - linear)) / variance
    offsets = _start_offsets(model, trace)
    extra = tuple(n for n in model.state_names if not n.startswith(RIGID_BODY_STEMS))
    poor = {n: f for n, f in fractions.items() if f < DESCRIBES_FRACTION}
    large = {n: v for n, v in initial.items() if abs(v) > perturbation_scale(model, n)}
    reasons = [(f"the trace does not start at the trim: the fitted initial perturbation is beyond a small one in "
               f"{', '.join(f'{n} {v:+.4g}' for n, v in large.items())}")] if large else []
    if poor:
        listed = ", ".join(f"{n} {format_fraction(f)}" for n, f in poor.items())
        reasons.append(f"the linear model flown with the trace's inputs explains only {listed} of the trace's "
                       f"variance (at least {100 * DESCRIBES_FRACTION:g} % wanted)")
        reasons += _start_reasons(offsets, model.condition.get("x0", {}))
        reasons += _frozen_reasons(model, extra)
    return LinearReplay(fractions, not poor, tuple(reasons), offsets, driven, extra, response=response,
                        initial_state=initial, decoupled_states=decoupled_states(model, extra),
                        large_initial_states=large)


def perturbation_scale(model: LinearModel, name: str) -> float:
    """What counts as a small initial perturbation of state ``name`` (PERTURBATION_SCALE by its unit)."""
    trim = abs(float(model.condition.get("x0", {}).get(name, 0.0)))
    unit = name.rsplit("-", 1)[1] if "/" in name and "-" in name else ""
    if unit == "fps":
        return PERTURBATION_SCALE["fps"] * max(trim, 100.0)
    if unit in PERTURBATION_SCALE:
        return PERTURBATION_SCALE[unit]
    return OTHER_PERTURBATION_SHARE * max(trim, 1.0)


def decoupled_states(model: LinearModel, extra: tuple[str, ...]) -> tuple[str, ...]:
    """The extra states (beyond the rigid body's) that act on no rigid-body state in ``model``: a 1 %
    change of one moves no rigid-body derivative by more than DECOUPLED_BELOW. An engine speed that
    makes no thrust is a coupling the linearization left out, however well the replay fits."""
    trim = model.condition.get("x0", {})
    rigid = [i for i, n in enumerate(model.state_names) if n.startswith(RIGID_BODY_STEMS)]
    found = []
    for name in extra:
        k = model.state_index(name)
        change = 0.01 * max(abs(float(trim.get(name, 0.0))), 1.0)
        if rigid and float(np.max(np.abs(model.A[rigid, k]))) * change < DECOUPLED_BELOW:
            found.append(name)
    return tuple(found)


def format_fraction(fraction: float) -> str:
    """A fit fraction as a percentage; a response that diverges from the trace reads "< -999 %"."""
    return "< -999 %" if fraction < -9.99 else f"{100 * fraction:.1f} %"


def _simulate(model: LinearModel, time_s: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outputs of the model from rest under ``u`` (linear between samples: first-order hold), and
    its free responses (samples x outputs x states) from a unit perturbation of each state."""
    dt = float(time_s[1] - time_s[0])
    system = signal.StateSpace(model.A, model.B, model.C, model.D).to_discrete(dt, method="foh")
    ad, bd, cd, dd = system.A, system.B, system.C, system.D
    n = model.n_states
    x, transition = np.zeros(n), np.eye(n)
    states, transitions = np.empty((len(time_s), n)), np.empty((len(time_s), n, n))
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(len(time_s)):
            states[k], transitions[k] = x, transition
            x = ad @ x + bd @ u[k]
            transition = ad @ transition
        # scipy's foh form: x[k+1] = Ad x[k] + Bd u[k], y = Cd x + Dd u; a state perturbation enters
        # its state through the transition from the start
        forced = states @ cd.T + u @ dd.T
        free = np.einsum("pi,kij->kpj", cd, transitions)
    return forced, free


def _initial_perturbation(model, trace, outputs, forced, free):
    """The initial state perturbation that best fits the compared outputs' change from their first sample."""
    rows, targets = [], []
    for quantity, unit in outputs.items():
        flown = _values(trace, quantity, unit)
        found = find_signal(model.output_names, quantity, unit)
        if flown is None or found is None:
            continue
        j = model.output_names.index(found.column)
        scale = 1.0 / max(float(np.std(flown)), 1e-12)
        change = flown - flown[0]
        targets.append((change - found.factor * (forced[:, j] - forced[0, j])) * scale)
        rows.append(found.factor * (free[:, j, :] - free[0, j, :]) * scale)
    if not rows:
        return np.zeros(model.n_states)
    # only in the model's stable (and neutral) modes: a perturbation of an unstable mode could cancel
    # the divergence the input starts, and make a model that diverges look like the flight
    values, vectors = np.linalg.eig(model.A)
    stable = vectors[:, values.real <= UNSTABLE_ABOVE]
    subspace = np.linalg.qr(np.hstack([stable.real, stable.imag]))[0][:, :np.linalg.matrix_rank(
        np.hstack([stable.real, stable.imag]))] if stable.size else np.zeros((model.n_states, 0))
    basis, target = np.vstack(rows) @ subspace, np.concatenate(targets)
    if not subspace.size or not np.all(np.isfinite(basis)):
        return np.zeros(model.n_states)
    # a small perturbation of the trim, not any state that fits: each state's perturbation in units of
    # its scale is penalised (ridge), so a direction the outputs barely see is not driven far to fit noise
    scales = np.array([perturbation_scale(model, n) for n in model.state_names])
    weight = math.sqrt(PERTURBATION_PENALTY * len(forced))
    penalty = weight * (subspace / scales[:, None])
    solution = np.linalg.lstsq(np.vstack([basis, penalty]), np.concatenate([target, np.zeros(model.n_states)]),
                               rcond=1e-10)[0]
    return subspace @ solution


def _values(trace, quantity, unit):
    found = find_signal(trace.columns, quantity, unit)
    return None if found is None else trace[found.column].to_numpy(dtype=float) * found.factor


def _start_offsets(model, trace):
    """The trace's first sample minus the model's trim point, for each state the trace logs."""
    trim = model.condition.get("x0", {})
    offsets = {}
    for name in model.state_names:
        values = _state_signal(trace, name) if name in trim else None
        if values is not None:
            offset = float(values[0]) - float(trim[name])
            if name.startswith("attitude/psi"):  # a heading is the same modulo a turn
                offset = math.remainder(offset, 2 * math.pi)
            offsets[name] = offset
    return offsets


def _state_signal(trace, name):
    """State ``name`` (a property with its unit, ``aero/alpha-rad``) as the trace logs it, in that unit;
    None where the trace does not log it or the unit is not one START_TOLERANCE knows."""
    if "/" not in name or "-" not in name:
        return None
    stem, unit = name.rsplit("-", 1)
    found = find_signal(trace.columns, stem, unit) if unit in START_TOLERANCE else None
    return trace[found.column].to_numpy(dtype=float) * found.factor if found is not None else None


def _start_reasons(offsets, trim):
    reasons = []
    for name, offset in offsets.items():
        unit = name.rsplit("-", 1)[1]
        scale = abs(float(trim[name])) if unit == "fps" else 1.0  # airspeed: relative
        if abs(offset) > START_TOLERANCE[unit] * scale:
            shown = f"{math.degrees(offset):+.3g} deg" if unit in ("rad", "rad_sec") else f"{offset:+.4g} {unit}"
            reasons.append(f"the trace starts away from the linearization's trim: {name} {shown}")
    return reasons


def _frozen_reasons(model, extra):
    """Reasons in states the model holds wrongly: an extra state (an engine's speed) that is unstable
    in the model, and control-system states the model has none of."""
    reasons = []
    values, right = np.linalg.eig(model.A)
    for name in extra:
        k = model.state_index(name)
        # a mode is the extra state's when that state dominates its (scaled) eigenvector
        scale = np.maximum(np.abs(right), 1e-300)
        for i in np.flatnonzero(values.real > UNSTABLE_ABOVE):
            share = scale[k, i] ** 2 / np.sum(scale[:, i] ** 2)
            if share > 0.5:
                reasons.append(f"the linear model's {name} state (not a rigid-body state: an engine or propeller "
                               f"speed) has an unstable eigenvalue {values[i].real:+.4g} 1/s that the flight does "
                               f"not show")
    stateful = model.condition.get("stateful_fcs_components") or []
    if stateful:
        reasons.append(f"the control system has components with a state ({', '.join(stateful)}) that the linear "
                       f"model has no states for: it holds them at their trim output")
    return reasons


def freeze_states(model: LinearModel, frozen: tuple[str, ...]) -> LinearModel:
    """The model with ``frozen`` states held at their trim values (their rows and columns dropped;
    their outputs read the trim)."""
    keep = [n for n in model.state_names if n not in frozen]
    reduced = model.subsystem(keep)
    condition = dict(reduced.condition)
    condition["frozen_states"] = list(frozen)
    return LinearModel(reduced.A, reduced.B, reduced.C, reduced.D, reduced.state_names, reduced.input_names,
                       reduced.output_names, condition)


@dataclass(frozen=True)
class ReferenceCheck:
    """Whether a linear model describes a flight, and which model does where it does not."""

    replay: LinearReplay  # the model as given
    frozen_replay: LinearReplay | None  # with its extra states frozen, tried where the model fails
    # the model that describes the flight (None: neither); where the flight without inputs leaves the trim,
    # only until it does (departs_at_s): a mode whose response lasts longer has no reference
    reference: LinearModel | None
    # the flight without inputs (the baseline companion): each state's largest departure from its first
    # sample [the state's unit], and the states beyond a small perturbation (perturbation_scale)
    baseline_departure: dict[str, float] = field(default_factory=dict)
    departed: tuple[str, ...] = ()
    departure_cause: str = ""  # why it leaves the trim, where that can be told (departure_cause)
    departs_at_s: float | None = None  # when the first of ``departed`` goes beyond a small perturbation [s]

    @property
    def reference_name(self) -> str:
        if self.departed and self.reference is None:
            return LEFT_THE_TRIM
        if self.reference is None:
            return "none: the linear model does not describe the flight"
        frozen = self.reference.condition.get("frozen_states")
        name = f"linearization with {', '.join(frozen)} frozen" if frozen else "linearization"
        return name + (f" {UNTIL_DEPARTURE.format(self.departs_at_s)}" if self.departed else "")

    def to_dict(self) -> dict:
        return {"replay": self.replay.to_dict(),
                "frozen_replay": self.frozen_replay.to_dict() if self.frozen_replay is not None else None,
                "reference": self.reference_name, "baseline_departure": dict(self.baseline_departure),
                "departed": list(self.departed), "departure_cause": self.departure_cause,
                "departs_at_s": self.departs_at_s}


# how a reference that holds only until the flight without inputs leaves the trim is named
UNTIL_DEPARTURE = "until {:.3g} s, where the flight without inputs leaves the trim"


# the states whose departure in the flight without inputs matters to the modes (a heading, a position
# or the altitude over a record's few hundred feet do not move them)
DEPARTURE_STEMS = ("velocities/vt", "aero/alpha", "attitude/theta", "velocities/q", "aero/beta", "attitude/phi",
                   "velocities/p", "velocities/r")


def baseline_departure(model: LinearModel, baseline: pd.DataFrame
                       ) -> tuple[dict[str, float], tuple[str, ...], float | None]:
    """How far the flight without inputs goes from its start: each of the model's DEPARTURE_STEMS states
    the baseline logs, its largest departure from its first sample [the state's unit], the states
    whose departure is beyond a small perturbation (:func:`perturbation_scale`, the replay's own: 1 % of
    the airspeed, 1 deg, 1 deg/s), and when the first of them goes beyond it [s, the baseline's time; None:
    none does]. A linearization at the trim describes small perturbations of the trim; where the aircraft
    leaves it without any input, the inputs' response from then on is one about somewhere else."""
    time_s = baseline[TIME_COLUMN].to_numpy(dtype=float)
    departure, departed, departs_at = {}, [], None
    for name in model.state_names:
        values = _state_signal(baseline, name) if name.startswith(DEPARTURE_STEMS) else None
        if values is None:
            continue
        away = np.abs(values - values[0])
        departure[name] = float(np.max(away))
        beyond = away > perturbation_scale(model, name)
        if beyond.any():
            departed.append(name)
            first = float(time_s[np.argmax(beyond)])
            departs_at = first if departs_at is None else min(departs_at, first)
    return departure, tuple(departed), departs_at


def mean_drift_share(baseline: pd.DataFrame, column: str) -> float | None:
    """The flight without inputs' mean departure of ``column`` from its first sample over the record, as a
    share of that sample (None where the baseline does not log it or it starts at zero): where the
    aircraft drifts, a pulse's response is one about the drifted condition, on average this far off."""
    if column not in baseline.columns:
        return None
    values = baseline[column].to_numpy(dtype=float)
    return float(np.mean(values - values[0]) / values[0]) if values[0] else None


# the start of the flight without inputs its rate of leaving the trim is read over [s]
DEPARTURE_START_S = 1.0
_RATE_SHOWN = {"fps": (1.0, "ft/s^2"), "rad": (math.degrees(1.0), "deg/s"), "rad_sec": (math.degrees(1.0), "deg/s^2")}


def departure_cause(model: LinearModel, baseline: pd.DataFrame, departed: tuple[str, ...]) -> str:
    """Why the flight without inputs leaves the trim (``departed``: its states beyond a small perturbation),
    from the baseline and the model. At the rate each departed state changes over the first
    DEPARTURE_START_S (a quadratic through those samples), held for the record, it would leave by more
    than a small perturbation: the trim is not the flight's start (the stock T38 at 9100 ft, mach 0.71:
    +0.23 ft/s^2 of airspeed from the first frame, against the trim's 1e-5, its engines giving 1630 lbf
    each in flight and 1589 at the trim). An unstable mode of the model doubling within the record grows the trim's residual into the
    departure. With neither, the model leaves out what takes the aircraft away (a slow state, a
    nonlinearity: the stock Concorde loses 75 ft/s in 200 s from no rate at the start, with every mode
    of its linearization stable)."""
    time_s = baseline[TIME_COLUMN].to_numpy(dtype=float) - float(baseline[TIME_COLUMN].iloc[0])
    record_s = float(time_s[-1])
    start = time_s <= DEPARTURE_START_S
    from_start = []
    for name in departed if np.count_nonzero(start) >= 3 else ():  # a quadratic needs three samples
        values = _state_signal(baseline, name)
        if values is None:
            continue
        rate = float(np.polynomial.polynomial.polyfit(time_s[start], values[start], 2)[1])
        if abs(rate) * record_s > perturbation_scale(model, name):
            factor, rate_unit = _RATE_SHOWN[name.rsplit("-", 1)[1]]
            from_start.append(f"{name} {factor * rate:+.3g} {rate_unit}")
    causes = []
    if from_start:
        causes.append(f"it leaves from the first frame ({', '.join(from_start)} over the first {DEPARTURE_START_S:g} s, "
                      f"beyond a small perturbation within the record's {record_s:.0f} s at that rate): the trim is "
                      f"not the flight's start (a state the trim settles otherwise than the flight does: an engine's "
                      f"thrust, a control system's integrator)")
    growing = sorted((m for m in classify_modes(model).modes
                      if m.time_to_double_s is not None and m.time_to_double_s < record_s), key=lambda m: m.time_to_double_s)
    if growing:
        shown = ", ".join(f"{m.name} (time to double {m.time_to_double_s:.3g} s)" for m in growing)
        causes.append(f"the linearization has modes that double within the record, {shown}: they grow the trim's "
                      f"small residual into the departure")
    if not causes:
        causes.append("it has no rate of leaving at the start and the linearization no unstable mode within the "
                      "record: what takes it away is something the linearization leaves out (a slow state, a "
                      "nonlinearity)")
    return "; ".join(causes)


def describe_departure(departure: dict[str, float], departed: tuple[str, ...], cause: str = "",
                       departs_at_s: float | None = None) -> str:
    """Why a flight that leaves its trim without inputs has no reference from ``departs_at_s`` on (and why it
    leaves, ``cause``)."""
    shown = ", ".join(f"{n} {math.degrees(departure[n]):.3g} deg" if n.rsplit("-", 1)[1] in ("rad", "rad_sec")
                      else f"{n} {departure[n]:.4g} {n.rsplit('-', 1)[1]}" for n in departed)
    when = f" from {departs_at_s:.3g} s" if departs_at_s is not None else ""
    return (f"the flight without inputs (the baseline companion) leaves the trim by more than a small perturbation"
            f"{when} ({shown}; 1 % of the airspeed, 1 deg or 1 deg/s is one): the trim is not an equilibrium the "
            f"aircraft holds, and the linearization there does not describe the condition a response lasting "
            f"past that was flown about" + (f"; why: {cause}" if cause else ""))


def check_linear_model(model: LinearModel, trace: pd.DataFrame, outputs: dict[str, str],
                       baseline: pd.DataFrame | None = None) -> ReferenceCheck:
    """Replay ``model`` on the trace; where it does not describe the flight and has states beyond the
    rigid body's, replay it with those frozen too. The reference is the first that describes the flight;
    where the flight without inputs (``baseline``) leaves the trim (:func:`baseline_departure`), only until
    it does."""
    replay = replay_linear_model(model, trace, outputs)
    departure, departed, departs_at = baseline_departure(model, baseline) if baseline is not None else ({}, (), None)
    cause = departure_cause(model, baseline, departed) if departed else ""
    if departed:
        replay = replace(replay, reasons=replay.reasons + (describe_departure(departure, departed, cause, departs_at),))
    found = {"baseline_departure": departure, "departed": departed, "departure_cause": cause, "departs_at_s": departs_at}
    if replay.describes_flight:
        return ReferenceCheck(replay, None, model, **found)
    if not replay.extra_states:
        return ReferenceCheck(replay, None, None, **found)
    frozen = freeze_states(model, replay.extra_states)
    frozen_replay = replay_linear_model(frozen, trace, outputs)
    if frozen_replay.describes_flight:
        listed = ", ".join(replay.extra_states)
        fractions = ", ".join(f"{n} {format_fraction(f)}" for n, f in frozen_replay.fit_fraction.items())
        replay = replace(replay, reasons=replay.reasons + (
            (f"with {listed} frozen at trim the linear model reproduces the trace ({fractions}): the linearization "
            f"of {listed} is what fails"),))
    return ReferenceCheck(replay, frozen_replay, frozen if frozen_replay.describes_flight else None, **found)
