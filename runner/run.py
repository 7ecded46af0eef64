"""Fly a scenario: initial condition, trim, inputs, events and stop conditions, step by step.

Everything the run produces goes to its run directory as it flies: the trace in complete chunks
(``trace.parts/``, merged into ``trace.parquet`` at the end), ``run.json`` at the start and at the
end, and the plot. A run that ends early -- divergence, an exception, Ctrl-C or SIGTERM -- still
leaves its trace up to that point and a ``run.json`` saying why.
"""

from __future__ import annotations

import math
import operator
import shutil
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from datetime import datetime, timezone
from pathlib import Path

import jsbsim
import pandas as pd

from aircraft import BALLAST_WEIGHT_PROPERTY, list_aircraft_tables, load_aircraft_table
from aircraft.table import CONTROL_SURFACES, DeflectionMap
from runner.contacts import Contact, model_contacts
from runner.controllers import ActiveController
from runner.field_performance import check_field_performance, field_signals, report_field_performance
from runner.fdm import INTEGRATOR_PROPERTIES, AircraftModel, create_fdm, resolve_aircraft
from runner.inputs import input_offset
from runner.plots import plot_run
from runner.run_record import EventRecord, RunRecord
from runner.scenario import INTEGRATOR_CODES, InputSignal, Scenario, validate_properties
from runner.store_plot import plot_stores
from runner.stores import STORES_DIR, open_stores, plan_stores
from runner.trace_writer import TraceWriter, read_trace
from runner.trim import THRUST_SCALE_PROPERTY, TRIM_MODE_NAMES, start_engines, trim_fdm
from sortie import __version__
from sortie.errors import ScenarioError, SortieError

# Logged when a scenario gives no list: what the run plot and the mode analysis use. Where a
# group lists alternatives, the first the model has is taken.
DEFAULT_SIGNAL_CHOICES = (
    ("fcs/elevator-cmd-norm",), ("fcs/pitch-trim-cmd-norm",), ("fcs/aileron-cmd-norm",),
    ("fcs/rudder-cmd-norm",), ("fcs/throttle-cmd-norm",),
    ("fcs/elevator-pos-deg",), ("fcs/aileron-pos-deg", "fcs/aileron-pos-rad", "fcs/left-aileron-pos-deg"),
    ("fcs/rudder-pos-deg",),
    *((name,) for name in (
        "velocities/mach", "velocities/vt-fps", "aero/alpha-deg", "aero/beta-deg",
        "velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec",
        "attitude/phi-deg", "attitude/theta-deg", "attitude/psi-deg", "flight-path/gamma-deg",
        "position/h-sl-ft", "position/h-agl-ft",
        "position/distance-from-start-lat-mt", "position/distance-from-start-lon-mt",
    )),
)
SURFACE_TRIMS = {"elevator": "fcs/pitch-trim-cmd-norm", "aileron": "fcs/roll-trim-cmd-norm", "rudder": "fcs/yaw-trim-cmd-norm"}
M2_PER_FT2 = 0.09290304
BASELINE_RUN_NAME = "baseline"  # the companion run's folder inside the run directory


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
    catalogue = catalogue_of(create_fdm(model, scenario.rate_hz))
    validate_properties(scenario, catalogue)
    _check_overrides(model, scenario, catalogue)
    _surface_maps(model, scenario)
    plan_stores(scenario, model)
    if scenario.field_performance is not None:
        check_field_performance(scenario, model)


