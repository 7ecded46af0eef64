"""``sortie replay RUN_DIR --flightgear [HOST:]PORT [--speed N]``: send a recorded run to FlightGear."""

from __future__ import annotations

import argparse

from sortie.runner.cli.options import POSITIVE, host_port
from sortie.runner.cli.status import EXIT_OK


def add_commands(subparsers) -> None:
    replay = subparsers.add_parser(
        "replay", help="send a recorded run to FlightGear (FGNetFDM over UDP), at real time or N times it",
        description="Send a run's trace to FlightGear as FGNetFDM packets, one per logged sample. Start FlightGear "
                    "with --fdm=null --native-fdm=socket,in,60,,PORT,udp (docs/flightgear.md).")
    replay.add_argument("run_dir", metavar="RUN_DIR", help="a run folder (trace.parquet and run.json)")
    replay.add_argument("--flightgear", type=host_port("127.0.0.1"), nargs="?", const=("127.0.0.1", 5550),
                        default=("127.0.0.1", 5550), metavar="[HOST:]PORT",
                        help="where FlightGear listens (default 127.0.0.1:5550)")
    replay.add_argument("--speed", type=POSITIVE, default=1.0, metavar="N",
                        help="times real time (default 1: the flight's own pace)")
    replay.set_defaults(handler=_replay)


def _replay(args: argparse.Namespace) -> int:
    from sortie.runner.record.run_record import read_run_record
    from sortie.runner.scenario.planet import WGS84_SEMIMAJOR_FT, WGS84_SEMIMINOR_FT
    from sortie.runner.viz.flightgear_replay import Ellipsoid, replay_to_flightgear
    from sortie.units import FT

    host, port = args.flightgear
    planet = (read_run_record(args.run_dir).scenario or {}).get("planet") or {}
    major_ft = planet.get("semimajor_axis_ft", WGS84_SEMIMAJOR_FT)  # the planet flown on (run.json)
    minor_ft = planet.get("semiminor_axis_ft", major_ft if planet.get("shape") == "sphere" else WGS84_SEMIMINOR_FT)
    count = replay_to_flightgear(args.run_dir, host, port, args.speed, Ellipsoid(major_ft * FT, minor_ft * FT))
    print(f"sortie replay: {count} packets to {host}:{port} at {args.speed:g}x real time")
    return EXIT_OK
