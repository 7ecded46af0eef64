"""``sortie schema scenario|sweep|manifest|project``: the JSON Schema of a file kind, for editors (docs/schemas.md).

Generated from the keys each reader declares (:mod:`sortie.schema`); ``--write DIR`` writes all
four as ``DIR/<kind>.schema.json``, the files the shipped examples' ``#:schema`` lines name.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from sortie.runner.cli.status import EXIT_OK

SCHEMA_KINDS = ("scenario", "sweep", "manifest", "project")
SCHEMA_DIR = "schemas"  # beside scenarios/, sweeps/ and references/: "#:schema ../schemas/<kind>.schema.json"


def add_commands(subparsers) -> None:
    schema = subparsers.add_parser(
        "schema", help="print the JSON Schema of a file kind (for Taplo, Even Better TOML)",
        description="The JSON Schema of scenario, sweep, reference-manifest and sortie.toml files, generated "
                    "from the keys sortie reads. Editors with Taplo (Even Better TOML) use it through a first "
                    "line '#:schema ../schemas/scenario.schema.json'.")
    what = schema.add_mutually_exclusive_group(required=True)
    what.add_argument("kind", nargs="?", choices=SCHEMA_KINDS, help="the file kind")
    what.add_argument("--write", type=Path, metavar="DIR", default=None,
                      help="write every kind's schema to DIR/<kind>.schema.json instead")
    schema.set_defaults(handler=_schema)


def file_schema(kind: str) -> dict[str, Any]:
    """The JSON Schema of one file kind (one of :data:`SCHEMA_KINDS`)."""
    from sortie.schema import json_schema

    if kind == "scenario":
        from sortie.runner.scenario.parse import SCENARIO_FILE

        return json_schema(SCENARIO_FILE, "sortie scenario file")
    if kind == "sweep":
        from sortie.runner.studies.sweep_file import sweep_file_schema

        return sweep_file_schema()
    if kind == "manifest":
        from sortie.runner.record.manifest import MANIFEST_FILE

        return json_schema(MANIFEST_FILE, "sortie reference manifest (references/manifest.toml)")
    if kind == "project":
        from sortie.project import PROJECT_FILE

        return json_schema(PROJECT_FILE, "sortie project settings (sortie.toml)")
    raise ValueError(f"{kind!r} is not a file kind; expected one of {', '.join(SCHEMA_KINDS)}")


def schema_file_name(kind: str) -> str:
    return f"{kind}.schema.json"


def write_schemas(folder: Path) -> list[Path]:
    """Every kind's schema as ``folder/<kind>.schema.json``; returns the paths."""
    from sortie.io import to_json, write_files

    return write_files(folder, {schema_file_name(kind): to_json(file_schema(kind)) for kind in SCHEMA_KINDS})


def _schema(args: argparse.Namespace) -> int:
    from sortie.io import to_json

    if args.write is not None:
        for path in write_schemas(args.write):
            print(path)
        return EXIT_OK
    print(to_json(file_schema(args.kind)), end="")
    return EXIT_OK
