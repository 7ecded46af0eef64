"""``sortie modes RUN_DIR``: modes identified from a run's trace, beside JSBSim's linearization,
with flying-qualities levels."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from analysis.flying_qualities import CATEGORIES, CLASSES, estimate_n_alpha, grade_flying_qualities
from analysis.identification import identify_modes
from analysis.linear_modes import classify_modes
from analysis.mode_comparison import compare_modes
from runner.linearize import linearize_scenario
from runner.run import BASELINE_RUN_NAME
from runner.run_record import read_run_record
from runner.scenario import load_scenario
from runner.trace_writer import read_trace
from sortie.errors import AnalysisError, SortieError

def add_commands(subparsers) -> None:
    modes = subparsers.add_parser("modes", help="identify a run's modes and compare them with the linearization")
    modes.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a run directory (from sortie run)")
    modes.add_argument("--class", dest="aircraft_class", choices=CLASSES, default="IV",
                       help="aircraft class for flying qualities (default IV, fighters)")
    modes.add_argument("--category", choices=CATEGORIES, default="A", help="flight-phase category (default A)")
    modes.add_argument("--no-linearize", action="store_true", help="skip JSBSim's linearization")
    modes.add_argument("--json", action="store_true", help="print the result as JSON")
    modes.set_defaults(handler=_modes)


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
    (run_dir / "modes.json").write_text(json.dumps(result, indent=2, default=_json_default) + "\n")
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


def _modes(args: argparse.Namespace) -> int:
    result = analyse_run(args.run_dir, args.aircraft_class, args.category, not args.no_linearize)
    if args.json:
        print(json.dumps(result, indent=2, default=_json_default))
        return 0
    for estimate in result["estimates"]:
        print(f"{estimate['axis']}: inputs {', '.join(estimate['inputs'])}; outputs {', '.join(estimate['outputs'])}; "
              f"window {estimate['window_s'][0]:g}-{estimate['window_s'][1]:g} s")
        for line in estimate["diagnostics"]:
            print(f"  ! {line}")
    print(f"\n{'mode':14s} {'quantity':18s} {'fitted':>12s} {'± std':>10s} {'linearized':>12s} {'diff %':>8s} {'diff/std':>8s}")
    for row in result["comparison"]["rows"]:
        print(f"{row['mode']:14s} {row['quantity']:18s} {row['fitted']:12.5g} {_fmt(row['fitted_std'], '10.2g')} "
              f"{_fmt(row['linearized'], '12.5g')} {_fmt(row['difference_percent'], '8.2f')} {_fmt(row['difference_in_std'], '8.1f')}")
    for note in result["comparison"]["notes"] + result["notes"]:
        print(f"note: {note}")
    qualities = result["flying_qualities"]
    print(f"\nflying qualities, class {qualities['aircraft_class']}, category {qualities['category']}:")
    for c in qualities["criteria"]:
        level = f"Level {c['level']}" if c["level"] <= 3 else "worse than Level 3"
        margin = f"margin {c['margin_std']:.1f} std" if c["margin_std"] is not None else ""
        flag = "" if c["determinate"] else " (indeterminate: a boundary within 2 std)"
        print(f"  {c['criterion']:34s} {c['value']:10.4g}  {level:18s} {margin}{flag} {c['note']}")
    print(f"\nwrote {args.run_dir / 'modes.json'}")
    return 0


def _fmt(value, spec):
    return format(value, spec) if value is not None else format("-", ">" + spec.split(".")[0].rstrip("fg"))


def _json_default(value):
    if isinstance(value, complex):
        return [value.real, value.imag]
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")
