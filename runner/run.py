"""Fly a scenario into its run directory, then hand the result to the steps the caller chose.

Everything the run produces goes to its run directory as it flies: the trace in complete chunks
(``trace.parts/``, merged into ``trace.parquet`` at the end) and ``run.json`` at the start and at
the end. A run that ends early -- divergence, an exception, Ctrl-C or SIGTERM -- still leaves its
trace up to that point and a ``run.json`` saying why. What is made of a flight afterwards (plots,
field-performance figures, the baseline run) is a list of steps the caller passes (``after``):
the default ones are composed in :mod:`sortie.runner.pipeline`, above the studies and plotters.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

from sortie.io import child_path
from sortie.runner.flight.loop import ScenarioClock, fly_scenario
from sortie.runner.flight.plan import FlightPlan, plan_flight
from sortie.runner.flight.runscript import DEFAULT_LOG_RATE_HZ, prepare_script
from sortie.runner.flight.stores import open_stores
from sortie.runner.record.run_directory import BASELINE_RUN_NAME, make_run_dir, new_run_record, record_run
from sortie.runner.record.run_lock import own_run_directory
from sortie.runner.record.run_record import RunRecord, RunStatus
from sortie.runner.scenario.model import Scenario

if TYPE_CHECKING:
    import pandas as pd

    from sortie.runner.record.trace_writer import TraceWriter


@dataclass(frozen=True)
class RunResult:
    """What a finished (or stopped) run left in its directory.

    The trace is read from the run directory when first asked for (``trace``), so a run whose
    caller does not look at it (``sortie run --no-plot``, a long run plotted column by column)
    never holds it in memory whole.
    """

    run_dir: Path
    record: RunRecord
    plan: FlightPlan | None = None  # what was flown (None for a <runscript>)
    baseline: RunResult | None = None  # the companion run without inputs (scenario baseline_run), in baseline/

    @cached_property
    def trace(self) -> pd.DataFrame:
        """The run's trace (:func:`~sortie.runner.record.trace_writer.read_trace`), read once."""
        from sortie.runner.record.trace_writer import read_trace

        return read_trace(self.run_dir)


