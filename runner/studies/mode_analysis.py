"""A run's modes: identified from its trace, beside JSBSim's linearization of its scenario,
graded for flying qualities, written to ``modes.json`` in the run directory."""

from __future__ import annotations

import json
from pathlib import Path

from sortie.analysis.flying_qualities import estimate_n_alpha, grade_flying_qualities
from sortie.analysis.identification import identify_modes
from sortie.analysis.linear_modes import classify_modes
from sortie.analysis.mode_comparison import compare_modes
from sortie.errors import AnalysisError, SortieError
from sortie.runner.flight.linearize import linearize_scenario
from sortie.runner.record.run_directory import BASELINE_RUN_NAME
from sortie.runner.record.run_record import read_run_record
from sortie.runner.record.trace_writer import read_trace
from sortie.runner.scenario.parse import load_scenario


def analyse_run(run_dir: Path, aircraft_class: str = "IV", category: str = "A", linearize: bool = True) -> dict:
    """Identify, compare and grade one run; the result as JSON-ready data (also in modes.json)."""
    try:
        trace = read_trace(run_dir)
    except FileNotFoundError as exc:
        raise AnalysisError(f"{run_dir}: not a run directory ({exc})") from None
    baseline = read_trace(run_dir / BASELINE_RUN_NAME) if (run_dir / BASELINE_RUN_NAME).is_dir() else None
    estimates = identify_modes(trace, baseline=baseline)
    notes = [] if baseline is None else ["baseline companion run subtracted"]
    linear = None
    if linearize:
        linear, note = _linear_modes(run_dir)
        notes += [note] if note else []
    comparison = compare_modes(estimates, linear)
    n_alpha = None
    if any(e.axis == "longitudinal" for e in estimates):
        try:
            n_alpha = estimate_n_alpha(trace)
        except AnalysisError as exc:
            notes.append(f"CAP not graded: {exc}")
    qualities = grade_flying_qualities(estimates, aircraft_class, category, n_alpha)
    result = {
        "run_dir": str(run_dir),
        "estimates": [e.to_dict() for e in estimates],
        "linearized": linear.to_dict() if linear is not None else None,
        "comparison": comparison.to_dict(),
        "n_alpha_g_per_rad": n_alpha,
        "flying_qualities": qualities.to_dict(),
        "notes": notes,
    }
    (run_dir / "modes.json").write_text(json.dumps(result, indent=2, default=json_default) + "\n")
    return result


def _linear_modes(run_dir: Path):
    record = read_run_record(run_dir)
    path = record.get("scenario_path")
    if not path or not str(path).endswith(".toml") or not Path(path).is_file():
        return None, f"no linearization: the run's scenario file {path!r} is not available"
    scenario = load_scenario(path)
    if scenario.scenario_hash() != record.get("scenario_hash"):
        return None, f"no linearization: {path} has changed since the run (hash differs)"
    try:
        return classify_modes(linearize_scenario(scenario)), ""
    except SortieError as exc:
        return None, f"no linearization: {exc}"


def json_default(value):
    if isinstance(value, complex):
        return [value.real, value.imag]
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")
