"""Fly a scenario into its run directory: check it, fly it, record it, plot it, report its figures.

Everything the run produces goes to its run directory as it flies: the trace in complete chunks
(``trace.parts/``, merged into ``trace.parquet`` at the end), ``run.json`` at the start and at the
end, and the plot. A run that ends early -- divergence, an exception, Ctrl-C or SIGTERM -- still
leaves its trace up to that point and a ``run.json`` saying why."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from sortie.errors import SortieError
from sortie.io import child_path, make_dir
from sortie.runner.flight.fdm import AircraftModel, create_fdm, scenario_aircraft
from sortie.runner.flight.loop import (
    ScenarioClock,
    catalogue_of,
    check_overrides,
    fly_scenario,
    logged_signals,
    surface_maps_of,
)
from sortie.runner.flight.runscript import DEFAULT_LOG_RATE_HZ, prepare_script
from sortie.runner.flight.stores import open_stores, plan_stores
from sortie.runner.record.run_directory import (
    BASELINE_RUN_NAME,
    RunResult,
    new_run_record,
    record_run,
)
from sortie.runner.record.run_lock import own_run_directory
from sortie.runner.scenario.link import validate_properties
from sortie.runner.scenario.model import Scenario
from sortie.units import FT

if TYPE_CHECKING:
    from sortie.runner.record.trace_writer import TraceWriter

# Field performance, the plots and pandas are imported where they are used: a run without a plot
# (``--no-plot``) and without field figures loads neither matplotlib nor pandas.


def check_scenario(scenario: Scenario) -> None:
    """Check a scenario against its aircraft without flying it (properties, degree inputs).

    Raises
    ------
    ScenarioError, ModelError
        What is wrong, naming the file, key and value.
    """
    model = scenario_aircraft(scenario)
    catalogue = catalogue_of(create_fdm(model, scenario.rate_hz))
    validate_properties(scenario, catalogue)
    check_overrides(model, scenario, catalogue)
    surface_maps_of(model, scenario)
    plan_stores(scenario, model)
    if scenario.field_performance is not None:
        from sortie.runner.studies.field_performance import check_field_performance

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
        Also send the run there as it flies (a :class:`sortie.runner.viz.rerun_sink.RerunSink`: ``start``,
        ``append``, ``event``, ``close``); closed when the run ends, however it ends. Without
        one the step loop is unchanged.

    Raises
    ------
    ScenarioError
        The scenario names a property the aircraft does not have, or asks for something the
        aircraft cannot do (degree amplitudes on a stock model); nothing has run.
    """
    model = scenario_aircraft(scenario)
    fdm = create_fdm(model, scenario.rate_hz)
    catalogue = catalogue_of(fdm)
    validate_properties(scenario, catalogue)
    check_overrides(model, scenario, catalogue)
    signals = logged_signals(scenario, catalogue)
    if scenario.field_performance is not None:
        from sortie.runner.studies.field_performance import check_field_performance, field_signals

        check_field_performance(scenario, model)
        signals = tuple(dict.fromkeys(signals + field_signals(model)))
    surface_maps = surface_maps_of(model, scenario)
    store_plans = plan_stores(scenario, model)

    record = new_run_record(scenario.name, scenario.source_path, scenario.source_text, scenario.to_dict(), model)
    clock = ScenarioClock(fdm)

    def fly(writer: TraceWriter, run_dir: Path) -> None:
        with open_stores(store_plans, fdm, scenario, run_dir, record, sink) as stores:
            fly_scenario(fdm, scenario, model, signals, surface_maps, writer, record, run_dir, clock, on_progress, stores)

    run_dir = make_dir(child_path(out_dir, scenario.name, "scenario name"), "run directory")
    with own_run_directory(run_dir):  # one run at a time: flying, plotting and the figures
        result = record_run(run_dir, record, signals, fly, clock.time_s, sink=sink)
        if plot:
            _plot(result, f"{scenario.name} ({model.name})")
            if store_plans:
                from sortie.runner.viz.store_plot import plot_stores

                plot_stores(result.run_dir, result.trace, record.stores, f"{scenario.name} ({model.name})")
        if scenario.field_performance is not None:
            _report_field_performance(scenario, model, result, fdm["metrics/Sw-sqft"] * FT**2)
        if scenario.baseline_run:
            result = replace(result, baseline=run_scenario(_baseline_of(scenario), result.run_dir, plot=False))
    return result


def _report_field_performance(scenario: Scenario, model: AircraftModel, result: RunResult,
                              wing_area_m2: float) -> None:
    """Add the take-off or landing figures to the run's record (or why they could not be had)."""
    from sortie.runner.studies.field_performance import FieldPerformanceFailure, report_field_performance

    record = result.record
    try:
        record.field_performance = report_field_performance(scenario, model, result.trace, record, wing_area_m2)
    except SortieError as exc:
        record.field_performance = FieldPerformanceFailure(scenario.field_performance.kind, str(exc))
    record.write(result.run_dir)


def _baseline_of(scenario: Scenario) -> Scenario:
    """The same flight without the inputs (events that start inputs start nothing), in ``baseline/``."""
    events = tuple(replace(e, start_inputs=()) for e in scenario.events)
    return replace(scenario, name=BASELINE_RUN_NAME, inputs=(), events=events, baseline_run=False)


def run_script(
    path: str | Path,
    out_dir: Path | str = "runs",
    log_rate_hz: float = DEFAULT_LOG_RATE_HZ,
    on_progress: Callable[[float, float], None] | None = None,
    plot: bool = True,
) -> RunResult:
    """Run a JSBSim ``<runscript>`` file and write its run directory ``out_dir/<script file stem>``.

    Parameters are those of :func:`sortie.runner.flight.runscript.prepare_script`, and
    ``out_dir`` (parent folder of the run directory) and ``plot`` (draw ``plot.png``).
    """
    flight = prepare_script(path, log_rate_hz, on_progress)
    run_dir = make_dir(child_path(out_dir, flight.info.name, "script name (its file name)"), "run directory")
    with own_run_directory(run_dir):
        result = record_run(run_dir, flight.record, flight.signals, flight.fly, flight.sim_time_s)
        if plot:
            _plot(result, f"{flight.info.name} ({flight.model.name})")
    return result


def _plot(result: RunResult, title: str) -> None:
    """``plot.png`` from the trace file (a long run is never in memory whole)."""
    from sortie.runner.record.trace_writer import TRACE_FILE
    from sortie.runner.viz.plots import plot_trace_file

    plot_trace_file(result.run_dir / TRACE_FILE, title, result.run_dir / "plot.png",
                    [(e.name, e.time_s) for e in result.record.events])
