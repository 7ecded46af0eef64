"""JSBSim's linear model (``FGLinearization``) of an aircraft trimmed at a scenario's condition."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path
from typing import Any

import jsbsim
import numpy as np

from sortie.analysis.linear_model import LinearModel
from sortie.errors import AnalysisError
from sortie.provenance import Provenance
from sortie.runner.flight.fdm import AircraftModel, captured_native_output
from sortie.runner.flight.loop import apply_initial_condition
from sortie.runner.flight.plan import plan_flight
from sortie.runner.flight.stores import load_stores
from sortie.runner.flight.trim import TrimResult, trim_fdm
from sortie.runner.scenario.model import CHANNEL_TARGETS, Scenario

# FGLinearization's state and input names -> (the JSBSim property each is, the unit it reports).
# The states are FGStateSpace's: body rates, geocentric latitude and longitude, altitude above
# sea level; the inputs are the normalised pilot commands. The outputs are the states (C = I).
PROPERTY_OF = {
    "Vt": ("velocities/vt-fps", "ft/s"),
    "Alpha": ("aero/alpha-rad", "rad"),
    "Theta": ("attitude/theta-rad", "rad"),
    "Q": ("velocities/q-rad_sec", "rad/s"),
    "Beta": ("aero/beta-rad", "rad"),
    "Phi": ("attitude/phi-rad", "rad"),
    "P": ("velocities/p-rad_sec", "rad/s"),
    "Psi": ("attitude/psi-rad", "rad"),
    "R": ("velocities/r-rad_sec", "rad/s"),
    "Latitude": ("position/lat-gc-rad", "rad"),
    "Longitude": ("position/long-gc-rad", "rad"),
    "Alt": ("position/h-sl-ft", "ft"),
    "ThtlCmd": (CHANNEL_TARGETS["throttle"], "norm"),
    "DaCmd": (CHANNEL_TARGETS["aileron"], "norm"),
    "DeCmd": (CHANNEL_TARGETS["elevator"], "norm"),
    "DrCmd": (CHANNEL_TARGETS["rudder"], "norm"),
}


# Flight-control components that hold a state (a filter's or integrator's memory, an actuator's
# lag and rate limit). FGLinearization's state vector is the rigid body's (and the engines'): it
# has no states for these, so feedback through them is not in its modes as it is in flight.
STATEFUL_COMPONENTS = ("actuator", "lag_filter", "lead_lag_filter", "washout_filter", "second_order_filter",
                       "integrator", "pid")
_SYSTEM_SECTIONS = ("flight_control", "autopilot", "system")


def stateful_fcs_components(xml_path: Path) -> tuple[str, ...]:
    """The aircraft's control-system components with a state, as "<kind> <name>", from its XML and
    the system files it names (``Systems/<file>.xml``); a file that does not parse is skipped."""
    found, files = [], [xml_path]
    for path in files:
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError):
            continue
        sections = [root] if root.tag in _SYSTEM_SECTIONS else [e for t in _SYSTEM_SECTIONS for e in root.iter(t)]
        for section in sections:
            if section.get("file") and section is not root:
                named = [c for c in (xml_path.parent / "Systems" / f"{section.get('file')}.xml",
                                     xml_path.parent / f"{section.get('file')}.xml") if c.is_file()][:1]
                files += [c for c in named if c not in files]  # each file once, whatever names it
            found += [f"{e.tag} {e.get('name', '?')}" for kind in STATEFUL_COMPONENTS for e in section.iter(kind)]
    return tuple(dict.fromkeys(found))


def trim_scenario(scenario: Scenario) -> tuple[jsbsim.FGFDMExec, AircraftModel, TrimResult]:
    """The scenario's aircraft trimmed at its initial condition as a run trims it (with its stores).

    Returns the trimmed JSBSim instance, the aircraft model and the trim result; raises
    ``ModelError`` (the aircraft does not load), ``ScenarioError`` (the scenario does not fit it) or
    ``TrimError`` (no trim) as :func:`linearize_scenario`.
    """
    plan = plan_flight(scenario)
    fdm, model = plan.fdm, plan.model
    apply_initial_condition(fdm, scenario, model)
    load_stores(fdm, plan.store_plans)  # trimmed as it flies: carrying its stores
    trim = trim_fdm(fdm, scenario.trim, model.name, f"the initial condition of {scenario.source_path or scenario.name}",
                    scenario.initial.refine_with)
    return fdm, model, trim


def linearize_scenario(scenario: Scenario) -> LinearModel:
    """Trim the scenario's aircraft at its initial condition and take JSBSim's linear model.

    Parameters
    ----------
    scenario
        A validated scenario; its aircraft, integration rate, initial condition and trim mode
        are used (inputs and events are not).

    Returns
    -------
    LinearModel
        States, inputs and outputs named by JSBSim property; ``condition`` holds the trim
        result, the scenario's name and hash, the aircraft's file hash and the versions.

    Raises
    ------
    ModelError
        The aircraft is unknown or does not load.
    ScenarioError
        The scenario names what the aircraft does not have (:func:`~sortie.runner.flight.plan.plan_flight`).
    TrimError
        No trim at the scenario's condition.
    AnalysisError
        JSBSim's linearization failed.
    """
    fdm, model, trim = trim_scenario(scenario)
    condition = {
        "scenario_name": scenario.name,
        "scenario_path": str(scenario.source_path) if scenario.source_path else None,
        "aircraft": model.name,
        "aircraft_file": str(model.xml_path),
        "provenance": Provenance.capture(scenario.scenario_hash(), model.file_hash()).to_dict(),
        "rate_hz": scenario.rate_hz,
        "trim": trim.to_dict(),
        "stateful_fcs_components": list(stateful_fcs_components(model.xml_path)),
    }
    model = linearize_fdm(fdm, condition)
    model.condition["redifferentiated_columns"] = {"steps": {s: step for s, (_, step, _) in COLUMN_STEPS.items()},
                                                   "columns": redifferentiated_columns(fdm)}
    return model


# Each rigid-body state whose column of A the runner differentiates again: the initial-condition
# property it is stepped in, the step, and the initial-condition angles held while it is set (as
# JSBSim's FGStateSpace holds them). The airspeed's step is a thousand times JSBSim's 1e-4 ft/s, so the
# engine's settled thrust (to 1e-4 lbf) moves by far more than its tolerance over it (the stock c172p at
# 86.82 kt: its column the same to 7 digits at 1e-4 and 0.1 ft/s); the angles' and rates' steps, 1e-3
# rad and rad/s, are ten times JSBSim's: a nonlinear term's share over them is ~1e-6 of the slope
COLUMN_STEPS = {
    "velocities/vt-fps": ("ic/vt-fps", 0.1, ()),
    "aero/alpha-rad": ("ic/alpha-rad", 1e-3, ("ic/beta-rad", "ic/psi-true-rad", "ic/theta-rad")),
    "velocities/q-rad_sec": ("ic/q-rad_sec", 1e-3, ()),
    "aero/beta-rad": ("ic/beta-rad", 1e-3, ("ic/psi-true-rad",)),
    "velocities/p-rad_sec": ("ic/p-rad_sec", 1e-3, ()),
    "velocities/r-rad_sec": ("ic/r-rad_sec", 1e-3, ()),
}
# each rigid-body state's derivative as JSBSim's FGStateSpace reads it (Vt's from u, v, w and their rates)
_DERIVATIVE_OF = {"aero/alpha-rad": "aero/alphadot-rad_sec", "velocities/q-rad_sec": "accelerations/qdot-rad_sec2",
                  "aero/beta-rad": "aero/betadot-rad_sec", "velocities/p-rad_sec": "accelerations/pdot-rad_sec2",
                  "velocities/r-rad_sec": "accelerations/rdot-rad_sec2"}


def redifferentiated_columns(fdm: jsbsim.FGFDMExec) -> dict[str, dict[str, float]]:
    """Each rigid-body state's column of A (the derivative of each rigid-body rate with respect to it),
    by central differences of ``fdm`` about its initial condition (its trim) over COLUMN_STEPS, each side
    re-initialised and settled until the state's rates stop changing (:func:`_settle`), divided by the
    state's change as flown; the initial condition is restored (and settled) afterwards.

    JSBSim's own columns come from settlings that stop after one or two passes, which leaves two
    things unconverged (docs/identification.md): the engine's thrust (the stock c172p at 86.82 kt,
    7200 ft: -0.0585 1/s in d(vt)/dt where this gives -0.0517) and, where the lift depends on the rate
    of the angle of attack (CLadot), the loop alphadot -> lift -> alphadot (the stock f15 at 13400 ft,
    mach 0.575: d(alphadot)/dq 1.064 where this gives 1.000, its short period 2.81 rad/s against 2.72)."""
    columns = {}
    for state, (prop, step, held) in COLUMN_STEPS.items():
        trim = {name: fdm[name] for name in (prop, *held)}
        sides = []
        try:
            for sign in (1.0, -1.0):
                fdm[prop] = trim[prop] + sign * step
                for name in held:
                    fdm[name] = trim[name]
                _settle(fdm)
                sides.append((fdm[state], _rigid_body_rates(fdm)))
        finally:
            for name, value in trim.items():
                fdm[name] = value
        (above, rates_above), (below, rates_below) = sides
        if above != below:  # a state the initial condition did not move has no column to give
            columns[state] = {row: (rates_above[row] - rates_below[row]) / (above - below) for row in rates_above}
    _settle(fdm)
    return columns


def _rigid_body_rates(fdm: jsbsim.FGFDMExec) -> dict[str, float]:
    """The rigid-body states' rates of the settled ``fdm``, as FGStateSpace reads them."""
    vtdot = sum(fdm[f"velocities/{c}-fps"] * fdm[f"accelerations/{c}dot-ft_sec2"] for c in "uvw")
    return {"velocities/vt-fps": vtdot / fdm["velocities/vt-fps"]} | {s: fdm[r] for s, r in _DERIVATIVE_OF.items()}


