"""The ``sortie`` command: each subcommand parses, calls one library function, prints the result."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence

from runner import cli_check, cli_linear, cli_linearize, cli_modes, cli_roll, cli_static_margin, cli_sweep, cli_view
from sortie.errors import SortieError

EXIT_OK = 0
EXIT_FAILURE = 1  # the command ran and the answer is "no" (trim failed, check failed, ...)
EXIT_BAD_INPUT = 2  # a file, name or value given to the command is invalid


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except SortieError as exc:
        print(f"sortie {args.command}: error: {exc}", file=sys.stderr)
        return _exit_status(exc)


def _exit_status(exc: SortieError) -> int:
    from sortie.errors import AnalysisError, ModelError, ScenarioError, SweepError

    return EXIT_BAD_INPUT if isinstance(exc, (AnalysisError, ModelError, ScenarioError, SweepError)) else EXIT_FAILURE


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sortie", description="Flight scenario runner on JSBSim.")
    parser.add_argument("--version", action="version", version=f"sortie {_version()}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    build = commands.add_parser("build-aircraft", help="write JSBSim XML from aircraft source tables")
    build.add_argument("names", nargs="*", metavar="NAME", help="aircraft to build (default: all)")
    build.add_argument("--check", action="store_true", help="only report whether the files are up to date")
    build.set_defaults(handler=_build_aircraft)

    trim = commands.add_parser("trim", help="trim an aircraft in straight flight and print the equilibrium")
    trim.add_argument("aircraft", metavar="AIRCRAFT", help="sortie aircraft (f18, pss) or stock JSBSim aircraft")
    trim.add_argument("--mach", type=float, required=True, help="Mach number")
    trim.add_argument("--altitude-ft", type=float, required=True, help="altitude above sea level [ft]")
    trim.add_argument("--gamma-deg", type=float, default=0.0, help="flight-path angle [deg] (default 0)")
    trim.add_argument("--heading-deg", type=float, default=0.0, help="true heading [deg] (default 0)")
    trim.add_argument("--json", action="store_true", help="print the result as JSON")
    trim.set_defaults(handler=_trim)
    run = commands.add_parser("run", help="fly scenario files or JSBSim scripts; one run directory each")
    run.add_argument("files", nargs="+", metavar="FILE", help="scenario files (.toml) or JSBSim <runscript> files (.xml)")
    run.add_argument("--out", default="runs", metavar="DIR", help="parent of the run directories (default runs/)")
    run.add_argument("--quiet", action="store_true", help="no progress bar or summary table")
    run.add_argument("--live", action="store_true",
                     help="stream into a Rerun viewer: spawned where a display exists, else served on 127.0.0.1")
    run.add_argument("--rrd", metavar="PATH", default=None,
                     help="save the Rerun recording (with several files: PATH/<scenario>.rrd)")
    run.add_argument("--port", type=int, default=9876, help="Rerun viewer or server port on 127.0.0.1 (default 9876)")
    run.set_defaults(handler=_run)

    validate = commands.add_parser("validate", help="check scenario files without running them")
    validate.add_argument("files", nargs="+", metavar="FILE", help="scenario files (.toml) or JSBSim scripts (.xml)")
    validate.set_defaults(handler=_validate)
    cli_linearize.add_commands(commands)
    cli_linear.add_commands(commands)
    cli_modes.add_commands(commands)
    cli_static_margin.add_commands(commands)
    cli_sweep.add_commands(commands)
    cli_check.add_commands(commands)
    cli_roll.add_commands(commands)
    cli_view.add_commands(commands)
    return parser


def _run(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.table import Table

    from runner.run import check_scenario, run_scenario
    from runner.runscript import check_script, is_jsbsim_script, run_script
    from runner.scenario import load_scenario

    rerun = args.live or args.rrd is not None
    sinks = []

    def sink_for(name: str):  # made when the run starts: a fresh recording per run
        if not rerun:
            return None
        from pathlib import Path

        from runner.rerun_sink import RerunSink

        rrd = None
        if args.rrd is not None:
            rrd = Path(args.rrd) / f"{name}.rrd" if len(args.files) > 1 else Path(args.rrd)
        sink = RerunSink(name, live=args.live, rrd_path=rrd, port=args.port + len(sinks), linger=True)
        sinks.append(sink)
        return sink

    jobs = []  # (name, duration [s], run) for every file, all checked before anything runs
    for path in args.files:
        if is_jsbsim_script(path):
            if rerun:
                print(f"sortie run: error: {path}: --live and --rrd need a scenario file, not a JSBSim script",
                      file=sys.stderr)
                return EXIT_BAD_INPUT
            info = check_script(path)
            jobs.append((info.name, info.end_s, lambda report, path=path: run_script(path, args.out, on_progress=report)))
        else:
            scenario = load_scenario(path)
            check_scenario(scenario)
            jobs.append((scenario.name, scenario.duration_s,
                         lambda report, scenario=scenario: run_scenario(scenario, args.out, on_progress=report,
                                                                        sink=sink_for(scenario.name))))
    console = Console(stderr=True, quiet=args.quiet)
    results = []
    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[sim]}"),
                  TimeElapsedColumn(), console=console, transient=True, disable=args.quiet) as progress:
        for name, duration_s, run in jobs:
            task = progress.add_task(name, total=duration_s, sim="")
            started = time.perf_counter()

            def report(sim_s: float, duration_s: float, task=task, started=started) -> None:
                speed = sim_s / max(time.perf_counter() - started, 1e-9)
                progress.update(task, completed=sim_s, sim=f"t = {sim_s:6.1f} / {duration_s:g} s, {speed:5.0f}x real time")

            results.append(run(report))
            progress.remove_task(task)
    table = Table(title="sortie run")
    for column in ("scenario", "status", "stop reason", "sim time [s]", "wall time [s]", "run directory"):
        table.add_column(column, overflow="fold")
    for result in results:
        record = result.record
        table.add_row(record.scenario_name, record.status, record.stop_reason, f"{record.end_time_s:.2f}",
                      f"{record.wall_time_s:.2f}", str(result.run_dir))
    Console(quiet=args.quiet).print(table)
    for result in results:  # the figures a take-off or landing scenario reports
        if result.record.field_performance:
            from runner.field_performance import summary_line

            Console(quiet=args.quiet).print(f"{result.record.scenario_name}: {summary_line(result.record.field_performance)}")
        for entry in result.record.stores:  # and a bomb drop's
            from runner.stores import summary_line as store_line

            Console(quiet=args.quiet).print(f"{result.record.scenario_name}: {store_line(entry)}")
    failed = [r for r in results if r.record.status in ("failed", "interrupted")]
    if sinks:  # a served recording stays up for viewers until Ctrl-C, unless a run was interrupted
        from runner.rerun_sink import wait_while_serving

        wait_while_serving(sinks, wait=not any(r.record.status == "interrupted" for r in results))
    return EXIT_FAILURE if failed else EXIT_OK


def _validate(args: argparse.Namespace) -> int:
    from runner.run import check_scenario
    from runner.runscript import check_script, is_jsbsim_script
    from runner.scenario import load_scenario

    status = EXIT_OK
    for path in args.files:
        try:
            if is_jsbsim_script(path):
                check_script(path)
            else:
                check_scenario(load_scenario(path))
            print(f"{path}: ok")
        except SortieError as exc:
            print(f"{path}: {exc}", file=sys.stderr)
            status = EXIT_BAD_INPUT
    return status


def _build_aircraft(args: argparse.Namespace) -> int:
    from aircraft import build_aircraft, list_aircraft_tables, load_aircraft_table, render_aircraft_files

    names = args.names or list_aircraft_tables()
    stale = []
    for name in names:
        if args.check:
            table = load_aircraft_table(name)
            for relative, text in render_aircraft_files(table).items():
                path = table.directory / relative
                if not path.is_file() or path.read_text(encoding="utf-8") != text:
                    stale.append(path)
        else:
            for path in build_aircraft(name):
                print(f"wrote {path}")
    for path in stale:
        print(f"out of date: {path} (run `sortie build-aircraft`)")
    return EXIT_FAILURE if stale else EXIT_OK


def _trim(args: argparse.Namespace) -> int:
    from runner.trim import trim_aircraft

    result = trim_aircraft(args.aircraft, args.mach, args.altitude_ft, args.gamma_deg, args.heading_deg)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return EXIT_OK
    print(f"{result.aircraft}: {result.mode} trim")
    for title, values in (("state", result.state), ("commands", result.commands),
                          ("surfaces", result.surfaces), ("residuals", result.residuals)):
        print(f"  {title}:")
        for key, value in values.items():
            print(f"    {key:28s} {value: .6g}")
    return EXIT_OK


def _version() -> str:
    from sortie import __version__

    return __version__


if __name__ == "__main__":
    sys.exit(main())
