"""``sortie run FILE...``: fly scenario files or JSBSim scripts into run directories."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from sortie.runner.cli.options import OUTPUT_LOCATION, OUTPUT_PATH, PORT, RERUN_DEFAULT_PORT, host_port
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK


def add_commands(subparsers) -> None:
    run = subparsers.add_parser("run", help="fly scenario files or JSBSim scripts; one run directory each")
    run.add_argument("files", nargs="+", metavar="FILE", help="scenario files (.toml), JSBSim <runscript> files (.xml), or names of scenarios in "
                          "scenarios/ or the shipped examples (`sortie examples`)")
    run.add_argument("--out", type=OUTPUT_LOCATION, default="runs", metavar="DIR|URL",
                     help="parent of the run directories (default runs/): a folder, or a store's URL (s3://bucket/prefix)")
    run.add_argument("--quiet", action="store_true", help="no progress bar or summary table")
    run.add_argument("--plot", action=argparse.BooleanOptionalAction, default=None,
                     help="draw plot.png in each run directory (default: [run] plot in the project's sortie.toml, "
                          "else yes); the plot is most of a short run's time")
    run.add_argument("--live", action="store_true",
                     help="stream into a Rerun viewer: spawned where a display exists, else served on 127.0.0.1")
    run.add_argument("--rrd", type=OUTPUT_PATH, metavar="PATH", default=None,
                     help="save the Rerun recording (with several files: PATH/<scenario>.rrd)")
    run.add_argument("--port", type=PORT, default=None, help=f"with --live: the Rerun viewer or server port on 127.0.0.1 "
                                                            f"(default {RERUN_DEFAULT_PORT})")
    run.add_argument("--flightgear", type=host_port("127.0.0.1"), nargs="?", const=("127.0.0.1", 5550),
                     default=None, metavar="[HOST:]PORT",
                     help="send the flight to FlightGear by JSBSim's own FlightGear output, FGNetFDM over UDP at the "
                          "log rate (default 127.0.0.1:5550; docs/flightgear.md)")
    run.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    if args.port is not None and not args.live:  # the port only serves a live viewer: say so rather than ignore it
        print("sortie run: error: argument --port: only with --live (the port of the Rerun viewer or server)", file=sys.stderr)
        return EXIT_BAD_INPUT
    args.port = RERUN_DEFAULT_PORT if args.port is None else args.port

    from rich.console import Console
    from rich.markup import escape
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from sortie.project import project_settings, resolve_file
    from sortie.runner.flight.runscript import check_script, is_jsbsim_script
    from sortie.runner.pipeline import run_steps
    from sortie.runner.run import RunInterrupted, check_scenario, run_scenario, run_script
    from sortie.runner.scenario.parse import load_scenario

    rerun = args.live or args.rrd is not None
    if args.rrd is not None:
        _check_rrd(Path(args.rrd), len(args.files))
    after = run_steps(project_settings().run_plot if args.plot is None else args.plot)
    sinks = []

    def sink_for(name: str):  # made when the run starts: a fresh recording per run
        if not rerun:
            return None
        from sortie.runner.viz.rerun_sink import RerunSink

        rrd = None
        if args.rrd is not None:
            rrd = Path(args.rrd) / f"{name}.rrd" if len(args.files) > 1 else Path(args.rrd)
        sink = RerunSink(name, live=args.live, rrd_path=rrd, port=args.port + len(sinks), linger=True)
        sinks.append(sink)
        return sink

    if args.live:  # served (no display): every run's port must be free before the first flies
        from sortie.runner.viz.rerun_sink import check_port_free, display_available

        if not display_available():
            for index in range(len(args.files)):
                check_port_free(args.port + index)
    from sortie.runner.record.out_store import RunOutput

    output = RunOutput(args.out)  # a store's URL: flown into a local folder, each run uploaded when it ends
    jobs = []  # (name, duration [s], run) for every file, all checked before anything runs
    for item in args.files:
        path = resolve_file(item)
        if is_jsbsim_script(path):
            if rerun or args.flightgear is not None:
                print(f"sortie run: error: {path}: --live, --rrd and --flightgear need a scenario file, not a JSBSim "
                      "script", file=sys.stderr)
                return EXIT_BAD_INPUT
            info = check_script(path)
            jobs.append((info.name, info.end_s, lambda report, path=path: run_script(path, output.folder, on_progress=report, after=after)))
        else:
            plan = check_scenario(load_scenario(path))
            if args.flightgear is not None:
                from sortie.runner.flight.flightgear import send_to_flightgear

                send_to_flightgear(plan.fdm, *args.flightgear, plan.scenario.log.rate_hz)
            jobs.append((plan.scenario.name, plan.scenario.duration_s,
                         lambda report, plan=plan: run_scenario(plan, output.folder, on_progress=report, after=after,
                                                                sink=sink_for(plan.scenario.name))))
    console = Console(stderr=True, quiet=args.quiet)
    results, kept, cut_short = [], [], []  # kept: where each run folder is (its URL in a store);
    # cut_short: flown, then Ctrl-C while its plots and figures were made
    try:
        with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[sim]}"),
                      TimeElapsedColumn(), console=console, transient=True, disable=args.quiet) as progress:
            for name, duration_s, run in jobs:
                task = progress.add_task(escape(name), total=duration_s, sim="")
                started = time.perf_counter()

                def report(sim_s: float, duration_s: float, task=task, started=started) -> None:
                    speed = sim_s / max(time.perf_counter() - started, 1e-9)
                    progress.update(task, completed=sim_s, sim=f"t = {sim_s:6.1f} / {duration_s:g} s, {speed:5.0f}x real time")

                try:
                    results.append(run(report))
                except RunInterrupted as stopped:  # flown, then stopped while plotting: finished on disk
                    results.append(stopped.result)
                    cut_short.append(stopped.result.record.scenario_name)
                    raise
                if results[-1].record.status == "interrupted":  # Ctrl-C stops the command, not just this run
                    raise KeyboardInterrupt(results[-1].record.stop_reason)
                kept.append(output.keep(results[-1].run_dir))
                progress.remove_task(task)
    except BaseException as stopped:  # the runs that ended are reported before the error or Ctrl-C
        if len(kept) < len(results):  # the last run (interrupted, or not stored) stays where it was flown
            kept.append(output.keep_local(results[-1].run_dir))
        if results:
            _print_results(results, kept, args.quiet)
        if sinks:
            from sortie.runner.viz.rerun_sink import wait_while_serving

            wait_while_serving(sinks, wait=False)
        if isinstance(stopped, KeyboardInterrupt):
            raise KeyboardInterrupt(_interrupted_summary(results, [job[0] for job in jobs], cut_short)) from None
        raise
    _print_results(results, kept, args.quiet)
    failed = [r for r in results if r.record.status in ("failed", "interrupted")]
    if args.quiet:  # the table is hidden, the reason a run failed is not
        for result, where in zip(results, kept):
            if result in failed:
                print(f"sortie run: {result.record.scenario_name}: {result.record.status}: "
                      f"{result.record.stop_reason} (run directory {where})", file=sys.stderr)
    if sinks:  # a served recording stays up for viewers until Ctrl-C
        from sortie.runner.viz.rerun_sink import wait_while_serving

        wait_while_serving(sinks)
    return EXIT_FAILURE if failed else EXIT_OK


def _check_rrd(rrd: Path, files: int) -> None:
    """``--rrd`` is a file path for one scenario file, a folder for several: refuse the other kind before flying."""
    from sortie.errors import OutputError

    if files == 1 and rrd.is_dir():
        raise OutputError(f"--rrd: value {rrd}: is a folder; expected the path of the .rrd file to write "
                          f"(e.g. {rrd / 'run.rrd'}; with several FILEs, a folder)")
    if files > 1 and rrd.exists() and not rrd.is_dir():
        raise OutputError(f"--rrd: value {rrd}: is a file; expected a folder for the recordings of {files} "
                          f"scenario files (PATH/<scenario>.rrd)")


def _interrupted_summary(results: list, names: list[str], cut_short: list[str]) -> str:
    """What an interrupted ``sortie run`` says: what finished, where the interrupted run stopped, what never flew."""
    finished = [r.record.scenario_name for r in results if r.record.status != "interrupted"]
    stopped = [f"{r.record.scenario_name} {r.record.stop_reason} (its trace so far is in {r.run_dir})"
               for r in results if r.record.status == "interrupted"]
    unflown = names[len(results):]
    parts = [f"{len(finished)} of {len(names)} runs finished" + (f" ({', '.join(finished)})" if finished else "")]
    parts += stopped + [f"{name}: flown, interrupted while its plots and figures were made" for name in cut_short]
    if unflown:
        parts.append(f"not flown: {', '.join(unflown)}")
    return "; ".join(parts)


def _print_results(results: list, kept: list, quiet: bool) -> None:
    """The summary table of the runs that ended (``kept``: where each is), and the figures a take-off,
    landing or bomb drop reports."""
    from sortie.runner.cli.tables import print_table

    print_table("sortie run", ("scenario", "status", "stop reason", "sim time [s]", "wall time [s]", "run directory"),
                [(r.record.scenario_name, r.record.status, r.record.stop_reason, f"{r.record.end_time_s:.2f}",
                  f"{r.record.wall_time_s:.2f}", str(where)) for r, where in zip(results, kept)], quiet=quiet)
    if quiet:
        return
    for result in results:  # the figures a take-off or landing scenario reports
        if result.record.field_performance:
            from sortie.runner.studies.field_performance import summary_line

            print(f"{result.record.scenario_name}: {summary_line(result.record.field_performance)}")
        for entry in result.record.stores:  # and a bomb drop's
            from sortie.runner.flight.stores import summary_line as store_line

            print(f"{result.record.scenario_name}: {store_line(entry)}")