AfterStep = Callable[[RunResult], RunResult]
"""What is done with a run once flown, in its directory (still owned): returns the result, added to or not."""


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM once a run was flown (while its trace was closed or its after-steps ran):
    ``result`` is the run as it stands on disk, whole (the after-steps not done are missing)."""

    def __init__(self, result: RunResult) -> None:
        super().__init__(f"{result.run_dir}: interrupted once flown ({result.record.status}); "
                         f"its trace and run.json are kept")
        self.result = result

    def __reduce__(self):  # from a sweep's worker process: a plain KeyboardInterrupt with the message
        return KeyboardInterrupt, (str(self),)


def _record_and_step(run_dir: Path, record: RunRecord, plan: FlightPlan | None, after: Sequence[AfterStep],
                     record_flight: Callable[[], RunRecord]) -> RunResult:
    """Fly and record (``record_flight``), then run ``after`` -- unless the flight was interrupted:
    Ctrl-C stops what the caller asked for, it does not start the plots or a baseline flight."""
    try:
        result = RunResult(run_dir, record_flight(), plan)
        if result.record.status != RunStatus.INTERRUPTED:
            for step in after:
                result = step(result)
    except KeyboardInterrupt:
        if record.status == RunStatus.RUNNING:  # stopped before the run ended: nothing to report
            raise
        raise RunInterrupted(RunResult(run_dir, record, plan)) from None
    return result


def check_scenario(scenario: Scenario) -> FlightPlan:
    """Check a scenario against its aircraft without flying it; the plan flies it (:func:`run_scenario`).

    Raises
    ------
    ScenarioError, ModelError
        What is wrong, naming the file, key and value.
    """
    return plan_flight(scenario)


def run_scenario(
    scenario: Scenario | FlightPlan,
    out_dir: Path | str = "runs",
    on_progress: Callable[[float, float], None] | None = None,
    sink=None,
    after: Sequence[AfterStep] = (),
) -> RunResult:
    """Fly ``scenario`` and write its run directory ``out_dir/<scenario name>``, then run ``after``.

    Parameters
    ----------
    scenario
        A validated scenario, or its plan (:func:`check_scenario`; a plan is flown once).
    out_dir
        Parent folder of the run directory.
    on_progress
        Called about ten times per simulated second with (simulated time [s], duration [s]).
    sink
        Also send the run there as it flies (a :class:`sortie.runner.viz.rerun_sink.RerunSink`: ``start``,
        ``append``, ``event``, ``close``); closed when the run ends, however it ends. Without
        one the step loop is unchanged.
    after
        Steps on the flown result, in order, while the run directory is still this run's
        (:data:`sortie.runner.pipeline.RUN_STEPS`: the plots, the field-performance figures, the
        baseline run). None by default: the trace and ``run.json`` alone.

    Raises
    ------
    ScenarioError
        The scenario names a property the aircraft does not have, or asks for something the
        aircraft cannot do (degree amplitudes on a stock model); nothing has run.
    OutputError
        The run directory cannot be used (another run owns it, it or a path in it is a symbolic
        link), or the disk filled up (the message names the file; what was written is whole).
    RunInterrupted
        Ctrl-C or SIGTERM after the flight (its result is attached). One during the flight ends
        it ``"interrupted"`` and is returned, without the after-steps.
    """
    plan = scenario if isinstance(scenario, FlightPlan) else plan_flight(scenario)
    scenario, model, fdm = plan.scenario, plan.model, plan.fdm
    record = new_run_record(scenario.name, scenario.source_path, scenario.source_text, scenario.to_dict(),
                            model.name, model.xml_path)
    clock = ScenarioClock(fdm)

    def fly(writer: TraceWriter, run_dir: Path) -> None:
        with open_stores(plan.store_plans, fdm, scenario, run_dir, record, sink) as stores:
            fly_scenario(fdm, scenario, model, plan.signals, plan.surface_maps, writer, record, run_dir, clock,
                         on_progress, stores)

    run_dir = make_run_dir(child_path(out_dir, scenario.name, "scenario name"))
    with own_run_directory(run_dir):  # one run at a time: flying and what comes after
        return _record_and_step(run_dir, record, plan, after,
                                lambda: record_run(run_dir, record, plan.signals, fly, clock.time_s, sink=sink))


def fly_baseline(result: RunResult) -> RunResult:
    """After-step: the same flight without its inputs (``baseline_run = true``), in ``baseline/``."""
    scenario = result.plan.scenario if result.plan is not None else None
    if scenario is None or not scenario.baseline_run:
        return result
    baseline = run_scenario(baseline_of(scenario), result.run_dir)
    if baseline.record.status == RunStatus.INTERRUPTED:  # Ctrl-C in the baseline flight stops the command too
        raise KeyboardInterrupt(f"{BASELINE_RUN_NAME} of {scenario.name} {baseline.record.stop_reason}")
    return replace(result, baseline=baseline)


def baseline_of(scenario: Scenario) -> Scenario:
    """The same flight without the inputs (events that start inputs start nothing), named ``baseline``."""
    events = tuple(replace(e, start_inputs=()) for e in scenario.events)
    return replace(scenario, name=BASELINE_RUN_NAME, inputs=(), events=events, baseline_run=False)


def run_script(
    path: str | Path,
    out_dir: Path | str = "runs",
    log_rate_hz: float = DEFAULT_LOG_RATE_HZ,
    on_progress: Callable[[float, float], None] | None = None,
    after: Sequence[AfterStep] = (),
) -> RunResult:
    """Run a JSBSim ``<runscript>`` file and write its run directory ``out_dir/<script file stem>``.

    Parameters are those of :func:`sortie.runner.flight.runscript.prepare_script`, and
    ``out_dir`` (parent folder of the run directory) and ``after`` (as :func:`run_scenario`'s;
    the result has no plan).
    """
    flight = prepare_script(path, log_rate_hz, on_progress)
    run_dir = make_run_dir(child_path(out_dir, flight.info.name, "script name (its file name)"))
    with own_run_directory(run_dir):
        return _record_and_step(run_dir, flight.record, None, after,
                                lambda: record_run(run_dir, flight.record, flight.signals, flight.fly,
                                                   flight.sim_time_s))
