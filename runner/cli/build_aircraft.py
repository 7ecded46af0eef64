"""``sortie build-aircraft [NAME...]``: write JSBSim XML from the aircraft source tables."""

from __future__ import annotations

import argparse

from sortie.runner.cli.status import EXIT_FAILURE, EXIT_OK


def add_commands(subparsers) -> None:
    build = subparsers.add_parser("build-aircraft", help="write JSBSim XML from aircraft source tables")
    build.add_argument("names", nargs="*", metavar="NAME", help="aircraft to build (default: all)")
    build.add_argument("--check", action="store_true", help="only report whether the files are up to date")
    build.set_defaults(handler=_build_aircraft)


def _build_aircraft(args: argparse.Namespace) -> int:
    from sortie.aircraft import (
        build_aircraft,
        list_aircraft_tables,
        load_aircraft_table,
        render_aircraft_files,
    )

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