def run_scenario(
    scenario: Scenario,
    out_dir: Path | str = "runs",
    on_progress: Callable[[float, float], None] | None = None,
    plot: bool = True,
    sink=None,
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
    plot
        Draw ``plot.png`` (the slowest part of a short run: about 1 s).
    sink
        Also send the run there as it flies (a :class:`runner.rerun_sink.RerunSink`: ``start``,
        ``append``, ``event``, ``close``); closed when the run ends, however it ends. Without
        one the step loop is unchanged.

    Raises
    ------
    ScenarioError
        The scenario names a property the aircraft does not have, or asks for something the
        aircraft cannot do (degree amplitudes on a stock model); nothing has run.
    """
    model = resolve_aircraft(scenario.aircraft)
    fdm = create_fdm(model, scenario.rate_hz)
    catalogue = catalogue_of(fdm)
    validate_properties(scenario, catalogue)
    _check_overrides(model, scenario, catalogue)
    signals = _logged_signals(scenario, catalogue)
    if scenario.field_performance is not None:
        check_field_performance(scenario, model)
        signals = tuple(dict.fromkeys(signals + field_signals(model)))
    surface_maps = _surface_maps(model, scenario)
    store_plans = plan_stores(scenario, model)

    record = new_run_record(scenario.name, scenario.source_path, scenario.scenario_hash(), scenario.to_dict(), model)
    clock = _ScenarioClock(fdm)

    def fly(writer: TraceWriter, run_dir: Path) -> None:
        with open_stores(store_plans, fdm, scenario, run_dir, record, sink) as stores:
            _fly(fdm, scenario, model, signals, surface_maps, writer, record, run_dir, clock, on_progress, stores)

    result = record_run(Path(out_dir) / scenario.name, record, signals, fly, clock.time_s,
                        f"{scenario.name} ({model.name})" if plot else None, sink=sink)
    if plot and store_plans:
        plot_stores(result.run_dir, result.trace, record.stores, f"{scenario.name} ({model.name})")
    if scenario.field_performance is not None:
        _report_field_performance(scenario, model, result, fdm["metrics/Sw-sqft"] * M2_PER_FT2)
    if scenario.baseline_run:
        run_scenario(_baseline_of(scenario), result.run_dir, plot=False)
    return result


def _report_field_performance(scenario: Scenario, model: AircraftModel, result: RunResult,
                              wing_area_m2: float) -> None:
    """Add the take-off or landing figures to the run's record (or why they could not be had)."""
    record = result.record
    try:
        record.field_performance = report_field_performance(scenario, model, result.trace, record, wing_area_m2)
    except SortieError as exc:
        record.field_performance = {"kind": scenario.field_performance.kind, "error": str(exc)}
    record.write(result.run_dir)


def _baseline_of(scenario: Scenario) -> Scenario:
    """The same flight without the inputs (events that start inputs start nothing), in ``baseline/``."""
    events = tuple(replace(e, start_inputs=()) for e in scenario.events)
    return replace(scenario, name=BASELINE_RUN_NAME, inputs=(), events=events, baseline_run=False)


def new_run_record(name: str, source_path: Path | None, source_hash: str, source: dict,
                   model: AircraftModel) -> RunRecord:
    """The record of a run about to start: what is flown, on what, by which versions."""
    return RunRecord(
        scenario_name=name,
        scenario_path=str(source_path) if source_path else None,
        scenario_hash=source_hash,
        scenario=source,
        aircraft=model.name,
        aircraft_file=str(model.xml_path),
        aircraft_hash=model.file_hash(),
        jsbsim_version=jsbsim.__version__,
        sortie_version=__version__,
        started_utc=datetime.now(timezone.utc).isoformat(timespec="seconds"),
    )


def record_run(
    run_dir: Path,
    record: RunRecord,
    signals: tuple[str, ...],
    fly: Callable[[TraceWriter, Path], None],
    sim_time_s: Callable[[], float],
    plot_title: str | None,
    sink=None,
) -> RunResult:
    """Run ``fly`` with the run directory's trace writer and record, keeping all on any exit.

    ``fly`` logs into the writer and sets the record's status and stop reason; an exception,
    Ctrl-C or SIGTERM inside it ends the run as "failed" or "interrupted" with the trace so far.
    With a ``sink`` every logged row and event also goes there, and the sink is closed (its
    recording complete) on any exit.
    """
    run_dir.mkdir(parents=True, exist_ok=True)
    for stale in ("trace.parquet", "run.json", "plot.png", "stores.png"):  # a rerun replaces the previous run
        (run_dir / stale).unlink(missing_ok=True)
    for stale in ("trace.parts", BASELINE_RUN_NAME, STORES_DIR):
        shutil.rmtree(run_dir / stale, ignore_errors=True)
    record.write(run_dir)
    started = time.perf_counter()
    # SIGTERM ends the run cleanly; only the main thread may set handlers (Dask workers run
    # tasks on other threads, where the worker's own handling stays)
    on_main_thread = threading.current_thread() is threading.main_thread()
    _INTERRUPT.clear()
    previous_handlers = ({s: signal.signal(s, _request_interrupt) for s in (signal.SIGTERM, signal.SIGINT)}
                         if on_main_thread else {})
    tee = None
    try:
        if sink is not None:
            sink.start(tuple(signals))
        with TraceWriter(run_dir, ("time_s",) + tuple(signals)) as writer:
            if sink is not None:
                tee = _SinkTee(writer, sink, record.events)
            fly(writer if tee is None else tee, run_dir)
    except (Interrupted, KeyboardInterrupt):
        record.status, record.stop_reason = "interrupted", f"interrupted at t = {sim_time_s():.3f} s"
    except Exception as exc:  # the run failed: keep what it had and say why
        record.status, record.stop_reason = "failed", f"error: {type(exc).__name__}: {exc}"
    finally:
        for signum, handler in previous_handlers.items():
            signal.signal(signum, handler)
        record.end_time_s = sim_time_s()
        record.wall_time_s = time.perf_counter() - started
        record.write(run_dir)
        if sink is not None:
            _close_sink(sink, tee, record)
    trace = read_trace(run_dir)
    if plot_title is not None:
        plot_run(trace, plot_title, run_dir / "plot.png", [(e.name, e.time_s) for e in record.events])
    return RunResult(run_dir=run_dir, record=record, trace=trace)


class _SinkTee:
    """The trace writer as ``_fly`` sees it when a sink listens: rows go to both, events follow.

    The hot path is two list-like appends and a comparison; the sink is asked to send, and run
    events are forwarded, once per ``sink.batch_s`` of simulated time.
    """

    __slots__ = ("writer_append", "rows_append", "sink", "events", "forwarded", "inputs_seen", "next_check",
                 "batch_s")

    def __init__(self, writer: TraceWriter, sink, events: list[EventRecord]) -> None:
        self.writer_append, self.sink, self.events = writer.append, sink, events
        self.rows_append = sink.append_unchecked
        self.batch_s = sink.batch_s
        self.forwarded = 0
        self.inputs_seen: dict[str, set[str]] = {}
        self.next_check = -math.inf

    def append(self, row) -> None:
        self.writer_append(row)
        self.rows_append(row)
        if row[0] >= self.next_check:
            self.next_check = row[0] + self.batch_s
            if len(self.events) > self.forwarded:
                self.forward_events()
            self.sink.maybe_send(row[0])

    def forward_events(self) -> None:
        for event in self.events[self.forwarded:]:
            self.sink.event(event.name, event.time_s, event.detail)
        self.forwarded = len(self.events)

    def watch_input(self, active, t: float) -> None:
        """Markers for an input's start and end (inputs are not run events)."""
        seen = self.inputs_seen.setdefault(active.signal.name, set())
        if active.start_s is not None and t >= active.start_s and "start" not in seen:
            seen.add("start")
            self.sink.event(f"input start: {active.signal.name}", active.start_s, active.signal.shape)
        if active.done and "end" not in seen:
            seen.add("end")
            self.sink.event(f"input end: {active.signal.name}", t, "")


def _close_sink(sink, tee: _SinkTee | None, record: RunRecord) -> None:
    """Forward the last events and the stop reason, then close the sink (a Ctrl-C here is let pass)."""
    try:
        if tee is not None:
            tee.forward_events()
        if record.end_time_s is not None:
            sink.event(f"end: {record.status}", record.end_time_s, record.stop_reason)
    finally:
        sink.close()


class _ScenarioClock:
    """Scenario time: JSBSim's time since the trim (``run_ic`` does not reset JSBSim's clock)."""

    def __init__(self, fdm) -> None:
        self.fdm = fdm
        self.t0 = fdm.get_sim_time()

    def start(self) -> None:
        self.t0 = self.fdm.get_sim_time()

    def time_s(self) -> float:
        return self.fdm.get_sim_time() - self.t0


def _fly(fdm, scenario: Scenario, model: AircraftModel, signals, surface_maps, writer, record, run_dir, clock,
         on_progress, stores=None) -> None:
    apply_initial_condition(fdm, scenario, model)
    if stores is not None:
        stores.load()  # the carrier trims with its stores
    mode = TRIM_MODE_NAMES[scenario.trim]
    condition = f"the initial condition of {scenario.source_path or scenario.name}"
    record.trim = trim_fdm(fdm, mode, model.name, condition).to_dict()
    clock.start()  # scenario time counts from the trim
    record.events.append(EventRecord("trim", 0.0, scenario.trim))
    record.write(run_dir)
    if stores is not None:
        stores.start()

    manager = fdm.get_property_manager()
    read_signals = [manager.get_node(name).get_double_value for name in signals]
    monitor = _StopMonitor(scenario, fdm, _model_alpha_range_deg(fdm), model_contacts(model), signals)
    inputs = [_ActiveInput(s, fdm, surface_maps) for s in scenario.inputs]
    by_name = {i.signal.name: i for i in inputs}
    controllers = [ActiveController(c, fdm) for c in scenario.controllers]
    controller_by_name = {c.spec.name: c for c in controllers}
    timed = sorted((e for e in scenario.events if e.at_s is not None), key=lambda e: e.at_s)
    conditional = [e for e in scenario.events if e.when is not None]

    dt = 1.0 / scenario.rate_hz
    steps = round(scenario.duration_s * scenario.rate_hz)
    log_every = round(scenario.rate_hz / scenario.log.rate_hz)
    progress_every = round(scenario.rate_hz)  # a progress report per simulated second
    next_log, next_progress = 0, progress_every
    run, append = fdm.run, writer.append
    tee = writer if isinstance(writer, _SinkTee) else None  # input markers for a listening sink
    step, stop = 0, ""
    while True:
        t = step * dt
        while timed and t >= timed[0].at_s - 1e-9:
            stop = _fire(timed.pop(0), t, fdm, by_name, record, controller_by_name, stores) or stop
        if conditional:
            for event in [e for e in conditional if e.when.evaluate(fdm[e.when.property])]:
                conditional.remove(event)
                stop = _fire(event, t, fdm, by_name, record, controller_by_name, stores) or stop
        busy = False
        if stores is not None:  # a falling store is stepped with the carrier: every step is busy
            busy = stores.update(t)
            stop = stop or stores.stop_reason
        for active in inputs:
            if active.live:
                busy = active.apply(t) or busy
                if tee is not None:
                    tee.watch_input(active, t)
        for controller in controllers:  # after the inputs: a running controller makes every step busy
            busy = controller.update(t, dt) or busy
        if step == next_log:
            row = [t]
            row += [read() for read in read_signals]
            append(row)
            check_interrupt()
            stop = stop or monitor.check(row)
            next_log += log_every
        if stop or step == steps:
            stop = stop or "end time"
            break
        # Stretches with no input changing and no condition to watch, up to the next timed
        # event, input start, progress report or the end, are the hot path: whole log
        # intervals of fdm.run() calls, each followed by its sample and the stop checks.
        quiet_steps = 1
        if not (busy or conditional):
            boundary = min(next_progress, steps)
            if timed:
                boundary = min(boundary, _first_step_at(timed[0].at_s, dt))
            for waiting in (*inputs, *controllers):
                if waiting.start_s is not None and waiting.start_s > t:
                    boundary = min(boundary, _first_step_at(waiting.start_s, dt))
            if step + log_every == next_log:  # just logged: fly and sample whole intervals
                for _ in range((boundary - 1 - step) // log_every):
                    for _ in range(log_every):
                        run()
                    step += log_every
                    row = [step * dt]
                    row += [read() for read in read_signals]
                    append(row)
                    check_interrupt()
                    stop = monitor.check(row)
                    if stop:
                        break
                next_log = step + log_every
                if stop:
                    break
            quiet_steps = max(1, min(boundary, next_log) - step)
        for _ in range(quiet_steps):
            run()
        step += quiet_steps
        if step >= next_progress:
            next_progress += progress_every
            if on_progress is not None:
                on_progress(clock.time_s(), scenario.duration_s)
    record.status = "completed" if stop == "end time" else "stopped"
    record.stop_reason = stop


def _fire(event, t: float, fdm, by_name, record, controller_by_name, stores=None) -> str:
    """Carry out an event; return the stop reason it gives ("" if none)."""
    for name in event.stop_controllers:  # first: the event may then set the commands they held
        controller_by_name[name].stop()
    for prop, value in event.set_properties.items():
        fdm[prop] = value
    for name in event.start_inputs:
        by_name[name].start_s = t
    for name in event.start_controllers:
        controller_by_name[name].start_s = t
    record.events.append(EventRecord(event.name, t, event.when.text if event.when else ""))
    if event.release_stores:
        stores.release(event.release_stores, t, f"event: {event.name}")
    return f"event: {event.name}" if event.end_run else ""


def _next_multiple(step: int, every: int) -> int:
    return (step // every + 1) * every


def _first_step_at(time_s: float, dt: float) -> int:
    """The first step whose time reaches ``time_s`` (with the same tolerance as the event check)."""
    return max(0, math.ceil((time_s - 1e-9) / dt - 1e-9))


class _StopMonitor:
    """The scenario's stop conditions, checked at every logged sample.

    The state it needs (alpha, p, q, r, height above ground, airspeed) is taken from the sample
    just logged when the trace has those signals (one C call), else read from JSBSim. Contact
    points are looked at only when the CG is within their reach of the ground.
    """

    _STATE = ("aero/alpha-deg", "velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec",
              "position/h-agl-ft", "velocities/vt-fps")
    MIN_ALPHA_SPEED_FPS = 10.0  # below this airspeed alpha means nothing (a standing aircraft)
    TOUCHDOWN_MARGIN_FT = 20.0  # the wheels are watched from this far above their reach

    def __init__(self, scenario: Scenario, fdm, model_alpha_range_deg, contacts: tuple[Contact, ...] = (),
                 signals: tuple[str, ...] = ()) -> None:
        manager = fdm.get_property_manager()
        stop = self.stop = scenario.stop
        column = {name: i + 1 for i, name in enumerate(signals)}  # row[0] is the time
        if all(name in column for name in self._STATE):
            self.state = operator.itemgetter(*(column[name] for name in self._STATE))
        else:
            reads = [manager.get_node(name).get_double_value for name in self._STATE]
            self.state = lambda row: tuple(read() for read in reads)
        self.alpha_range = stop.alpha_range_deg or model_alpha_range_deg
        self.limit = stop.max_rate_rad_s if stop.divergence else math.inf
        self.watch_cg = stop.ground_contact and scenario.trim != "ground"
        self.theta = manager.get_node("attitude/theta-deg").get_double_value
        self.hdot = manager.get_node("velocities/h-dot-fps").get_double_value
        structure = [c for c in contacts if c.kind == "STRUCTURE"] if stop.structure_contact else []
        wheels = [c for c in contacts if c.kind == "BOGEY"] if stop.ground_contact else []
        self.structure = [(c, manager.get_node(c.wow_property).get_double_value) for c in structure]
        self.wheels = [manager.get_node(c.wow_property).get_double_value for c in wheels]
        self.structure_reach_ft = max((c.reach_ft for c in structure), default=-math.inf) + 1.0
        self.wheel_reach_ft = max((c.reach_ft for c in wheels), default=-math.inf) + self.TOUCHDOWN_MARGIN_FT
        self.ground_reach_ft = max(self.structure_reach_ft, self.wheel_reach_ft, 0.0 if self.watch_cg else -math.inf)
        self.airborne = False  # known airborne at the last sample near the ground (wheels up)
        self.sink_fps = 0.0  # sink rate at the last sample near the ground

    def check(self, row) -> str:
        """The stop reason at the state of ``row`` (the sample just logged), or "" (comparisons
        written so that NaN fails them)."""
        alpha_deg, p, q, r, agl_ft, vt_fps = self.state(row)
        limit = self.limit
        if not (abs(p) <= limit and abs(q) <= limit and abs(r) <= limit and alpha_deg == alpha_deg):
            if self.stop.divergence:
                if math.isnan(alpha_deg) or math.isnan(p + q + r):
                    return "divergence: NaN in the state"
                fastest = max(abs(p), abs(q), abs(r))
                return f"divergence: body rate {fastest:.2f} rad/s > {limit:g} rad/s"
        low_high = self.alpha_range
        if low_high is not None and not low_high[0] <= alpha_deg <= low_high[1] and not (
                vt_fps < self.MIN_ALPHA_SPEED_FPS):
            return f"alpha out of range: {alpha_deg:.2f} deg outside {low_high[0]:g}..{low_high[1]:g} deg"
        if agl_ft <= self.ground_reach_ft:
            return self._near_ground(agl_ft)
        return ""

    def _near_ground(self, agl_ft: float) -> str:
        if self.watch_cg and agl_ft <= 0.0:
            return "ground contact"
        if self.wheels and agl_ft <= self.wheel_reach_ft:
            down = any(wow() for wow in self.wheels)
            sink_fps = max(self.sink_fps, -self.hdot())
            if down and self.airborne and sink_fps > self.stop.max_touchdown_sink_fps:
                return (f"ground contact: touched down at a sink rate of {sink_fps:.1f} ft/s "
                        f"(limit {self.stop.max_touchdown_sink_fps:g} ft/s)")
            self.airborne, self.sink_fps = not down, -self.hdot()
        if self.structure and agl_ft <= self.structure_reach_ft:
            for contact, wow in self.structure:
                if wow():
                    what = "tail strike" if "TAIL" in contact.name.upper() else "structure contact"
                    return f"{what}: contact {contact.name} touched the ground (pitch {self.theta():.1f} deg)"
        return ""


class _ActiveInput:
    """One input signal, added on top of the trimmed value of its target property."""

    def __init__(self, signal_: InputSignal, fdm, surface_maps) -> None:
        self.signal = signal_
        self.start_s = signal_.start_s
        self.done = False
        # after this time since its start the input holds its value (a step of no end: at once)
        step_forever = signal_.shape == "step" and math.isinf(signal_.duration_s)
        self.changes_until_s = 0.0 if step_forever else signal_.duration_s
        self.node = fdm.get_property_manager().get_node(signal_.target)
        self.base = self.node.get_double_value()
        self.to_command = None
        if signal_.unit == "deg":
            deflection_map = surface_maps[signal_.channel]
            trimmed_total = self.base + fdm[SURFACE_TRIMS[signal_.channel]]
            trimmed_deg = deflection_map.to_deg(trimmed_total)
            self.to_command = lambda offset_deg: deflection_map.to_command(trimmed_deg + offset_deg) - trimmed_total

    @property
    def live(self) -> bool:
        """Whether the input may still change its target (started or not yet)."""
        return not self.done

    def apply(self, t: float) -> bool:
        """Set the target for time ``t``; return whether the input will change again later."""
        if self.start_s is None or t < self.start_s:
            return False
        offset = input_offset(self.signal, t - self.start_s)
        if self.to_command is not None:
            offset = self.to_command(offset)
        self.node.set_double_value(self.base + offset)
        self.done = t - self.start_s >= self.changes_until_s
        return not self.done


def _check_overrides(model: AircraftModel, scenario: Scenario, catalogue: set[str]) -> None:
    """Thrust and mass overrides need what sortie-built aircraft carry (thrust scale, ballast)."""
    ic, where = scenario.initial, scenario.source_path or f"<scenario {scenario.name!r}>"
    supported = {"thrust_scale": THRUST_SCALE_PROPERTY in catalogue, "mass_scale": model.origin == "sortie"}
    for key, value in (("thrust_scale", ic.thrust_scale), ("mass_scale", ic.mass_scale)):
        if value != 1.0 and not supported[key]:
            raise ScenarioError(
                f"{where}: initial.{key}: value {value:g} is only supported on sortie-built aircraft "
                f"({', '.join(list_aircraft_tables())}), not on {model.origin} model {model.name}"
            )


def _surface_maps(model: AircraftModel, scenario: Scenario) -> dict[str, DeflectionMap]:
    needs_deg = [s for s in scenario.inputs if s.unit == "deg"]
    if not needs_deg:
        return {}
    if model.origin != "sortie" or model.name not in list_aircraft_tables():
        raise ScenarioError(
            f"{scenario.source_path or scenario.name}: inputs[{needs_deg[0].name}] uses amplitude_deg, but "
            f"{model.name} is a stock JSBSim model whose command-to-deflection map sortie does not know; "
            f"use amplitude_norm (normalised command)"
        )
    table = load_aircraft_table(model.name)
    return {surface: table.deflection_map(surface) for surface in CONTROL_SURFACES}


def apply_initial_condition(fdm, scenario: Scenario, model: AircraftModel) -> None:
    """Set integrators, initial condition and overrides of ``scenario`` and run JSBSim's IC."""
    ic = scenario.initial
    for key, name in scenario.integrators.items():
        fdm[INTEGRATOR_PROPERTIES[key]] = INTEGRATOR_CODES[name]
    # position first: changing latitude after the speed re-derives the speed from the new altitude
    fdm["ic/lat-geod-deg"] = ic.latitude_deg
    fdm["ic/long-gc-deg"] = ic.longitude_deg
    fdm["ic/h-sl-ft"] = ic.altitude_ft
    fdm["ic/psi-true-deg"] = ic.heading_deg
    if ic.mach is not None:
        fdm["ic/mach"] = ic.mach
    else:
        fdm["ic/vt-fps"] = ic.vt_fps
    fdm["ic/gamma-deg"] = ic.gamma_deg  # after the speed: setting the speed keeps theta, not gamma
    if ic.cg_shift_x_in:
        # CG aft by dx is, for the aerodynamic moments, the reference point forward by dx
        fdm["metrics/aero-rp-x-in"] = fdm["metrics/aero-rp-x-in"] - ic.cg_shift_x_in
    if ic.thrust_scale != 1.0:
        fdm[THRUST_SCALE_PROPERTY] = ic.thrust_scale
    if ic.mass_scale != 1.0:
        fdm[BALLAST_WEIGHT_PROPERTY] = (ic.mass_scale - 1.0) * fdm["inertia/empty-weight-lbs"]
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
    return tuple(dict.fromkeys(default_signals(catalogue) + scenario.log.extra_signals))


def default_signals(catalogue: set[str]) -> tuple[str, ...]:
    """The default logged signals that the model has (the first of each group of alternatives)."""
    return tuple(next(name for name in group if name in catalogue)
                 for group in DEFAULT_SIGNAL_CHOICES if any(name in catalogue for name in group))


def catalogue_of(fdm) -> set[str]:
    """Names of every property of a loaded model."""
    return {entry.split(" ")[0] for entry in fdm.get_property_catalog()}


_INTERRUPT: list[str] = []  # the signal that asked the current run to stop, if any


def _request_interrupt(signum, frame) -> None:
    """SIGINT/SIGTERM during a run: remembered, acted on at the next logged sample (so the trace
    and every sink hold the same samples: nothing is cut half-way through a row)."""
    _INTERRUPT.append(signal.Signals(signum).name)


def check_interrupt() -> None:
    """Raise :class:`Interrupted` if a run's stop was requested by a signal."""
    if _INTERRUPT:
        raise Interrupted(_INTERRUPT[0])