def _settle(fdm: jsbsim.FGFDMExec, passes: int = 1000) -> None:
    """Re-initialise from the initial condition and settle the engines as FGStateSpace does after each
    state step (``GetSteadyState``, then the models run with the integration suspended), but until the
    rigid body's rates stop changing: FGStateSpace stops once the sum of all its states is unchanged to
    machine epsilon, after one or two passes as a rule, with the thrust unconverged by up to ~1e-4 lbf
    and a lift that depends on alphadot read with the alphadot of the pass before."""
    dt = fdm.get_delta_t()
    with captured_native_output():
        fdm.run_ic()
        propulsion = fdm.get_propulsion()
        for k in range(propulsion.get_num_engines()):
            propulsion.get_engine(k).init_running()
        last = None
        for _ in range(passes):
            propulsion.get_steady_state()
            fdm.set_trim_status(True)
            fdm.suspend_integration()
            fdm.run()
            fdm.set_trim_status(False)
            fdm.resume_integration()
            now = tuple(_rigid_body_rates(fdm).values())
            if now == last:
                break
            last = now
    fdm.set_dt(dt)


def linearize_fdm(fdm: jsbsim.FGFDMExec, condition: dict[str, Any] | None = None) -> LinearModel:
    """JSBSim's linear model of ``fdm`` about its current (trimmed) state.

    ``FGLinearization`` sets the time step to zero while it perturbs the states; the step is
    restored afterwards and the state is left as it was, so the instance can fly on.

    Parameters
    ----------
    fdm
        A loaded, initialised instance, normally trimmed.
    condition
        Recorded in the model's ``condition`` (with the linearization's trim vectors and versions).

    Raises
    ------
    AnalysisError
        JSBSim's linearization failed or returned non-finite matrices.
    """
    dt = fdm.get_delta_t()
    try:
        with captured_native_output() as jsbsim_words:
            linearization = jsbsim.FGLinearization(fdm)
            A, B = np.array(linearization.system_matrix), np.array(linearization.input_matrix)
            C, D = np.array(linearization.output_matrix), np.array(linearization.feedforward_matrix)
            x_names, x_units = tuple(linearization.x_names), tuple(linearization.x_units)
            u_names, u_units = tuple(linearization.u_names), tuple(linearization.u_units)
            y_names, y_units = tuple(linearization.y_names), tuple(linearization.y_units)
            x0, u0 = np.array(linearization.x0), np.array(linearization.u0)
    except RuntimeError as exc:
        raise AnalysisError(f"JSBSim's linearization failed: {exc}") from None
    finally:
        fdm.set_dt(dt)
    states, inputs, outputs = (_property_names(n, u) for n, u in ((x_names, x_units), (u_names, u_units),
                                                                    (y_names, y_units)))
    record = dict(condition or {})
    record.update({
        "x0": dict(zip(states, x0.tolist())),
        "u0": dict(zip(inputs, u0.tolist())),
        "linearization": "jsbsim.FGLinearization",
        "jsbsim_names": {"states": list(x_names), "inputs": list(u_names), "outputs": list(y_names)},
    })
    if jsbsim_words and jsbsim_words[0].strip():
        record["jsbsim_output"] = jsbsim_words[0]
    try:
        return LinearModel(A=A, B=B, C=C, D=D, state_names=states, input_names=inputs, output_names=outputs,
                           condition=record)
    except AnalysisError as exc:
        raise AnalysisError(f"JSBSim's linearization gave an unusable model: {exc}") from None


