"""Fly a scenario: initial condition, trim, inputs, events and stop conditions, step by step.

Everything the run produces goes to its run directory as it flies: the trace in complete chunks
(``trace.parts/``, merged into ``trace.parquet`` at the end), ``run.json`` at the start and at the
end, and the plot. A run that ends early -- divergence, an exception, Ctrl-C or SIGTERM -- still
leaves its trace up to that point and a ``run.json`` saying why.
"""

from __future__ import annotations

import math
import shutil
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import jsbsim
import pandas as pd

from aircraft import list_aircraft_tables, load_aircraft_table
from runner.fdm import AircraftModel, create_fdm, resolve_aircraft
from runner.inputs import input_offset
from runner.plots import plot_run
from runner.run_record import EventRecord, RunRecord
from runner.scenario import INTEGRATOR_CODES, InputSignal, Scenario, validate_properties
from runner.trace_writer import TraceWriter, read_trace
from runner.trim import TRIM_MODE_NAMES, start_engines, trim_fdm
from sortie import __version__
from sortie.errors import ScenarioError

DEFAULT_SIGNALS = (
    "fcs/elevator-cmd-norm", "fcs/pitch-trim-cmd-norm", "fcs/aileron-cmd-norm", "fcs/rudder-cmd-norm",
    "fcs/throttle-cmd-norm",
    "fcs/elevator-pos-deg", "fcs/aileron-pos-deg", "fcs/left-aileron-pos-deg", "fcs/rudder-pos-deg",
    "velocities/mach", "velocities/vt-fps", "aero/alpha-deg", "aero/beta-deg",
    "velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec",
    "attitude/phi-deg", "attitude/theta-deg", "attitude/psi-deg", "flight-path/gamma-deg",
    "position/h-sl-ft", "position/h-agl-ft",
    "position/distance-from-start-lat-mt", "position/distance-from-start-lon-mt",
)
INTEGRATOR_PROPERTIES = {
    "rotational": "simulation/integrator/rate/rotational",
    "translational": "simulation/integrator/rate/translational",
    "rotational_position": "simulation/integrator/position/rotational",
    "translational_position": "simulation/integrator/position/translational",
}
SURFACE_TRIMS = {"elevator": "fcs/pitch-trim-cmd-norm", "aileron": "fcs/roll-trim-cmd-norm", "rudder": "fcs/yaw-trim-cmd-norm"}
MAX_ALTITUDE_FT = 1.0e6  # beyond this the state is taken as diverged


class Interrupted(Exception):
    """Raised inside the step loop when SIGINT or SIGTERM arrives."""


@dataclass(frozen=True)
class RunResult:
    """What a finished (or stopped) run left in its directory."""

    run_dir: Path
    record: RunRecord
    trace: pd.DataFrame


def check_scenario(scenario: Scenario) -> None:
    """Check a scenario against its aircraft without flying it (properties, degree inputs).

    Raises
    ------
    ScenarioError, ModelError
        What is wrong, naming the file, key and value.
    """
    model = resolve_aircraft(scenario.aircraft)
    validate_properties(scenario, _catalogue(create_fdm(model, scenario.rate_hz)))
    _surface_maps(model, scenario)


def run_scenario(
    scenario: Scenario,
    out_dir: Path | str = "runs",
    on_progress: Callable[[float, float], None] | None = None,
) -> RunResult:
    """Fly ``scenario`` and write its run directory ``out_dir/<scenario name>``.

    Parameters
    ----------
    scenario
        A validated scenario.
    out_dir
        Parent folder of the run directory.
    on_progress
        Called about ten times per simulated second with (simulated time [s], duration [s]).

    Raises
    ------
    ScenarioError
        The scenario names a property the aircraft does not have, or asks for something the
        aircraft cannot do (degree amplitudes on a stock model); nothing has run.
    """
    model = resolve_aircraft(scenario.aircraft)
    fdm = create_fdm(model, scenario.rate_hz)
    catalogue = _catalogue(fdm)
    validate_properties(scenario, catalogue)
    signals = _logged_signals(scenario, catalogue)
    surface_maps = _surface_maps(model, scenario)

    run_dir = Path(out_dir) / scenario.name
    run_dir.mkdir(parents=True, exist_ok=True)
    for stale in ("trace.parquet", "run.json", "plot.png"):  # a rerun replaces the previous run
        (run_dir / stale).unlink(missing_ok=True)
    shutil.rmtree(run_dir / "trace.parts", ignore_errors=True)
    record = RunRecord(
        scenario_name=scenario.name,
        scenario_path=str(scenario.source_path) if scenario.source_path else None,
        scenario_hash=scenario.scenario_hash(),
        scenario=scenario.to_dict(),
        aircraft=model.name,
        aircraft_file=str(model.xml_path),
        aircraft_hash=model.file_hash(),
        jsbsim_version=jsbsim.__version__,
        sortie_version=__version__,
        started_utc=datetime.now(timezone.utc).isoformat(timespec="seconds"),
    )
    record.write(run_dir)
    started = time.perf_counter()
    previous_handler = signal.signal(signal.SIGTERM, _raise_interrupted)
    try:
        with TraceWriter(run_dir, ("time_s",) + signals) as writer:
            _fly(fdm, scenario, model, signals, surface_maps, writer, record, run_dir, on_progress)
    except (Interrupted, KeyboardInterrupt):
        record.status, record.stop_reason = "interrupted", f"interrupted at t = {fdm.get_sim_time():.3f} s"
    except ScenarioError:
        raise
    except Exception as exc:  # the run failed: keep what it had and say why
        record.status, record.stop_reason = "failed", f"error: {type(exc).__name__}: {exc}"
    finally:
        signal.signal(signal.SIGTERM, previous_handler)
        record.end_time_s = fdm.get_sim_time()
        record.wall_time_s = time.perf_counter() - started
        record.write(run_dir)
    trace = read_trace(run_dir)
    plot_run(trace, f"{scenario.name} ({model.name})", run_dir / "plot.png",
             [(e.name, e.time_s) for e in record.events])
    return RunResult(run_dir=run_dir, record=record, trace=trace)


