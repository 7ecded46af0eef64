"""Sortie: fly test cards on JSBSim, identify modes, catch regressions.

The Python API, in one place::

    import sortie

    scenario = sortie.load_scenario("scenarios/f18-elevator-pulse.toml")
    result = sortie.run_scenario(scenario, "runs", after=sortie.run_steps())  # trace, record, plot
    trace = sortie.read_trace(result.run_dir)                  # the trace as a DataFrame
    estimates = sortie.identify_modes(trace)                   # modes from the trace alone
    analysis = sortie.analyse_run(result.run_dir)              # ... beside the linearization
    report = sortie.compare_traces(trace, reference, tolerances)
    sweep = sortie.run_sweep(sortie.load_sweep("sweeps/f18-pulse-amplitude.toml"), "runs")

Names are imported when first used, so ``import sortie`` (and the ``sortie`` command's start-up)
loads no numerics, plotting or JSBSim. The error classes are imported at once; every error sortie
raises on purpose is a :class:`SortieError`.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from sortie.errors import (
    AnalysisError,
    DaveMLError,
    ModelError,
    OutputError,
    RegressionMismatch,
    ScenarioError,
    SettingError,
    SortieError,
    SweepError,
    TrimError,
)

# public name -> the module that defines it
_API = {
    "Scenario": "sortie.runner.scenario.model",
    "load_scenario": "sortie.runner.scenario.parse",
    "parse_scenario": "sortie.runner.scenario.parse",
    "check_scenario": "sortie.runner.run",
    "FlightPlan": "sortie.runner.flight.plan",
    "run_scenario": "sortie.runner.run",
    "run_script": "sortie.runner.run",
    "RunResult": "sortie.runner.run",
    "run_steps": "sortie.runner.pipeline",
    "RunRecord": "sortie.runner.record.run_record",
    "read_run_record": "sortie.runner.record.run_record",
    "read_trace": "sortie.runner.record.trace_writer",
    "TrimResult": "sortie.runner.flight.trim",
    "trim_aircraft": "sortie.runner.flight.trim",
    "linearize_scenario": "sortie.runner.flight.linearize",
    "LinearModel": "sortie.analysis.linear_model",
    "ModeEstimate": "sortie.analysis.identification",
    "identify_modes": "sortie.analysis.identification",
    "ModeAnalysis": "sortie.runner.studies.mode_analysis",
    "analyse_modes": "sortie.runner.studies.mode_analysis",
    "analyse_run": "sortie.runner.studies.mode_analysis",
    "RegressionReport": "sortie.analysis.regression",
    "compare_traces": "sortie.analysis.regression",
    "Sweep": "sortie.runner.studies.sweep_file",
    "SweepResult": "sortie.runner.studies.sweep_outputs",
    "load_sweep": "sortie.runner.studies.sweep_file",
    "parse_sweep": "sortie.runner.studies.sweep_file",
    "run_sweep": "sortie.runner.studies.sweep",
    "Provenance": "sortie.provenance",
}

__all__ = [
    "__version__",
    "SortieError", "AnalysisError", "DaveMLError", "ModelError", "OutputError", "RegressionMismatch", "ScenarioError", "SettingError", "SweepError", "TrimError",
    *_API,
]


def __getattr__(name: str) -> Any:
    if name == "__version__":  # looked up when asked: importing sortie stays a few milliseconds
        from sortie.provenance import sortie_version

        globals()[name] = value = sortie_version()
        return value
    if name in _API:
        value = getattr(import_module(_API[name]), name)
        globals()[name] = value  # imported once
        return value
    raise AttributeError(f"module 'sortie' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
