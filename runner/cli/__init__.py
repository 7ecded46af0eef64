"""The ``sortie`` command: each subcommand parses, calls one library function, prints the result.

Importing this package loads no numerics, plotting or JSBSim: each command imports what it needs
when it runs (``tests/test_architecture.py`` checks it).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from sortie.errors import (
    AnalysisError,
    ModelError,
    OutputError,
    ScenarioError,
    SortieError,
    SweepError,
)
from sortie.runner.cli import (
    build_aircraft,
    check,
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
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_INTERRUPTED

COMMAND_MODULES = (build_aircraft, trim, run, validate, linearize, linear, modes, static_margin, sweep, check, roll,
                   view)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``sortie`` command line; returns the exit status.

    The one place user-facing errors are made (docs/errors.md): whatever reaches here becomes one
    line ``sortie COMMAND: error: ...`` on stderr -- exit 2 for bad input (an invalid file, name,
    value, or an output that cannot be written), 1 for a run or check that failed, 130 for Ctrl-C --
    never a traceback, unless ``--debug`` asks for one.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    command = "sortie"
    try:
        parser = _parser()
        args = parser.parse_args([a for a in argv if a != "--debug"])
        command = f"sortie {args.command}"
        return args.handler(args)
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{command}: interrupted (Ctrl-C); what was written so far is kept", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SortieError as exc:
        if debug:
            raise
        print(f"{command}: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT if isinstance(exc, BAD_INPUT_ERRORS) else EXIT_FAILURE
    except (OSError, ValueError, RecursionError, MemoryError) as exc:  # an input or output the checks let through
        if debug:
            raise
        print(f"{command}: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT


BAD_INPUT_ERRORS = (AnalysisError, ModelError, ScenarioError, SweepError, OutputError)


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


class _OneLineParser(argparse.ArgumentParser):
    """argparse with the project's rule: a usage error is one line (control characters shown escaped), exit 2."""

    def error(self, message: str):
        message = message.replace("\r", "\\r").replace("\n", "\\n").replace("\0", "\\0")
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    from sortie import __version__

    parser = _OneLineParser(prog="sortie", description="Flight scenario runner on JSBSim.")
    parser.add_argument("--version", action="version", version=f"sortie {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error (anywhere on the line)")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMAND_MODULES:
        module.add_commands(commands)
    return parser


if __name__ == "__main__":
    sys.exit(main())