def _property_names(names: tuple[str, ...], units: tuple[str, ...]) -> tuple[str, ...]:
    """Property names for FGLinearization's names; a name not known (or in another unit) is kept."""
    out = []
    for name, unit in zip(names, units):
        prop, expected_unit = PROPERTY_OF.get(name, (None, None))
        out.append(prop if prop is not None and unit == expected_unit else name)
    return tuple(out)


def linearize_trim_neighbours(scenario: Scenario, fractions: tuple[float, ...]) -> tuple[str, list[LinearModel]]:
    """The scenario linearized at trims with its airspeed (``vt_fps``, else ``mach``) scaled by
    ``1 + f`` for each of ``fractions``, to tell whether the linearization is smooth in its trim point
    (:mod:`sortie.analysis.reference_reliability`). Returns what was stepped and the models; raises as
    :func:`linearize_scenario` (``AnalysisError`` where the scenario gives no airspeed to step)."""
    initial = scenario.initial
    key = "vt_fps" if initial.vt_fps is not None else "mach" if initial.mach is not None else None
    if key is None:
        raise AnalysisError("the scenario gives its state by velocity_ned_fps, not an airspeed to step the trim in")
    models = [linearize_scenario(replace(scenario, initial=replace(initial, **{key: getattr(initial, key) * (1 + f)})))
              for f in fractions]
    return key, models
