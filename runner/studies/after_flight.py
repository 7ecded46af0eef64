"""What a flight gives besides its trace and plots, as after-steps: a take-off or landing
scenario's figures, and the baseline run of a scenario that asks for one.

One list for every caller that flies a scenario into a run folder: ``sortie run`` (through
:mod:`sortie.runner.pipeline`, which adds the plots), ``sortie check`` and sweep cases.
"""

from __future__ import annotations

from sortie.runner.run import AfterStep, RunResult, fly_baseline


def add_field_figures(result: RunResult) -> RunResult:
    """After-step: a take-off or landing scenario's figures in its record
    (:func:`sortie.runner.studies.field_performance.add_field_performance`, imported only for such
    a scenario: another run loads no pandas for it)."""
    if result.plan is None or result.plan.scenario.field_performance is None:
        return result
    from sortie.runner.studies.field_performance import add_field_performance

    return add_field_performance(result)


STUDY_STEPS: tuple[AfterStep, ...] = (add_field_figures, fly_baseline)  # what a run gives without its plots
