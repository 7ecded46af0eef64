"""``sortie sweep FILE``: fly a scenario over many conditions, on local processes or a Dask cluster."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sortie.io import to_json
from sortie.runner.cli.options import OUTPUT_LOCATION, worker_count
from sortie.runner.cli.status import EXIT_FAILURE, EXIT_OK


def add_commands(subparsers) -> None:
    sweep = subparsers.add_parser("sweep", help="fly every case of a sweep file in parallel; one table of results")
    sweep.add_argument("file", metavar="FILE", help="a sweep file (.toml), a scenario with a [sweep] table, or the name "
                       "of a sweep in sweeps/ or the shipped examples (`sortie examples`)")
    sweep.add_argument("--out", type=OUTPUT_LOCATION, default=Path("runs"), metavar="DIR|URL",
                       help="parent of the sweep's folder <DIR>/<sweep name> (default runs/): a folder, or a store's "
                            "URL (s3://bucket/prefix, gs://..., file://...) that every worker writes its cases to")
    sweep.add_argument("--resume", action="store_true",
                       help="keep the cases an earlier run of this sweep finished (same case hash) and fly the rest")
    where = sweep.add_mutually_exclusive_group()
    where.add_argument("--workers", type=worker_count, default=None, metavar="N",
                       help="local worker processes (default: the CPU count; at most 4 per CPU)")
    where.add_argument("--dask", default=None, metavar="ADDRESS",
                       help="run on the Dask scheduler at ADDRESS (e.g. tcp://127.0.0.1:8786); --out must be "
                            "a store's URL or a folder on a file system the workers share")
    sweep.add_argument("--plot", action=argparse.BooleanOptionalAction, default=None,
                       help="draw the summary plot (default: [sweep] plot in the project's sortie.toml, else yes)")
    sweep.add_argument("--fail-on-error", action="store_true",
                       help="exit with status 1 when any case failed (default: failed cases are rows in the table)")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    sweep.add_argument("--json", action="store_true", help="print the result as JSON")
    sweep.set_defaults(handler=_sweep)


def _sweep(args: argparse.Namespace) -> int:
    from sortie.runner.record.interrupts import keyboard_interrupt_handlers

    with keyboard_interrupt_handlers():  # Ctrl-C is 130 from start-up to the summary, whatever SIGINT was inherited as
        return _sweep_with_handlers(args)


def _sweep_with_handlers(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from sortie.project import SWEEPS, project_settings, resolve_file
    from sortie.runner.studies.sweep import run_sweep
    from sortie.runner.studies.sweep_file import load_sweep

    sweep = load_sweep(resolve_file(args.file, SWEEPS))
    plot = project_settings().sweep_plot if args.plot is None else args.plot
    quiet = args.quiet or args.json
    console = Console(stderr=True, quiet=quiet)
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[last]}"),
                  TimeElapsedColumn(), TimeRemainingColumn(), console=console, transient=True, disable=quiet) as progress:
        task = progress.add_task(sweep.name, total=sweep.case_count, last="")

        def report(done: int, total: int, row) -> None:
            progress.update(task, completed=done, last=f"{row['name']}: {row['status']}")

        result = run_sweep(sweep, args.out, workers=args.workers, dask_address=args.dask, progress=report,
                           plot=plot, resume=args.resume)
    failed = result.failed
    if args.json:
        print(to_json(result.to_dict()), end="")
    elif not args.quiet:
        record = result.record
        counts = ", ".join(f"{n} {status}" for status, n in record.status_counts.items())
        print(f"{sweep.name}: {len(result.table)} cases ({counts}) in {record.wall_time_s:.1f} s on {record.executor}")
        for row in failed.to_dict(orient="records"):
            print(f"  case {row['case']} ({row['name']}): {row['status']}: {row['error']}", file=sys.stderr)
        scaling = record.scaling
        if scaling is not None:
            fit = scaling.fit
            print(f"scaling: {scaling.y} ~ {scaling.x}^p: " + (
                f"not fitted ({scaling.error})" if fit is None else
                f"p = {fit.exponent:.3f} +- {fit.exponent_std:.3f} (r^2 = {fit.r_squared:.4f}, "
                f"{fit.n_points} cases) against the expected {scaling.expected_exponent:g}"))
        for stats in record.statistics:
            print(statistics_line(stats))
        plots = [p for p in (record.summary_plot, scaling.plot_path if scaling else None, record.convergence_plot) if p]
        if record.resumed_cases:
            print(f"resumed: {record.resumed_cases} cases kept from the earlier run, "
                  f"{len(result.table) - record.resumed_cases} flown")
        print(f"wrote {result.results_path}" + "".join(f", {p}" for p in plots) + f"; runs in {result.out_dir}/cases")
    return EXIT_FAILURE if args.fail_on_error and len(failed) else EXIT_OK


def statistics_line(stats) -> str:
    """One result's Monte Carlo statistics in a line: estimates with their [low, high] intervals."""
    from sortie.formatting import format_number

    def shown(e) -> str:
        return f"{format_number(e.value, '.5g')} [{format_number(e.low, '.5g')}, {format_number(e.high, '.5g')}]"

    parts = [f"mean {shown(stats.mean)}", f"sd {shown(stats.std)}"]
    parts += [f"p{p:g} {shown(e)}" for p, e in stats.percentiles.items()]
    line = f"{stats.result}: {stats.cases} cases ({stats.missing} without a value), {stats.confidence:.0%} intervals: "
    line += ", ".join(parts)
    if stats.exceedance is not None:
        e = stats.exceedance
        line += (f"; P({'>' if e.above else '<'} {format_number(e.limit, '.6g')}) {shown(e.probability)} "
                 f"({e.count} of {e.cases}, Clopper-Pearson)")
    return line
