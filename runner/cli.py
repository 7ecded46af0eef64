"""The ``sortie`` command: each subcommand parses, calls one library function, prints the result."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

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
    from sortie.errors import ModelError

    return EXIT_BAD_INPUT if isinstance(exc, ModelError) else EXIT_FAILURE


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
    return parser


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
