"""``sortie validate FILE...``: check scenario files and JSBSim scripts without flying them."""

from __future__ import annotations

import argparse
import sys

from sortie.errors import SortieError
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_OK


def add_commands(subparsers) -> None:
    validate = subparsers.add_parser("validate", help="check scenario files without running them")
    validate.add_argument("files", nargs="+", metavar="FILE", help="scenario files (.toml) or JSBSim scripts (.xml)")
    validate.set_defaults(handler=_validate)


def _validate(args: argparse.Namespace) -> int:
    from sortie.project import resolve_file
    from sortie.runner.flight.runscript import check_script, is_jsbsim_script
    from sortie.runner.run import check_scenario
    from sortie.runner.scenario.parse import load_scenario

    status = EXIT_OK
    for path in args.files:
        try:
            path = resolve_file(path)
            if is_jsbsim_script(path):
                check_script(path)
            else:
                check_scenario(load_scenario(path))
            print(f"{path}: ok")
        except SortieError as exc:  # the message names the file (once)
            message = str(exc) if str(exc).startswith(str(path)) else f"{path}: {exc}"
            print(f"sortie validate: error: {message}", file=sys.stderr)
            status = EXIT_BAD_INPUT
    return status
