"""A trace from a run folder or from a file sortie did not write (CSV or Parquet, through a column mapping).

``sortie modes``, ``sortie freq`` and ``sortie compare`` take either: a run directory (its
``trace.parquet``), or a history from flight test or another tool whose columns a mapping file
(:func:`sortie.runner.record.csv_import.load_column_mapping`, the format imported references use)
names as JSBSim properties, with unit conversions and the time column. No JSBSim.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from sortie.errors import AnalysisError
from sortie.io import read_parquet
from sortie.runner.record.csv_import import ColumnMapping, map_columns
from sortie.runner.record.run_record import RunRecord, read_run_record
from sortie.runner.record.trace_writer import read_trace

TABLE_SUFFIXES = (".csv", ".parquet")


@dataclass(frozen=True)
class TraceSource:
    """A trace and where it came from: a run directory (with its record) or a mapped file."""

    trace: pd.DataFrame
    path: Path
    record: RunRecord | None  # None: a file sortie did not write
    mapping: ColumnMapping | None  # how the file's columns were read; None for a run directory

    @property
    def is_run(self) -> bool:
        return self.record is not None


def read_mapped_trace(path: Path | str, mapping: ColumnMapping) -> pd.DataFrame:
    """A CSV or Parquet history's mapped columns as a trace (``time_s`` then JSBSim properties).

    Missing values stay NaN (:func:`sortie.analysis.measured_trace.regularise_trace` bridges or refuses them).

    Raises
    ------
    AnalysisError
        Not a .csv or .parquet file, unreadable, or as :func:`sortie.runner.record.csv_import.map_columns`.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        try:
            table = pd.read_csv(path, skipinitialspace=True)
        except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
            raise AnalysisError(f"{path}: cannot read the CSV file ({exc})") from None
    elif suffix == ".parquet":
        table = read_parquet(path, AnalysisError, "Parquet history")
    else:
        raise AnalysisError(f"{path}: suffix {path.suffix!r}; expected a run directory, or a "
                            f"{' or '.join(TABLE_SUFFIXES)} file with --mapping")
    return map_columns(table, path, mapping.columns, mapping.units, mapping.time_column)


def read_trace_source(path: Path | str, mapping: ColumnMapping | None = None) -> TraceSource:
    """A run directory's trace and record, or (with ``mapping``) a mapped CSV or Parquet file.

    Raises
    ------
    AnalysisError
        No such file or folder, a folder that is not a run directory, a file without a mapping
        (or a run directory with one), or a file that cannot be read through the mapping.
    """
    path = Path(path)
    if path.is_dir():
        if mapping is not None:
            raise AnalysisError(f"{path}: a run directory needs no column mapping; --mapping and --map are for "
                                f"CSV or Parquet files")
        try:
            return TraceSource(read_trace(path), path, read_run_record(path), None)
        except (FileNotFoundError, ValueError) as exc:
            raise AnalysisError(f"{path}: not a run directory ({exc})") from None
    if not path.is_file():
        raise AnalysisError(f"{path}: no such run directory or file")
    if mapping is None:
        raise AnalysisError(f"{path}: a file sortie did not write needs a column mapping (--mapping FILE or "
                            f"--map COLUMN=PROPERTY; docs/regression.md)")
    return TraceSource(read_mapped_trace(path, mapping), path, None, mapping)
