"""``sortie build-aircraft [NAME|FILE...]``: write JSBSim XML from the aircraft source tables or DAVE-ML files."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from sortie.runner.cli.options import OUTPUT_DIR, add_hidden_alias
from sortie.runner.cli.status import EXIT_FAILURE, EXIT_OK


def add_commands(subparsers) -> None:
    build = subparsers.add_parser("build-aircraft", help="write JSBSim XML from aircraft source tables or DAVE-ML files")
    build.add_argument("names", nargs="*", metavar="NAME",
                       help="aircraft to build (default: all): a name, a daveml.toml, or a DAVE-ML .dml file "
                            "(written as a JSBSim <system> file and its checkData evaluated)")
    build.add_argument("--check", action="store_true", help="only report whether the files are up to date")
    build.add_argument("--out", dest="output", type=OUTPUT_DIR, metavar="DIR",
                       help="folder to write into (default: beside the source)")
    add_hidden_alias(build, "--output", "output", type=OUTPUT_DIR)
    build.set_defaults(handler=_build_aircraft)


def _build_aircraft(args: argparse.Namespace) -> int:
    from sortie.aircraft import list_aircraft_tables
    from sortie.aircraft.daveml.aircraft import list_daveml_aircraft

    names = args.names or list_aircraft_tables() + list_daveml_aircraft()
    stale, failed = [], False
    for name in names:
        if name.endswith(".dml"):
            failed |= _build_daveml_file(Path(name), args)
            continue
        files, directory = _rendered(name)
        if args.check:
            stale += [directory / relative for relative, text in files.items()
                      if not (directory / relative).is_file() or (directory / relative).read_text(encoding="utf-8") != text]
            continue
        from sortie.io import write_files

        for path in write_files(args.output or directory, files):
            print(f"wrote {path}")
    for path in stale:
        print(f"out of date: {path} (run `sortie build-aircraft`)")
    return EXIT_FAILURE if stale or failed else EXIT_OK


def _rendered(name: str) -> tuple[dict[str, str], Path]:
    """The files an aircraft (table or DAVE-ML description) renders to, and its folder."""
    from sortie.aircraft import AIRCRAFT_DIR, load_aircraft_table, render_aircraft_files
    from sortie.aircraft.daveml.aircraft import (
        DESCRIPTION_FILE_NAME,
        load_daveml_aircraft,
        render_daveml_aircraft_files,
    )

    if name.endswith(DESCRIPTION_FILE_NAME) or os.path.isfile(AIRCRAFT_DIR / name / DESCRIPTION_FILE_NAME):
        aircraft = load_daveml_aircraft(name)
        return render_daveml_aircraft_files(aircraft), aircraft.directory
    table = load_aircraft_table(name)
    return render_aircraft_files(table), table.directory


def _build_daveml_file(path: Path, args: argparse.Namespace) -> bool:
    """Write a .dml file as a JSBSim system and report its checkData; True when a check fails."""
    from sortie.aircraft.daveml.aircraft import render_daveml_system
    from sortie.aircraft.daveml.reader import read_daveml
    from sortie.io import write_text
    from sortie.runner.flight.daveml_check import run_daveml_checks

    model = read_daveml(path)
    prefix = path.stem.lower()
    target = (args.output or path.parent) / f"{path.stem}.xml"
    text = render_daveml_system(model, prefix)
    if args.check:
        if not target.is_file() or target.read_text(encoding="utf-8") != text:
            print(f"out of date: {target} (run `sortie build-aircraft {path}`)")
            return True
    else:
        target.parent.mkdir(parents=True, exist_ok=True)
        write_text(target, text)
        print(f"wrote {target}")
    report = run_daveml_checks(model, prefix)
    cases = len({o.case for o in report.outcomes})
    if not report.outcomes:
        print(f"{path}: no checkData")
        return False
    print(f"{path}: checkData: {len(report.outcomes) - len(report.failures)} of {len(report.outcomes)} outputs "
          f"of {cases} cases within the file's tolerance")
    for outcome in report.failures:
        print(f"  FAIL {outcome.case}: {outcome.signal} = {outcome.obtained!r}, expected {outcome.expected!r} "
              f"+- {outcome.tolerance!r}")
    return bool(report.failures)
