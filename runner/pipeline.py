"""What ``sortie run`` and the Python API do with a flight once flown: the after-steps, composed.

:func:`sortie.runner.run.run_scenario` flies and records; the steps here draw ``plot.png`` and
``stores.png`` and hand the result to the studies (field-performance figures, the baseline run).
This module sits above both the flight and what consumes it, so neither imports the other.
"""

from __future__ import annotations

from sortie.runner.record.trace_writer import TRACE_FILE
from sortie.runner.run import AfterStep, RunResult
from sortie.runner.studies.after_flight import STUDY_STEPS


def draw_run_plot(result: RunResult) -> RunResult:
    """After-step: ``plot.png`` from the trace file (a long run is never in memory whole)."""
    from sortie.runner.viz.plots import plot_trace_file

    record = result.record
    plot_trace_file(result.run_dir / TRACE_FILE, _title(result), result.run_dir / "plot.png",
                    [(e.name, e.time_s) for e in record.events])
    return result


def draw_stores_plot(result: RunResult) -> RunResult:
    """After-step: ``stores.png``, the side view of the released stores (a run with stores)."""
    if not result.record.stores:
        return result
    from sortie.runner.viz.store_plot import plot_stores

    plot_stores(result.run_dir, result.trace, result.record.stores, _title(result))
    return result


def _title(result: RunResult) -> str:
    return f"{result.record.scenario_name} ({result.record.aircraft})"


# Plotting and the field figures are imported where they are used: a run without plots
# (``--no-plot``) and without field figures loads neither matplotlib nor pandas.
PLOT_STEPS: tuple[AfterStep, ...] = (draw_run_plot, draw_stores_plot)
RUN_STEPS: tuple[AfterStep, ...] = PLOT_STEPS + STUDY_STEPS  # ``sortie run``


def run_steps(plot: bool = True) -> tuple[AfterStep, ...]:
    """``sortie run``'s steps: :data:`RUN_STEPS`, or without plots :data:`STUDY_STEPS` (``--no-plot``)."""
    return RUN_STEPS if plot else STUDY_STEPS
