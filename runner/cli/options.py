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


def host_port(default_host: str) -> Callable[[str], tuple[str, int]]:
    """The type of a ``[HOST:]PORT`` option: (host, port), ``default_host`` when none is given."""
    expected = "[HOST:]PORT with PORT an integer in [1, 65535], e.g. 5550 or 192.168.1.20:5550"

    def parse(text: str) -> tuple[str, int]:
        host, _, port = text.rpartition(":")
        host = host.strip("[]") or default_host  # [::1]:5550
        if not port.isdigit() or not 1 <= int(port) <= 65535 or any(c.isspace() for c in host):
            raise argparse.ArgumentTypeError(f"value {text!r} is not an address; expected {expected}")
        return host, int(port)

    parse.__name__ = "address"
    return parse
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


# the measured-data options' defaults and choices (sortie.analysis.measured_identification checks them;
# not imported from there to keep the CLI's start-up light)
MAX_GAP_S = 0.5  # sortie.analysis.measured_trace.DEFAULT_MAX_GAP_S
MAX_OFFSET_S = 0.25  # sortie.analysis.time_offset.DEFAULT_MAX_OFFSET_S
ERROR_BARS = ("residual", "with-structure")  # sortie.analysis.measured_identification.ERROR_BARS


def add_measured_options(parser: argparse.ArgumentParser) -> None:
    """``--mapping``, ``--map``, ``--max-gap`` and ``--out``: reading a CSV or Parquet history sortie did not write."""
    group = parser.add_argument_group("a history from outside sortie (a CSV or Parquet FILE)")
    group.add_argument("--mapping", type=Path, metavar="TOML",
                       help="column mapping file: column -> JSBSim property, conversions, time column (docs/regression.md)")
    group.add_argument("--map", dest="maps", action="append", default=[], metavar="COL=PROP[:CONV]",
                       help="map a column onto a JSBSim property ('alpha_rad=aero/alpha-deg:rad->deg'); "
                            "'Time=time_s' names the time column")
    group.add_argument("--max-gap", type=POSITIVE, default=MAX_GAP_S, metavar="S",
                       help=f"bridge gaps (NaN, missing samples) up to S seconds by interpolation (default {MAX_GAP_S:g})")
    group.add_argument("--out", type=OUTPUT_DIR, metavar="DIR", help="write the results (JSON, plots) in DIR")


def measured_mapping(args: argparse.Namespace):
    """The column mapping of ``--mapping``/``--map`` for a FILE, or None for a run directory.

    Raises AnalysisError for a file without a mapping or a run directory with one.
    """
    from sortie.errors import AnalysisError
    from sortie.runner.cli.check import column_mapping

    given = args.mapping is not None or bool(args.maps)
    if args.run_dir.is_dir():
        if given:
            raise AnalysisError(f"{args.run_dir}: a run directory needs no column mapping; --mapping and --map "
                                f"are for CSV or Parquet files")
        return None
    if not given:
        if args.run_dir.is_file():
            raise AnalysisError(f"{args.run_dir}: a file sortie did not write needs a column mapping "
                                f"(--mapping FILE or --map COLUMN=PROPERTY; docs/regression.md)")
        return None  # neither: the run reader says so
    return column_mapping(args.mapping, args.maps)
