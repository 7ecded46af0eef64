"""``sortie check [FILE...]``: fly scenarios and compare each trace with its reference history.

Exit status 0 when every scenario passes, 1 when any fails, 2 on bad input (via ``sortie.runner.cli``).
"""

from __future__ import annotations

import argparse
import sys
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from sortie.errors import AnalysisError
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK
from sortie.trace import TIME_COLUMN

if TYPE_CHECKING:
    from sortie.analysis.regression import RegressionReport
    from sortie.runner.record.csv_import import ColumnMapping
    from sortie.runner.scenario.model import Scenario
    from sortie.runner.studies.check import CheckResult


def add_commands(subparsers) -> None:
    check = subparsers.add_parser(
        "check", help="compare scenario runs with their reference histories (regression check)",
        description="Fly scenarios and compare each trace with its reference in references/<name>/. "
                    "With no FILE, every scenario that has a reference.")
    check.add_argument("files", nargs="*", metavar="FILE",
                       help="scenario files (.toml) or scenario names (default: all with a reference)")
    check.add_argument("--update", action="store_true",
                       help="write or rewrite the references instead of checking (with no FILE: the existing ones)")
    check.add_argument("--junit", type=Path, metavar="FILE", help="also write a JUnit XML report (for CI)")
    check.add_argument("--references", type=Path, metavar="DIR", help="the reference store (default references/ in the project folder: the working directory or $SORTIE_PROJECT)")
    check.add_argument("--scenarios", type=Path, metavar="DIR",
                       help="where scenario names are looked up before the shipped examples (default scenarios/ in the project folder)")
    check.add_argument("--out", type=Path, default=Path("runs/check"), metavar="DIR",
                       help="parent of the check runs' directories (default runs/check)")
    check.add_argument("--no-plots", action="store_true", help="no overlay plots of failing signals")
    check.add_argument("--verbose", action="store_true", help="print every signal's row, not only failing ones")
    check.add_argument("--json", action="store_true", help="print the reports as JSON")
    csv = check.add_argument_group("references from other tools (one FILE)")
    csv.add_argument("--against", type=Path, metavar="CSV",
                     help="compare with this CSV history (with --update: store it as the reference)")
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
    scenarios = _scenarios(args)
    if not scenarios:
        print(f"sortie check: no references in {args.references} and no FILE given "
              f"(make references with `sortie check --update scenarios/*.toml`)", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.update:
        for scenario in scenarios:
            meta = update_reference(scenario, args.references, args.out)
            print(f"{scenario.name}: wrote reference {args.references / scenario.name} "
                  f"({meta.samples} samples, {len(meta.signals)} signals, {meta.start_s:g}-{meta.end_s:g} s)",
                  flush=True)
        return EXIT_OK
    manifest = load_manifest(args.references / MANIFEST_NAME)
    results = []
    for scenario in scenarios:
        result = check_scenario_reference(scenario, args.references, args.out, manifest, plots=not args.no_plots)
        results.append(result)
        _progress(result)
    return _finish(args, results)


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
    if args.update:
        meta = import_reference(scenario.name, args.against, mapping.columns, mapping.units, mapping.time_column,
                                args.references)
        print(f"{scenario.name}: imported {args.against} as its reference ({meta.samples} samples, "
              f"signals {', '.join(meta.signals)})")
        return EXIT_OK
    result = check_against_csv(scenario, args.against, mapping.columns, mapping.units, mapping.time_column,
                               args.out, load_manifest(args.references / MANIFEST_NAME), plots=not args.no_plots)
    _progress(result)
    return _finish(args, [result])


def column_mapping(mapping_file: Path | None, maps: list[str]) -> ColumnMapping:
    """The CSV column mapping of the command line: the file's, then the ``--map`` items."""
    from sortie.runner.record.csv_import import load_column_mapping, parse_column_maps

    base = load_column_mapping(mapping_file) if mapping_file is not None else None
    return parse_column_maps(maps, base) if maps or base is None else base


def _scenarios(args: argparse.Namespace) -> list[Scenario]:
    """The scenarios to check, all loaded (and so validated) before any is flown."""
    from sortie import project
    from sortie.runner.record.references import list_references
    from sortie.runner.scenario.parse import load_scenario

    names = args.files or list_references(args.references)
    scenarios = []
    for item in names:
        scenarios.append(load_scenario(project.resolve_file(item, project.SCENARIOS, args.scenarios)))
    return scenarios


def _progress(result: CheckResult) -> None:
    report = result.report
    verdict = "pass" if report.passed else "FAIL"
    failing = [s for s in report.failing_signals]
    detail = f"  failing: {', '.join(failing)}" if failing else ""
    flags = f"  [{'; '.join(report.provenance_flags)}]" if report.provenance_flags else ""
    print(f"{report.scenario:32s} {verdict}  {len(report.rows):3d} rows  {result.wall_time_s:6.2f} s{detail}{flags}",
          flush=True)


def _finish(args: argparse.Namespace, results: list[CheckResult]) -> int:
    reports = [r.report for r in results]
    if args.junit is not None:
        write_junit(reports, args.junit)
    if args.json:
        from sortie.io import to_json

        print(to_json([r.to_dict() for r in results]), end="")
    else:
        _print_summary(results, args.verbose)
    return EXIT_OK if all(r.passed for r in results) else EXIT_FAILURE


def _print_summary(results: list[CheckResult], verbose: bool) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    for result in results:
        if verbose or not result.passed:
            console.print(result.report.format_table(failing_only=not verbose), markup=False, highlight=False)
            if result.obtained_path:
                console.print(f"  obtained history: {result.obtained_path}", markup=False, highlight=False)
            for path in result.plot_paths:
                console.print(f"  plot: {path}", markup=False, highlight=False)
    table = Table(title="sortie check")
    for column in ("scenario", "result", "rows", "failing", "max err / abs tol", "flags"):
        table.add_column(column)
    for result in results:
        report = result.report
        worst = _worst(report)
        table.add_row(report.scenario, "pass" if report.passed else "[red]FAIL[/red]", str(len(report.rows)),
                      ", ".join(report.failing_signals) or "-", worst, "; ".join(report.provenance_flags) or "-")
    console.print(table)
    failed = sum(not r.passed for r in results)
    console.print(f"{len(results) - failed} passed, {failed} failed")


def _worst(report: RegressionReport) -> str:
    """The row closest to (or furthest past) its absolute tolerance, as "ratio signal"."""
    rows = [r for r in report.rows if r.signal != TIME_COLUMN and r.time_of_max_s is not None]
    if not rows:
        return "-"
    if all(r.max_abs_error == 0 for r in rows):
        return "identical"
    ratio, signal = max((r.max_abs_error / r.abs_tol if r.abs_tol > 0 else float("inf"), r.signal) for r in rows)
    return f"{ratio:.2g} {signal}"


def write_junit(reports: Sequence[RegressionReport], path: Path | str, suite: str = "sortie check") -> Path:
    """Write a JUnit XML file: one test case per scenario, failures listing the failing signals."""
    path = Path(path)
    failures = sum(not r.passed for r in reports)
    root = ET.Element("testsuites", name=suite, tests=str(len(reports)), failures=str(failures))
    suite_element = ET.SubElement(root, "testsuite", name=suite, tests=str(len(reports)),
                                  failures=str(failures), errors="0")
    for report in reports:
        case = ET.SubElement(suite_element, "testcase", classname="sortie.check", name=report.scenario)
        if not report.passed:
            failure = ET.SubElement(case, "failure", type="RegressionMismatch",
                                    message="failing signals: " + ", ".join(report.failing_signals))
            failure.text = report.format_table(failing_only=True)
        if report.provenance_flags:
            ET.SubElement(case, "system-out").text = "\n".join(report.provenance_flags)
    path.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path
