"""The ``sortie`` command: each subcommand parses, calls one library function, prints the result.

Importing this package loads no numerics, plotting or JSBSim: each command imports what it needs
when it runs (``tests/test_architecture.py`` checks it).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Sequence

from sortie.errors import (
    AnalysisError,
    ModelError,
    ScenarioError,
    SortieError,
    SweepError,
)
from sortie.runner.cli import (
    build_aircraft,
    check,
    examples,
    linear,
    linearize,
    modes,
    roll,
    run,
    static_margin,
    sweep,
    trim,
    validate,
    view,
)
from sortie.runner.cli.json_output import ArgumentParser as JsonArgumentParser
from sortie.runner.cli.json_output import failure_document, json_only_stdout
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_FAILURE

COMMAND_MODULES = (build_aircraft, trim, run, validate, linearize, linear, modes, static_margin, sweep, check, roll,
                   view, examples)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``sortie`` command line; returns the exit status."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    JsonArgumentParser.json_requested = "--json" in arguments
    parser = _parser()
    args = parser.parse_args(arguments)
    as_json = getattr(args, "json", False)
    try:
        with json_only_stdout() if as_json else contextlib.nullcontext():
            return args.handler(args)
    except SortieError as exc:
        print(f"sortie {args.command}: error: {exc}", file=sys.stderr)
        status = EXIT_BAD_INPUT if isinstance(exc, (AnalysisError, ModelError, ScenarioError, SweepError)) else EXIT_FAILURE
        if as_json:
            from sortie.io import to_json

            print(to_json(failure_document(args.command, exc, status)), end="")
        return status


def _parser() -> argparse.ArgumentParser:
    from sortie import __version__

    parser = JsonArgumentParser(prog="sortie", description="Flight scenario runner on JSBSim.")
    parser.add_argument("--version", action="version", version=f"sortie {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMAND_MODULES:
        module.add_commands(commands)
    return parser


if __name__ == "__main__":
    sys.exit(main())
