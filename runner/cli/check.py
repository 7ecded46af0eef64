"""``sortie check [FILE...]``: fly scenarios and compare each trace with its reference history.

Exit status 0 when every scenario passes, 1 when any fails, 2 on bad input (via ``sortie.runner.cli``).
"""

from __future__ import annotations

import argparse
import sys
import time
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from sortie.errors import AnalysisError, ScenarioError
from sortie.io import atomic_write
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK
from sortie.trace import TIME_COLUMN

if TYPE_CHECKING:
    from sortie.analysis.regression import RegressionReport
    from sortie.runner.record.csv_import import ColumnMapping
    from sortie.runner.scenario.model import Scenario
    from sortie.runner.studies.check import CheckResult
from sortie.runner.cli.options import INPUT_DIR, OUTPUT_DIR, OUTPUT_FILE, add_hidden_alias


def add_commands(subparsers) -> None:
    check = subparsers.add_parser(
        "check", help="compare scenario runs with their reference histories (regression check)",
        description="Fly scenarios and compare each trace with its reference in references/<name>/. "
                    "With no FILE, every scenario that has a reference.")
    check.add_argument("files", nargs="*", metavar="FILE",
                       help="scenario files (.toml) or scenario names (default: all with a reference)")
    check.add_argument("--update", action="store_true",
                       help="write or rewrite the references instead of checking (with no FILE: the existing ones)")
    check.add_argument("--junit", type=OUTPUT_FILE, metavar="FILE", help="also write a JUnit XML report (for CI)")
    check.add_argument("--references", type=OUTPUT_DIR, metavar="DIR", help="the reference store (default references/ in the project folder: the working directory or $SORTIE_PROJECT)")
    check.add_argument("--scenarios", type=INPUT_DIR, metavar="DIR",
                       help="where scenario names are looked up before the shipped examples (default scenarios/ in the project folder)")
    check.add_argument("--out", type=OUTPUT_DIR, default=Path("runs/check"), metavar="DIR",
                       help="parent of the check runs' directories (default runs/check)")
    check.add_argument("--no-plot", dest="no_plots", action="store_true", help="no overlay plots of failing signals")
    add_hidden_alias(check, "--no-plots", "no_plots", action="store_true")
    check.add_argument("--verbose", action="store_true", help="print every signal's row, not only failing ones")
    check.add_argument("--json", action="store_true", help="print the reports as JSON")
    csv = check.add_argument_group("references from other tools (one FILE)")
    csv.add_argument("--against", type=Path, nargs="+", metavar="CSV",
                     help="compare with this CSV history (with --update: store it as the reference); with "
                          "several, with each of them and the band they span (a multi-source reference, "
                          "sources named by the files' stems)")
    csv.add_argument("--mapping", type=Path, metavar="TOML", help="column mapping file (see docs/regression.md)")
    csv.add_argument("--map", dest="maps", action="append", default=[], metavar="COL=PROP[:CONV]",
                     help="map a CSV column onto a JSBSim property, optionally converting units "
                          "('alpha_rad=aero/alpha-deg:rad->deg'); 'Time=time_s' names the time column")
    check.set_defaults(handler=_check)


