"""argparse types of the commands' options (each checks its value and says what was expected), and
the options several commands share.

A bad value becomes argparse's one-line ``sortie CMD: error: argument --OPTION: ...`` with exit 2,
before anything runs. An option has one spelling across commands (``--out``, ``--no-plot``); an
older spelling stays accepted as a hidden alias (:func:`add_hidden_alias`).
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path

from sortie.bounds import ALTITUDE_FT_RANGE, GAMMA_DEG_RANGE, MACH_RANGE, WORKERS_PER_CPU, max_local_workers, range_text


def number(low: float | None = None, high: float | None = None, *, low_open: bool = False,
           high_open: bool = False) -> Callable[[str], float]:
    """The type of a finite number option in [low, high] (open ends as asked)."""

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


# sortie.runner.viz.rerun_sink.DEFAULT_PORT (Rerun's own), written out so that building the parser
# imports no numerics (tests/test_fuzz_environment.py compares them)
RERUN_DEFAULT_PORT = 9876
MACH = number(*MACH_RANGE, low_open=True)  # a flight condition to trim at: the scenario files' bounds (sortie.schema)
MACH_TEXT = range_text(*MACH_RANGE, low_open=True)  # " in (0, 10]", for help texts
ALTITUDE_FT = number(*ALTITUDE_FT_RANGE)
ALTITUDE_FT_TEXT = range_text(*ALTITUDE_FT_RANGE)
GAMMA_DEG = number(*GAMMA_DEG_RANGE)
GAMMA_DEG_TEXT = range_text(*GAMMA_DEG_RANGE)


def worker_count(text: str) -> int:
    """The type of ``--workers``: local worker processes, 1 to :data:`~sortie.bounds.WORKERS_PER_CPU` per CPU."""
    most = max_local_workers()
    count = integer(1, most)
    try:
        return count(text)
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"{exc} ({WORKERS_PER_CPU} per CPU, {os.cpu_count() or 1} CPUs here)") from None


def name_problem(path: Path) -> str | None:
    """Why no file can have the name ``path`` (a NUL, a component over 255 bytes), or None."""
    if "\0" in str(path):
        return "holds a NUL character"
    if any(len(os.fsencode(part)) > 255 for part in path.parts):
        return "has a component longer than 255 bytes"
    return None


def _run_dir(text: str) -> Path:
    """The type of a run directory to read (modes, freq, view): a name a folder can have."""
    problem = name_problem(Path(text))
    if problem:
        raise argparse.ArgumentTypeError(f"value {text!r} {problem}; expected a run directory (or a file)")
    return Path(text)


_run_dir.__name__ = "run directory"
RUN_DIR = _run_dir


def _output_problem(path: Path, kind: str) -> str | None:
    """Why ``path`` cannot be written as ``kind`` ("folder", "file" or "path"), checked before anything runs."""
    problem = name_problem(path)
    if problem:
        return problem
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


def _existing_folder(text: str) -> Path:
    """The type of an option naming a folder to read (``check --scenarios``): it must exist, or the
    lookup would silently fall back to the shipped examples."""
    path = Path(text)
    try:
        problem = None if path.is_dir() else "is a file, not a folder" if path.exists() else "does not exist"
    except (OSError, ValueError) as exc:
        problem = f"cannot be read ({getattr(exc, 'strerror', None) or exc})"
    if problem:
        raise argparse.ArgumentTypeError(f"value {text!r} {problem}; expected an existing folder")
    return path


_existing_folder.__name__ = "folder"
INPUT_DIR = _existing_folder  # check --scenarios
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


# sortie.analysis.flying_qualities.CLASSES and CATEGORIES, written out so that building the parser
# imports no numerics (tests/test_fuzz_environment.py compares them)
AIRCRAFT_CLASSES = ("I", "II-C", "II-L", "III", "IV")
FLIGHT_PHASE_CATEGORIES = ("A", "B", "C")


def add_flying_qualities_options(parser: argparse.ArgumentParser) -> None:
    """``--class`` and ``--category``: what the flying qualities are graded as (checked before anything runs)."""
    parser.add_argument("--class", dest="aircraft_class", default="IV", choices=AIRCRAFT_CLASSES, metavar="CLASS",
                        help="aircraft class for flying qualities: I, II-C, II-L, III or IV (default IV, fighters)")
    parser.add_argument("--category", default="A", choices=FLIGHT_PHASE_CATEGORIES,
                        help="flight-phase category: A, B or C (default A)")


# the measured-data options' defaults and choices (sortie.analysis.measured_identification checks them;
# not imported from there to keep the CLI's start-up light)
MAX_GAP_S = 0.5  # sortie.analysis.measured_trace.DEFAULT_MAX_GAP_S
MAX_OFFSET_S = 0.25  # sortie.analysis.time_offset.DEFAULT_MAX_OFFSET_S
ERROR_BARS = ("residual", "with-structure")  # sortie.analysis.measured_identification.ERROR_BARS
WEIGHTINGS = ("signal", "residual")  # sortie.analysis.identification.WEIGHTINGS, the measured default first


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
    group.add_argument("--out", type=OUTPUT_DIR, metavar="DIR",
                       help="write the results (JSON, plots) in DIR (default: the run directory, checked writable "
                            "before the analysis; a FILE's results are written only with --out)")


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


def add_hidden_alias(parser: argparse.ArgumentParser, old: str, dest: str, **options) -> None:
    """Accept ``old``, an option's former spelling, as the current one (``dest``), unlisted in ``--help``."""
    parser.add_argument(old, dest=dest, help=argparse.SUPPRESS, **options)