def _fly(fdm, scenario: Scenario, model: AircraftModel, signals, surface_maps, writer, record, run_dir, on_progress) -> None:
    _apply_initial_condition(fdm, scenario, model)
    mode = TRIM_MODE_NAMES[scenario.trim]
    condition = f"the initial condition of {scenario.source_path or scenario.name}"
    record.trim = trim_fdm(fdm, mode, model.name, condition).to_dict()
    t0 = fdm.get_sim_time()  # run_ic does not reset time: scenario time counts from the trim
    record.events.append(EventRecord("trim", 0.0, scenario.trim))
    record.write(run_dir)

    nodes = [fdm.get_property_manager().get_node(name) for name in signals]
    alpha = fdm.get_property_manager().get_node("aero/alpha-deg")
    rates = [fdm.get_property_manager().get_node(f"velocities/{a}-rad_sec") for a in "pqr"]
    agl = fdm.get_property_manager().get_node("position/h-agl-ft")
    alpha_range = scenario.stop.alpha_range_deg or _model_alpha_range_deg(fdm)
    inputs = [_ActiveInput(s, fdm, surface_maps) for s in scenario.inputs]
    by_name = {i.signal.name: i for i in inputs}
    pending = list(scenario.events)

    steps = round(scenario.duration_s * scenario.rate_hz)
    log_every = round(scenario.rate_hz / scenario.log.rate_hz)
    progress_every = max(1, round(scenario.rate_hz / 10))
    dt = 1.0 / scenario.rate_hz
    stop = ""
    for step in range(steps + 1):
        t = step * dt
        for event in list(pending):
            if (event.at_s is not None and t >= event.at_s - 1e-9) or (
                event.when is not None and event.when.evaluate(fdm[event.when.property])
            ):
                pending.remove(event)
                for prop, value in event.set_properties.items():
                    fdm[prop] = value
                for name in event.start_inputs:
                    by_name[name].start_s = t
                record.events.append(EventRecord(event.name, t, event.when.text if event.when else ""))
                if event.end_run:
                    stop = f"event: {event.name}"
        for active in inputs:
            active.apply(t)
        if step % log_every == 0:
            writer.append([t] + [node.get_double_value() for node in nodes])
            stop = stop or _stop_reason(scenario, alpha, alpha_range, rates, agl)
        if stop:
            break
        if step == steps:
            stop = "end time"
            break
        fdm.run()
        if on_progress is not None and step % progress_every == 0:
            on_progress(fdm.get_sim_time() - t0, scenario.duration_s)
    record.status = "completed" if stop == "end time" else "stopped"
    record.stop_reason = stop


def _stop_reason(scenario: Scenario, alpha, alpha_range, rates, agl) -> str:
    alpha_deg = alpha.get_double_value()
    if scenario.stop.divergence:
        if math.isnan(alpha_deg) or any(math.isnan(r.get_double_value()) for r in rates):
            return "divergence: NaN in the state"
        fastest = max(abs(r.get_double_value()) for r in rates)
        if fastest > scenario.stop.max_rate_rad_s:
            return f"divergence: body rate {fastest:.2f} rad/s > {scenario.stop.max_rate_rad_s:g} rad/s"
    if alpha_range is not None and not alpha_range[0] <= alpha_deg <= alpha_range[1]:
        return f"alpha out of range: {alpha_deg:.2f} deg outside {alpha_range[0]:g}..{alpha_range[1]:g} deg"
    if scenario.stop.ground_contact and agl.get_double_value() <= 0.0 and scenario.trim != "ground":
        return "ground contact"
    return ""