def _check(args: argparse.Namespace) -> int:
    from sortie import project
    from sortie.runner.record.manifest import MANIFEST_NAME, load_manifest
    from sortie.runner.studies.check import check_scenario_reference, update_reference

    args.references = args.references or project.references_dir()
    args.scenarios = args.scenarios or project.scenarios_dir()
    if args.against is not None or args.mapping is not None or args.maps:
        return _check_csv(args)
    if args.update:
        scenarios = _scenarios(args)
        written = []
        try:
            for scenario in scenarios:
                meta = update_reference(scenario, args.references, args.out)
                written.append(meta)
                print(f"{scenario.name}: wrote reference {args.references / scenario.name} "
                      f"({meta.samples} samples, {len(meta.signals)} signals, {meta.start_s:g}-{meta.end_s:g} s)",
                      file=sys.stderr if args.json else sys.stdout, flush=True)
        except KeyboardInterrupt as stopped:  # the references written are whole, the others as they were
            raise KeyboardInterrupt("; ".join(
                [f"{len(written)} of {len(scenarios)} references written", *([str(stopped)] if str(stopped) else []),
                 "the other references are as they were"])) from None
        if args.json:
            from sortie.io import to_json

            print(to_json([meta.to_dict() for meta in written]), end="")
        return EXIT_OK
    invalid: list[InvalidScenario] = []
    scenarios = _scenarios(args, invalid)
    if not scenarios and not invalid:
        raise AnalysisError(f"no references in {args.references} and no FILE given "
                            f"(make references with `sortie check --update scenarios/*.toml`)")
    manifest = load_manifest(args.references / MANIFEST_NAME)
    results: list[CheckResult | InvalidScenario] = list(invalid)
    for entry in invalid:
        print(f"sortie check: error: {entry.error}", file=sys.stderr)
    checked = []
    try:
        for scenario in scenarios:
            checked.append(check_scenario_reference(scenario, args.references, args.out, manifest,
                                                    plots=not args.no_plots))
            print_check_progress(checked[-1], args.json)
    except KeyboardInterrupt as stopped:  # Ctrl-C stops the check; what was checked is reported as checked
        unchecked = [UncheckedScenario(s.name) for s in scenarios[len(checked):]]
        finish_check_report(args, results + checked + unchecked, interrupted=True)
        names = ", ".join(r.scenario for r in checked)
        raise KeyboardInterrupt("; ".join(
            [f"{len(checked)} of {len(scenarios)} scenarios checked" + (f" ({names})" if names else ""),
             *([str(stopped)] if str(stopped) else []),
             *([f"not checked: {', '.join(u.scenario for u in unchecked)}"] if unchecked else [])])) from None
    status = finish_check_report(args, results + checked)
    return EXIT_BAD_INPUT if invalid else status


def _check_csv(args: argparse.Namespace) -> int:
    from sortie.runner.record.csv_import import import_reference
    from sortie.runner.record.manifest import MANIFEST_NAME, load_manifest
    from sortie.runner.studies.check import check_against_csv

    if args.against is None:
        raise AnalysisError("--mapping and --map need --against CSV")
    if len(args.files) != 1:
        raise AnalysisError(f"--against compares one scenario; got {len(args.files)} FILE arguments")
    mapping = column_mapping(args.mapping, args.maps)
    (scenario,) = _scenarios(args)
    if len(args.against) > 1:
        return _check_sources(args, scenario, mapping)
    args.against = args.against[0]
    if args.update:
        meta = import_reference(scenario.name, args.against, mapping.columns, mapping.units, mapping.time_column,
                                args.references)
        print(f"{scenario.name}: imported {args.against} as its reference ({meta.samples} samples, "
              f"signals {', '.join(meta.signals)})", file=sys.stderr if args.json else sys.stdout)
        if args.json:
            from sortie.io import to_json

            print(to_json([meta.to_dict()]), end="")
        return EXIT_OK
    result = check_against_csv(scenario, args.against, mapping.columns, mapping.units, mapping.time_column,
                               args.out, load_manifest(args.references / MANIFEST_NAME), plots=not args.no_plots)
    print_check_progress(result, args.json)
    return finish_check_report(args, [result])


def _check_sources(args: argparse.Namespace, scenario: Scenario, mapping: ColumnMapping) -> int:
    from sortie.runner.record.manifest import MANIFEST_NAME, load_manifest
    from sortie.runner.record.sources import import_sources
    from sortie.runner.studies.check import check_against_sources

    files = {}
    for path in args.against:
        if path.stem in files:
            raise AnalysisError(f"--against: {files[path.stem]} and {path} have the same stem {path.stem!r}, "
                                "which names the source; expected one file per stem")
        files[path.stem] = path
    if args.update:
        meta = import_sources(scenario.name, files, mapping, args.references)
        print(f"{scenario.name}: imported {len(meta.sources)} sources as its reference "
              f"({', '.join(entry.name for entry in meta.sources)})", file=sys.stderr if args.json else sys.stdout)
        if args.json:
            from sortie.io import to_json

            print(to_json([meta.to_dict()]), end="")
        return EXIT_OK
    result = check_against_sources(scenario, files, mapping, args.out, load_manifest(args.references / MANIFEST_NAME),
                                   plots=not args.no_plots)
    print_check_progress(result, args.json)
    return finish_check_report(args, [result])


