"""argparse types of the commands' options (each checks its value and says what was expected), and
the options several commands share.

A bad value becomes argparse's one-line ``sortie CMD: error: argument --OPTION: ...`` with exit 2,
before anything runs.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path


def number(low: float | None = None, high: float | None = None, *, low_open: bool = False,
           high_open: bool = False) -> Callable[[str], float]:
    """The type of a finite number option in [low, high] (open ends as asked)."""
    from sortie.schema import range_text

    expected = "a finite number" + range_text(low, high, low_open, high_open)

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"value {text!r} is not a number; expected {expected}") from None
        if not math.isfinite(value) or (low is not None and (value < low or (low_open and value == low))) or (
                high is not None and (value > high or (high_open and value == high))):
            raise argparse.ArgumentTypeError(f"value {text!r} is out of range; expected {expected}")
        return value

    parse.__name__ = "number"  # argparse names the type in "invalid number value"
    return parse


def integer(low: int, high: int | None = None) -> Callable[[str], int]:
    """The type of an integer option in [low, high]."""
    expected = f"an integer in [{low}, {high}]" if high is not None else f"an integer >= {low}"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"value {text!r} is not an integer; expected {expected}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"value {text!r} is out of range; expected {expected}")
        return value

    parse.__name__ = "integer"
    return parse


FINITE = number()  # any finite number
POSITIVE = number(0.0, low_open=True)  # a duration, a mass, a rate
NON_NEGATIVE = number(0.0)
PORT = integer(1, 65535)  # a TCP port on 127.0.0.1
worker_count = integer(1)  # local worker processes


def _output_problem(path: Path, kind: str) -> str | None:
    """Why ``path`` cannot be written as ``kind`` ("folder", "file" or "path"), checked before anything runs."""
    text = str(path)
    if "\0" in text:
        return "holds a NUL character"
    if any(len(os.fsencode(part)) > 255 for part in path.parts):
        return "has a component longer than 255 bytes"
    if path.exists():
        if kind == "folder" and not path.is_dir():
            return "is a file, not a folder"
        if kind == "file" and path.is_dir():
            return "is a folder, not a file"
        folder = path if path.is_dir() else path.parent
        if not os.access(folder, os.W_OK | os.X_OK):
            return f"cannot be written: permission denied in {folder}"
        return None
    ancestor = path.absolute().parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        return f"cannot be made: {ancestor} is a file, not a folder"
    if not os.access(ancestor, os.W_OK | os.X_OK):
        return f"cannot be made: permission denied in {ancestor}"
    return None


def _output(kind: str) -> Callable[[str], Path]:
    def parse(text: str) -> Path:
        if not text:
            raise argparse.ArgumentTypeError(f"value '' is empty; expected the path of a {kind}")
        path = Path(text)
        problem = _output_problem(path, kind)
        if problem:
            raise argparse.ArgumentTypeError(f"value {text!r} {problem}; expected a {kind} that can be written")
        return path

    parse.__name__ = f"output {kind}"
    return parse


OUTPUT_DIR = _output("folder")  # --out: made if absent


def OUTPUT_LOCATION(text: str) -> Path | str:  # noqa: N802 -- an argparse type, named as the others
    """``--out`` of run and sweep: a folder (as :data:`OUTPUT_DIR`), or a store's URL (``s3://...``,
    ``file://...``), kept as text: its store is reached when the command starts."""
    if "://" in text:
        from sortie.runner.record.out_store import local_path, shown_url

        folder = local_path(text)
        if folder is not None:
            OUTPUT_DIR(str(folder))
        elif not text.split("://", 1)[1].strip("/"):
            raise argparse.ArgumentTypeError(f"value {shown_url(text)!r} names no bucket or folder; "
                                             "expected a URL such as s3://bucket/prefix")
        return text
    return OUTPUT_DIR(text)
OUTPUT_FILE = _output("file")  # --junit, --rrd
OUTPUT_PATH = _output("path")  # run --rrd: a file, or a folder of them with several scenarios


def add_flying_qualities_options(parser: argparse.ArgumentParser) -> None:
    """``--class`` and ``--category``: what the flying qualities are graded as."""
    parser.add_argument("--class", dest="aircraft_class", default="IV",
                        help="aircraft class for flying qualities: I, II-C, II-L, III or IV (default IV, fighters)")
    parser.add_argument("--category", default="A", help="flight-phase category: A, B or C (default A)")
