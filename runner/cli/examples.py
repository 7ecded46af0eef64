"""``sortie examples``: the scenarios, sweeps and aircraft shipped with sortie, by name; ``--copy`` makes a project."""

from __future__ import annotations

import argparse
import shutil

from sortie.runner.cli.options import OUTPUT_DIR
from sortie.runner.cli.status import EXIT_OK


def add_commands(subparsers) -> None:
    examples = subparsers.add_parser(
        "examples", help="list the shipped example scenarios, sweeps and aircraft (run them by name)",
        description="The examples shipped with sortie. `sortie run NAME`, `sortie sweep NAME`, `sortie check NAME` "
                    "take these names where no file or project scenario of that name exists.")
    examples.add_argument("--copy", type=OUTPUT_DIR, metavar="DIR", default=None,
                          help="copy them into DIR/scenarios and DIR/sweeps (a project to edit), with the schemas their "
                               "'#:schema' lines name in DIR/schemas (rewritten); existing files are kept")
    examples.set_defaults(handler=_examples)


def _examples(args: argparse.Namespace) -> int:
    from sortie import project
    from sortie.aircraft import list_aircraft_tables
    from sortie.aircraft.daveml.aircraft import list_daveml_aircraft

    for kind in (project.SCENARIOS, project.SWEEPS):
        files = project.example_files(kind)
        if args.copy is not None:
            folder = args.copy / kind
            folder.mkdir(parents=True, exist_ok=True)
            for path in files.values():
                if not (folder / path.name).exists():
                    shutil.copyfile(path, folder / path.name)
            print(f"{kind}: {len(files)} files in {folder}")
            continue
        print(f"{kind} ({project.examples_dir(kind)}):")
        for name in files:
            print(f"  {name}")
    if args.copy is not None:  # the copies' "#:schema ../schemas/..." lines name these, for the installed version
        from sortie.runner.cli.schema import SCHEMA_DIR, write_schemas

        print(f"schemas: {len(write_schemas(args.copy / SCHEMA_DIR))} files in {args.copy / SCHEMA_DIR}")
    if args.copy is None:
        print("aircraft (built from source tables; any JSBSim aircraft works too):")
        for name in list_aircraft_tables():
            print(f"  {name}")
        print("aircraft (built from DAVE-ML models, aircraft/<name>/daveml.toml; docs/daveml.md for your own):")
        for name in list_daveml_aircraft():
            print(f"  {name}")
        print("  (their DAVE-ML variables, daveml:NAME in scenarios: sortie properties AIRCRAFT)")
    return EXIT_OK
