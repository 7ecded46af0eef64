"""``--json``: standard output carries the JSON document and nothing else, on success and on failure.

While a ``--json`` command runs, whatever is written below Python to the standard output file
descriptor (JSBSim's C++ messages) goes to standard error instead; progress goes to standard error
too. A failure, a usage error included, prints one JSON object naming the error
(:func:`failure_document`) and exits nonzero.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def json_only_stdout() -> Iterator[None]:
    """Send the standard output file descriptor to standard error; ``sys.stdout`` keeps the real one."""
    stdout = sys.stdout
    try:
        fd = stdout.fileno()
        err_fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # a captured stream (tests): nothing below Python reaches it
        yield
        return
    stdout.flush()
    saved = os.dup(fd)
    sys.stdout = io.TextIOWrapper(io.FileIO(saved, "w", closefd=False), encoding="utf-8", write_through=True)
    os.dup2(err_fd, fd)
    try:
        yield
    finally:
        sys.stdout.flush()
        sys.stdout = stdout
        os.dup2(saved, fd)
        os.close(saved)


def failure_document(command: str, error: BaseException | str, exit_status: int, error_type: str | None = None) -> dict:
    """The JSON object a failed ``--json`` command prints."""
    return {"command": command, "ok": False, "error": str(error),
            "error_type": error_type or type(error).__name__, "exit_status": exit_status}


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser (subcommands inherit it); a usage error under ``--json`` also prints a JSON failure."""

    json_requested = False  # set by ``sortie.runner.cli.main`` from the command line before parsing

    def error(self, message: str):
        if ArgumentParser.json_requested:
            from sortie.io import to_json

            command = self.prog.partition(" ")[2] or self.prog  # "sortie trim" -> "trim", as for other failures
            sys.stdout.write(to_json(failure_document(command, f"{self.prog}: {message}", 2, "UsageError")))
        super().error(message)