def column_mapping(mapping_file: Path | None, maps: list[str]) -> ColumnMapping:
    """The CSV column mapping of the command line: the file's, then the ``--map`` items."""
    from sortie.runner.record.csv_import import load_column_mapping, parse_column_maps

    base = load_column_mapping(mapping_file) if mapping_file is not None else None
    return parse_column_maps(maps, base) if maps or base is None else base


@dataclass(frozen=True)
class InvalidScenario:
    """A FILE argument that is no valid scenario: an *error* in the report (not a failure), nothing flown."""

    scenario: str  # the argument as given
    error: str
    wall_time_s: float = 0.0
    passed = False
    verdict = "ERROR"  # in the summary table
    error_type = "ScenarioError"  # in the JUnit report

    def to_dict(self) -> dict:
        return {"scenario": self.scenario, "report": None, "error": self.error, "wall_time_s": self.wall_time_s}


@dataclass(frozen=True)
class UncheckedScenario(InvalidScenario):
    """A scenario that Ctrl-C (or SIGTERM) left unchecked: in flight then, or not flown yet."""

    error: str = "interrupted before it was checked"
    verdict = "interrupted"
    error_type = "Interrupted"


def _scenarios(args: argparse.Namespace, invalid: list[InvalidScenario] | None = None) -> list[Scenario]:
    """The scenarios to check, all loaded (and so validated) before any is flown.

    With ``invalid``, a scenario that does not load is appended there instead of raising.
    """
    from sortie import project
    from sortie.runner.record.references import list_references
    from sortie.runner.scenario.parse import load_scenario

    names = args.files or list_references(args.references)
    scenarios = []
    for item in names:
        started = time.perf_counter()
        try:
            scenarios.append(load_scenario(project.resolve_file(item, project.SCENARIOS, args.scenarios)))
        except ScenarioError as exc:
            if invalid is None:
                raise
            invalid.append(InvalidScenario(str(item), str(exc), time.perf_counter() - started))
    return scenarios


def print_check_progress(result: CheckResult, to_stderr: bool = False) -> None:
    """One line per checked scenario as it finishes (on standard error under --json)."""
    report = result.report
    verdict = "ERROR" if result.error else "pass" if report.passed else "FAIL"
    failing = [s for s in report.failing_signals]
    detail = f"  {result.error}" if result.error else f"  failing: {', '.join(failing)}" if failing else ""
    known = getattr(report, "known_outside_signals", ())  # a multi-source report
    if known and not result.error:
        detail += f"  known outside: {', '.join(known)}"
    floor = getattr(report, "floor_signals", ())  # a multi-source report: within only by the tolerance floor
    if floor and not result.error:
        detail += f"  within by the tolerance floor only: {', '.join(floor)}"
    flags = f"  [{'; '.join(report.provenance_flags)}]" if report.provenance_flags else ""
    print(f"{report.scenario:32s} {verdict}  {len(report.rows):3d} rows  {result.wall_time_s:6.2f} s{detail}{flags}",
          file=sys.stderr if to_stderr else sys.stdout, flush=True)


def finish_check_report(args: argparse.Namespace, results: Sequence[CheckResult | InvalidScenario], interrupted: bool = False) -> int:
    """Write the JUnit report, print the summary (or the JSON: not when ``interrupted``, where the
    failure document is standard output's one document); returns the exit status."""
    if args.junit is not None:
        write_junit(results, args.junit)
    if args.json and interrupted:
        return EXIT_FAILURE
    if args.json:
        from sortie.io import to_json

        print(to_json([r.to_dict() for r in results]), end="")
    else:
        _print_summary(results, args.verbose)
    return EXIT_OK if all(r.passed for r in results) else EXIT_FAILURE