class ExactlyN(argparse.Action):
    """A positional of ``len(metavar)`` values whose error names how many were given and which are missing
    (argparse's own says only "the following arguments are required: C"); its parser takes
    ``formatter_class=ExactlyNFormatter`` so that usage and help show the names."""

    def __init__(self, option_strings, dest, metavar: tuple[str, ...], **kwargs):
        super().__init__(option_strings, dest, nargs="*", metavar=metavar[0], **kwargs)
        self.names = metavar

    def __call__(self, parser, namespace, values, option_string=None):
        if len(values) != len(self.names):
            missing = f"; missing {' '.join(self.names[len(values):])}" if len(values) < len(self.names) else ""
            parser.error(f"argument {self.names[0]}: expected {len(self.names)} values {' '.join(self.names)}, "
                         f"got {len(values)}{missing}")
        setattr(namespace, self.dest, values)


class ExactlyNFormatter(argparse.HelpFormatter):
    """argparse's formatter, showing an :class:`ExactlyN` positional as its names (``C4 C3 C2 C1 C0``)."""

    def _format_args(self, action, default_metavar):
        return " ".join(action.names) if isinstance(action, ExactlyN) else super()._format_args(action, default_metavar)

    def _format_action_invocation(self, action):
        return " ".join(action.names) if isinstance(action, ExactlyN) else super()._format_action_invocation(action)


def aircraft_choices_text() -> str:
    """The aircraft names a command takes, listed from the folders (no jsbsim import): sortie's
    built ones, then the jsbsim package's stock ones, as ``runner.flight.fdm.resolve_aircraft`` finds them."""
    from importlib.util import find_spec

    def built(folder: Path) -> list[str]:
        return sorted(p.name for p in folder.iterdir() if (p / f"{p.name}.xml").is_file()) if folder.is_dir() else []

    def folder(package: str) -> Path:  # found without importing the package (jsbsim, the builder)
        spec = find_spec(package)
        return Path(spec.submodule_search_locations[0]) if spec and spec.submodule_search_locations else Path()

    own = built(folder("sortie.aircraft"))
    stock = built(folder("jsbsim") / "aircraft")
    return f"sortie's {', '.join(own)}; or one shipped with jsbsim: {', '.join(stock)}"