class _ActiveInput:
    """One input signal, added on top of the trimmed value of its target property."""

    def __init__(self, signal_: InputSignal, fdm, surface_maps) -> None:
        self.signal = signal_
        self.start_s = signal_.start_s
        self.node = fdm.get_property_manager().get_node(signal_.target)
        self.base = self.node.get_double_value()
        self.to_command = None
        if signal_.unit == "deg":
            deflection_map = surface_maps[signal_.channel]
            trimmed_total = self.base + fdm[SURFACE_TRIMS[signal_.channel]]
            trimmed_deg = deflection_map.to_deg(trimmed_total)
            self.to_command = lambda offset_deg: deflection_map.to_command(trimmed_deg + offset_deg) - trimmed_total

    def apply(self, t: float) -> None:
        if self.start_s is None or t < self.start_s:
            return
        offset = input_offset(self.signal, t - self.start_s)
        if self.to_command is not None:
            offset = self.to_command(offset)
        self.node.set_double_value(self.base + offset)


@dataclass(frozen=True)
class _DeflectionMap:
    """A sortie model's command-to-surface map: linear on each side, command +-1 -> the given angles."""

    at_minus_one_deg: float
    at_plus_one_deg: float

    def to_deg(self, command: float) -> float:
        return command * self.at_plus_one_deg if command >= 0 else -command * self.at_minus_one_deg

    def to_command(self, deflection_deg: float) -> float:
        if deflection_deg * self.at_plus_one_deg >= 0:
            return deflection_deg / self.at_plus_one_deg
        return -deflection_deg / self.at_minus_one_deg


def _surface_maps(model: AircraftModel, scenario: Scenario) -> dict[str, _DeflectionMap]:
    needs_deg = [s for s in scenario.inputs if s.unit == "deg"]
    if not needs_deg:
        return {}
    if model.origin != "sortie" or model.name not in list_aircraft_tables():
        raise ScenarioError(
            f"{scenario.source_path or scenario.name}: inputs[{needs_deg[0].name}] uses amplitude_deg, but "
            f"{model.name} is a stock JSBSim model whose command-to-deflection map sortie does not know; "
            f"use amplitude_norm (normalised command)"
        )
    controls = load_aircraft_table(model.name).data["controls"]
    return {
        surface: _DeflectionMap(*controls[surface]["deflection_at_full_command_deg"])
        for surface in ("elevator", "aileron", "rudder")
    }


def _apply_initial_condition(fdm, scenario: Scenario, model: AircraftModel) -> None:
    ic = scenario.initial
    for key, name in scenario.integrators.items():
        fdm[INTEGRATOR_PROPERTIES[key]] = INTEGRATOR_CODES[name]
    # position first: changing latitude after the speed re-derives the speed from the new altitude
    fdm["ic/lat-geod-deg"] = ic.latitude_deg
    fdm["ic/long-gc-deg"] = ic.longitude_deg
    fdm["ic/h-sl-ft"] = ic.altitude_ft
    fdm["ic/psi-true-deg"] = ic.heading_deg
    fdm["ic/gamma-deg"] = ic.gamma_deg
    if ic.mach is not None:
        fdm["ic/mach"] = ic.mach
    else:
        fdm["ic/vt-fps"] = ic.vt_fps
    if ic.cg_shift_x_in:
        # CG aft by dx is, for the aerodynamic moments, the reference point forward by dx
        fdm["metrics/aero-rp-x-in"] = fdm["metrics/aero-rp-x-in"] - ic.cg_shift_x_in
    if ic.thrust_scale != 1.0:
        if model.origin != "sortie":
            raise ScenarioError(f"{scenario.source_path}: initial.thrust_scale: only sortie models have propulsion/thrust-scale")
        fdm["propulsion/thrust-scale"] = ic.thrust_scale
    if ic.mass_scale != 1.0:
        raise ScenarioError(f"{scenario.source_path}: initial.mass_scale: not supported yet (value {ic.mass_scale})")
    for prop, value in ic.properties.items():
        fdm[prop] = value
    start_engines(fdm)
    fdm.run_ic()


def _model_alpha_range_deg(fdm) -> tuple[float, float] | None:
    """The model's declared angle-of-attack range (JSBSim's ``<alphalimits>``), if it has one."""
    low, high = (math.degrees(fdm[f"aero/alpha-{end}-rad"]) for end in ("min", "max"))
    return (low, high) if high > low else None


def _logged_signals(scenario: Scenario, catalogue: set[str]) -> tuple[str, ...]:
    if scenario.log.signals:
        return scenario.log.signals
    chosen = [s for s in DEFAULT_SIGNALS if s in catalogue]
    return tuple(dict.fromkeys(chosen + list(scenario.log.extra_signals)))


def _catalogue(fdm) -> set[str]:
    return {entry.split(" ")[0] for entry in fdm.get_property_catalog()}


def _raise_interrupted(signum, frame) -> None:
    raise Interrupted(signal.Signals(signum).name)
