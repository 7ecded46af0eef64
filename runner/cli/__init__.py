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
    OutputError,
    ScenarioError,
    SettingError,
    SortieError,
    SweepError,
)
from sortie.runner.cli import (
    build_aircraft,
    check,
    compare,
    equilibria,
    examples,
    freq,
    linear,
    linearize,
    modes,
    properties,
    replay,
    roll,
    run,
    schema,
    static_margin,
    sweep,
    trim,
    validate,
    view,
)
from sortie.runner.cli.json_output import ArgumentParser as JsonArgumentParser
from sortie.runner.cli.json_output import failure_document, json_only_stdout
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_MEANINGS
from sortie.runner.record.interrupts import keyboard_interrupt_handlers

COMMAND_MODULES = (build_aircraft, trim, run, validate, linearize, linear, modes, freq, static_margin, sweep, check,
                   compare, roll, equilibria, view, examples, schema, replay, properties)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``sortie`` command line; returns the exit status.

    The one place user-facing errors are made (docs/errors.md): whatever reaches here becomes one
    line ``sortie COMMAND: error: ...`` on stderr (and, under ``--json``, a failure document on
    stdout) -- exit 2 for bad input (an invalid file, name, value, or an output that cannot be
    written), 1 for a run or check that failed, 130 for Ctrl-C or SIGTERM (whatever disposition
    of SIGINT the process inherited: a background job's too) -- never a traceback, unless
    ``--debug`` asks for one.
    """
    arguments = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in arguments
    arguments = [a for a in arguments if a != "--debug"]
    JsonArgumentParser.json_requested = "--json" in arguments
    command, as_json = "", False
    try:
        parser = _parser()
        args = parser.parse_args(arguments)
        command, as_json = args.command, getattr(args, "json", False)
        with keyboard_interrupt_handlers(), json_only_stdout() if as_json else contextlib.nullcontext():
            return args.handler(args)
    except KeyboardInterrupt as exc:
        if debug:
            raise
        said = f": {' '.join(str(exc).split())}" if str(exc) else " (Ctrl-C); what was written so far is kept"
        return _report(command, exc, f"interrupted{said}", EXIT_INTERRUPTED, as_json)
    except SortieError as exc:
        if debug:
            raise
        status = EXIT_BAD_INPUT if isinstance(exc, BAD_INPUT_ERRORS) else EXIT_FAILURE
        return _report(command, exc, f"error: {one_line(exc)}", status, as_json)
    except (OSError, ValueError, RecursionError, MemoryError) as exc:  # an input or output the checks let through
        if debug:
            raise
        return _report(command, exc, f"error: {one_line(exc)}", EXIT_BAD_INPUT, as_json)


BAD_INPUT_ERRORS = (AnalysisError, ModelError, ScenarioError, SweepError, OutputError, SettingError)


def _report(command: str, exc: BaseException, line: str, status: int, as_json: bool) -> int:
    """Print the one line (and the ``--json`` failure document); returns ``status``."""
    print(f"sortie {command}: {line}" if command else f"sortie: {line}", file=sys.stderr)
    if as_json:
        from sortie.io import to_json

        print(to_json(failure_document(command, line.removeprefix("error: "), status, type(exc).__name__)), end="")
    return status


def one_line(exc: BaseException) -> str:
    """An error as one line: an OS error as ``FILE: reason``, others by their message (newlines folded)."""
    if isinstance(exc, OSError) and not isinstance(exc, SortieError) and exc.strerror:
        files = [str(f) for f in (exc.filename, exc.filename2) if f is not None]
        text = f"{' -> '.join(files)}: {exc.strerror}" if files else exc.strerror
        text += "; expected a path that can be read or written"
    elif isinstance(exc, RecursionError):
        text = "input nested too deeply; expected at most a few hundred levels of tables or arrays"
    elif isinstance(exc, MemoryError):
        text = "out of memory; expected an input whose size fits (see the limits in docs/errors.md)"
    else:
        text = str(exc) or type(exc).__name__
    if not isinstance(exc, SortieError):
        text = f"{type(exc).__name__}: {text}"
    return " ".join(text.split()) if "\n" in text else text


class _OneLineParser(JsonArgumentParser):
    """argparse with the project's rule: a usage error is one line (control characters escaped, no
    usage block), exit 2; under ``--json`` also the failure document (the base class)."""

    def error(self, message: str):
        message = message.replace("\r", "\\r").replace("\n", "\\n").replace("\0", "\\0")
        super().error(message)

    def print_usage(self, file=None):
        if file is not sys.stderr:  # argparse's error() prints the usage block to stderr first
            super().print_usage(file)


class _VersionAction(argparse.Action):
    """``--version``: the installed version, looked up only when asked (the lookup reads the
    installed packages' metadata: about 70 ms a command otherwise)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from sortie import __version__

        print(f"sortie {__version__}")
        parser.exit()


def _exit_statuses() -> str:
    """The epilogue of ``sortie --help``: every exit status and what it means (docs/errors.md)."""
    return "exit statuses (every command):\n" + "\n".join(f"  {status:<5d} {meaning}" for status, meaning in EXIT_MEANINGS)


def _parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(prog="sortie", description="Flight scenario runner on JSBSim.", epilog=_exit_statuses(),
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action=_VersionAction, help="show the version and exit")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error (anywhere on the line)")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMAND_MODULES:
        module.add_commands(commands)
    return parser


if __name__ == "__main__":
    sys.exit(main())