def _print_summary(results: Sequence[CheckResult | InvalidScenario], verbose: bool) -> None:
    from sortie.runner.cli.tables import print_table

    for result in results:
        if isinstance(result, InvalidScenario) or result.error:
            continue
        if verbose or not result.passed or getattr(result.report, "has_known", False):  # multi-source: say what is known
            print(result.report.format_table(failing_only=not verbose))
            if result.obtained_path:
                print(f"  obtained history: {result.obtained_path}")
            for path in result.plot_paths:
                print(f"  plot: {path}")
    rows = []
    for result in results:
        if isinstance(result, InvalidScenario) or result.error:
            rows.append((result.scenario, getattr(result, "verdict", "ERROR"), "-", result.error, "-", "-"))
            continue
        report = result.report
        rows.append((report.scenario, "pass" if report.passed else "FAIL", str(len(report.rows)),
                     ", ".join(report.failing_signals) or "-", _worst(report), "; ".join(report.provenance_flags) or "-"))
    print_table("sortie check", ("scenario", "result", "rows", "failing", "max err / abs tol", "flags"), rows)
    unchecked = sum(isinstance(r, UncheckedScenario) for r in results)
    errors = sum(1 for r in results if isinstance(r, InvalidScenario) or r.error) - unchecked
    failed = sum(not r.passed for r in results) - errors - unchecked
    print(f"{len(results) - failed - errors - unchecked} passed, {failed} failed, {errors} errors"
          + (f", {unchecked} not checked (interrupted)" if unchecked else ""))


def _worst(report: RegressionReport) -> str:
    """The row closest to (or furthest past) its absolute tolerance, as "ratio signal"."""
    if hasattr(report, "worst"):  # a multi-source report: the signal furthest outside its band
        return report.worst()
    rows = [r for r in report.rows if r.signal != TIME_COLUMN and r.time_of_max_s is not None]
    if not rows:
        return "-"
    if all(r.max_abs_error == 0 for r in rows):
        return "identical"
    ratio, signal = max((r.max_abs_error / r.abs_tol if r.abs_tol > 0 else float("inf"), r.signal) for r in rows)
    return f"{ratio:.2g} {signal}"


def write_junit(results: Sequence[CheckResult | InvalidScenario], path: Path | str,
                suite: str = "sortie check") -> Path:
    """Write a JUnit XML file: one test case per scenario, with its ``time`` [s].

    A scenario whose history differs from its reference is a *failure* listing the failing
    signals; one that could not be checked (an invalid scenario, a trim failure or another error
    while flying) is an *error*. Provenance flags and the known-outside signals of a multi-source
    reference (with their verdict and cause) go to the case's ``system-out``.
    """
    path = Path(path)
    errors = sum(1 for r in results if isinstance(r, InvalidScenario) or r.error)
    failures = sum(not r.passed for r in results) - errors
    total_s = f"{sum(r.wall_time_s for r in results):.3f}"
    counts = dict(tests=str(len(results)), failures=str(failures), errors=str(errors), time=total_s)
    root = ET.Element("testsuites", name=suite, **counts)
    suite_element = ET.SubElement(root, "testsuite", name=suite, **counts)
    for result in results:
        case = ET.SubElement(suite_element, "testcase", classname="sortie.check", name=result.scenario,
                             time=f"{result.wall_time_s:.3f}")
        if isinstance(result, InvalidScenario):
            ET.SubElement(case, "error", type=result.error_type, message=result.error).text = result.error
            continue
        report = result.report
        if result.error:
            ET.SubElement(case, "error", type="RunError", message=result.error).text = result.error
        elif not report.passed:
            failure = ET.SubElement(case, "failure", type="RegressionMismatch",
                                    message="failing signals: " + ", ".join(report.failing_signals))
            failure.text = report.format_table(failing_only=True)
        notes = list(report.provenance_flags) + [f"{row.signal}: {row.explanation()}" for row in report.rows
                                                 if getattr(row, "known", None) is not None]
        if notes:
            ET.SubElement(case, "system-out").text = "\n".join(notes)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path) as file:  # whole or the old one, even if Ctrl-C comes while it is written
        ET.ElementTree(root).write(file, encoding="utf-8", xml_declaration=True)
    return path
