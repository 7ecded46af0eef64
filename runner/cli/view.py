"""``sortie view``: replay a finished run (and a reference history) in a Rerun viewer or an .rrd."""

from __future__ import annotations

import argparse
from pathlib import Path

from sortie.runner.cli.options import OUTPUT_FILE, PORT, RERUN_DEFAULT_PORT, RUN_DIR
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_OK


def add_commands(subparsers) -> None:
    view = subparsers.add_parser("view", help="replay a finished run in a Rerun viewer, or save it as .rrd")
    view.add_argument("run_dir", type=RUN_DIR, metavar="RUN_DIR", help="a run directory (with trace.parquet and run.json, or the "
                      "trace chunks a killed run left)")
    view.add_argument("--reference", metavar="REF", default=None,
                      help="overlay a reference history: a directory with trace.parquet, or a .parquet file")
    view.add_argument("--rrd", type=OUTPUT_FILE, metavar="PATH", default=None, help="save the recording to this .rrd file")
    view.add_argument("--live", action="store_true",
                      help="also stream to a viewer when --rrd is given (without --rrd a viewer is the default)")
    view.add_argument("--port", type=PORT, default=None,
                      help=f"port of the viewer or server on 127.0.0.1 (default {RERUN_DEFAULT_PORT}; not with --rrd alone)")
    view.set_defaults(handler=_view)


def _view(args: argparse.Namespace) -> int:
    import sys

    from sortie.runner.record.trace_writer import PARTS_DIR, TRACE_FILE
    from sortie.runner.viz.rerun_sink import RerunSink, send_run, wait_while_serving

    run_dir = Path(args.run_dir)
    if not (run_dir / TRACE_FILE).is_file() and not (run_dir / PARTS_DIR).is_dir():  # a killed run has its chunks
        print(f"sortie view: error: {run_dir}: no {TRACE_FILE} and no {PARTS_DIR}/ (not a run directory)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    live = args.live or args.rrd is None
    if args.port is not None and not live:  # the port only serves a viewer: say so rather than ignore it
        print("sortie view: error: argument --port: not with --rrd alone (add --live to stream to a viewer too)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    args.port = RERUN_DEFAULT_PORT if args.port is None else args.port
    sink = RerunSink(run_dir.name, live=live, rrd_path=args.rrd, port=args.port, linger=True)
    try:
        send_run(sink, run_dir, args.reference)
    except FileNotFoundError as exc:
        sink.stop_serving()
        print(f"sortie view: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    wait_while_serving([sink])
    if args.rrd:
        print(f"wrote {args.rrd}")
    return EXIT_OK
