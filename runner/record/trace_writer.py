"""Write a run's trace incrementally, so that a killed run keeps every chunk it flushed.

Rows go into an in-memory buffer; a full buffer becomes one Parquet chunk file in
``run_dir/trace.parts/``. ``close`` merges the chunks into ``run_dir/trace.parquet``, one chunk
at a time (never the whole trace in memory). Every file is written under a temporary name in its
final folder and then renamed, so a file under a final name is always whole and a killed
process leaves every chunk it wrote readable. Nothing is fsynced: the kernel keeps what a killed
process wrote, and only a crash of the machine could lose a run, which flies again bit for bit
(docs/architecture.md, "Durability", has the measurements).

The files describe themselves (``pyarrow.parquet.read_schema``): each column's field metadata
holds its ``unit`` and ``description`` (:func:`sortie.trace.column_metadata`), and the schema's
metadata what made the trace (the run's provenance, scenario and aircraft).
"""

from __future__ import annotations

import os
import re
import shutil
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from sortie.errors import AnalysisError
from sortie.io import PARQUET_OPTIONS, atomic_write, read_parquet
from sortie.trace import TIME_COLUMN, column_metadata

if TYPE_CHECKING:  # pandas is loaded only to read a trace back: a run that does not look at it never pays for it
    import pandas as pd

TRACE_FILE = "trace.parquet"
PARTS_DIR = "trace.parts"
_PART_NAME = re.compile(r"part-(\d{6,})\.parquet")


class TraceWriter:
    """Collect logged samples and write them to Parquet in whole chunks.

    Parameters
    ----------
    run_dir
        The run's folder; created if missing. It must not already hold a trace.
    columns
        Signal names: ``columns[0]`` is :data:`~sortie.trace.TIME_COLUMN`, the others JSBSim property names kept
        verbatim (``"aero/alpha-deg"``).
    rows_per_chunk
        Rows buffered in memory before they are written as one chunk file [-].
    flush_interval_s
        Wall-clock time [s] after which buffered rows are written as a chunk even if fewer
        than ``rows_per_chunk``: what a killed process can lose is bounded in time as well.
    metadata
        Key-value strings stored in every file's schema (e.g. :meth:`sortie.provenance.Provenance.to_metadata`).

    Raises
    ------
    ValueError
        The columns are empty, do not start with the time column or repeat a name.
    FileExistsError
        ``run_dir`` already holds a trace or trace chunks.
    """

    def __init__(self, run_dir: Path, columns: Sequence[str], rows_per_chunk: int = 20000,
                 flush_interval_s: float = 1.0, metadata: Mapping[str, str] | None = None):
        columns = list(columns)
        _check_columns(columns)
        if rows_per_chunk < 1:
            raise ValueError(f"rows_per_chunk must be at least 1, not {rows_per_chunk}")
        self._run_dir = Path(run_dir)
        self._parts_dir = self._run_dir / PARTS_DIR
        self._trace_path = self._run_dir / TRACE_FILE
        for existing in (self._trace_path, self._parts_dir):
            if existing.exists():
                raise FileExistsError(
                    f"{existing} already exists: a run folder holds one trace "
                    f"(remove it, or write to a fresh run folder)"
                )
        self._parts_dir.mkdir(parents=True)
        self._columns = columns
        self._ncols = len(columns)
        self._schema = pa.schema([pa.field(name, pa.float64(), metadata=column_metadata(name)) for name in columns],
                                 metadata=dict(metadata) if metadata else None)
        self._rows_per_chunk = int(rows_per_chunk)
        # A flat list of the buffered values: extending a list is the cheapest per-row work in
        # Python; the conversion to an array happens once per chunk.
        self._buffer: list[float] | None = []
        self._n = 0
        self._flush_interval_s = float(flush_interval_s)
        self._next_flush_s = time.monotonic() + self._flush_interval_s
        self._rows_flushed = 0
        self._parts = 0

    @property
    def run_dir(self) -> Path:
        """The run's folder."""
        return self._run_dir

    @property
    def columns(self) -> list[str]:
        """The signal names, in file order."""
        return list(self._columns)

    @property
    def rows_written(self) -> int:
        """Rows accepted by :meth:`append` so far (flushed to disk or still buffered)."""
        return self._rows_flushed + self._n

    @property
    def closed(self) -> bool:
        return self._buffer is None

    def append(self, row: Sequence[float]) -> None:
        """Add one sample: one value per column, in column order.

        Raises
        ------
        ValueError
            The writer is closed or ``row`` has the wrong number of values.
        """
        buffer = self._buffer
        if buffer is None:
            raise ValueError(f"trace writer for {self._run_dir} is closed")
        if len(row) != self._ncols:
            raise ValueError(f"trace row has {len(row)} values, the trace has {self._ncols} columns")
        buffer.extend(row)
        self._n += 1
        if self._n == self._rows_per_chunk or (self._n % 64 == 0 and time.monotonic() >= self._next_flush_s):
            self.flush()

    def flush(self) -> None:
        """Write the buffered rows as the next chunk file; nothing when the buffer is empty."""
        if self._buffer is None or self._n == 0:
            return
        columns = np.array(self._buffer, dtype=np.float64).reshape(self._n, self._ncols).T.copy()
        # from_buffers wraps the arrays as they are (pa.array would import pandas to look for a Series)
        table = pa.Table.from_arrays([pa.Array.from_buffers(pa.float64(), self._n, [None, pa.py_buffer(values)])
                                      for values in columns], schema=self._schema)
        part_path = self._parts_dir / f"part-{self._parts + 1:06d}.parquet"
        with atomic_write(part_path, durable=False) as file:
            pq.write_table(table, file, **PARQUET_OPTIONS)
        self._parts += 1
        self._rows_flushed += self._n
        self._n = 0
        self._buffer.clear()
        self._next_flush_s = time.monotonic() + self._flush_interval_s

    def close(self) -> Path:
        """Flush, merge the chunks into ``trace.parquet`` and remove ``trace.parts/``.

        Returns
        -------
        Path
            ``run_dir/trace.parquet``. Calling ``close`` again returns it and does nothing else.
        """
        if self._buffer is None:
            return self._trace_path
        self.flush()
        parts = _complete_parts(self._parts_dir)
        if len(parts) == 1:  # a whole file already: it becomes the trace as it is
            os.replace(parts[0], self._trace_path)
        else:
            with atomic_write(self._trace_path, durable=False) as file:
                with pq.ParquetWriter(file, self._schema, **PARQUET_OPTIONS) as writer:
                    if not parts:
                        writer.write_table(self._schema.empty_table())
                    for part in parts:
                        writer.write_table(_read_part(part))
        # trace.parquet is whole from here on; read_trace prefers it to any chunk left behind
        self._buffer = None
        shutil.rmtree(self._parts_dir)
        return self._trace_path

    def __enter__(self) -> TraceWriter:
        return self

    def __exit__(self, exc_type, exc, traceback) -> None:
        self.close()


def read_trace(run_dir: Path) -> pd.DataFrame:
    """Read a run's trace: ``trace.parquet``, or the complete chunks of a run that was killed.

    Parameters
    ----------
    run_dir
        The run's folder.

    Returns
    -------
    pandas.DataFrame
        One float64 column per signal, the time column first, in the order they were written.

    Raises
    ------
    FileNotFoundError
        ``run_dir`` holds neither ``trace.parquet`` nor a complete chunk in ``trace.parts/``.
    AnalysisError
        The trace is empty, corrupt or truncated, or not a trace (no time column first, a
        column that is not numbers); the message names the file.
    """
    run_dir = Path(run_dir)
    trace_path = run_dir / TRACE_FILE
    if trace_path.is_file():
        return check_trace(read_parquet(trace_path, AnalysisError), str(trace_path))
    parts_dir = run_dir / PARTS_DIR
    parts = _complete_parts(parts_dir) if parts_dir.is_dir() else []
    if not parts:
        if parts_dir.is_dir():
            raise FileNotFoundError(
                f"{run_dir}: no {TRACE_FILE} and no complete chunk in {PARTS_DIR}/ "
                f"(the run stopped before its first chunk was written)"
            )
        raise FileNotFoundError(f"{run_dir}: no trace: neither {TRACE_FILE} nor {PARTS_DIR}/ exists")
    try:
        trace = pa.concat_tables([_read_part(part) for part in parts]).to_pandas()
    except (pa.ArrowException, OSError) as exc:
        raise AnalysisError(f"{parts_dir}: a chunk is not readable Parquet ({exc}); expected chunks written by sortie") from None
    return check_trace(trace, str(parts_dir))


class TraceColumns:
    """A run's ``trace.parquet`` read one column at a time, never whole: ``columns`` and
    ``trace[name]`` (a read-only float64 array), as a DataFrame's columns are looked up.

    What the run plot reads, so that plotting a long run holds a few columns in memory, not the
    trace (and loads no pandas). Use it as a context manager (it keeps the file open).

    Raises
    ------
    AnalysisError
        The file is not readable Parquet; the message names it.
    """

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        try:
            self._file = pq.ParquetFile(self.path)
        except (pa.ArrowException, OSError) as exc:
            raise AnalysisError(f"{self.path}: not readable Parquet ({exc}); expected a trace written by sortie") from None
        self.columns = list(self._file.schema_arrow.names)

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.columns:
            raise KeyError(name)
        return _column_values(self._file.read(columns=[name]).column(0))

    def chunks(self) -> Iterator[dict[str, np.ndarray]]:
        """The trace a row group at a time (one chunk of the run each): column name -> values."""
        for index in range(self._file.num_row_groups):
            table = self._file.read_row_group(index)
            yield {name: _column_values(column) for name, column in zip(self.columns, table.columns, strict=True)}

    def __len__(self) -> int:
        return self._file.metadata.num_rows

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> TraceColumns:
        return self

    def __exit__(self, exc_type, exc, traceback) -> None:
        self.close()


def _column_values(column: pa.ChunkedArray) -> np.ndarray:
    parts = [_float_values(chunk) for chunk in column.chunks]
    if len(parts) == 1:
        return parts[0]
    return np.concatenate(parts) if parts else np.empty(0)


def _float_values(chunk: pa.Array) -> np.ndarray:
    """A float64 Arrow array's values without a copy (``to_numpy`` would import pandas)."""
    if chunk.null_count or chunk.type != pa.float64():
        return np.asarray(chunk.cast(pa.float64()).fill_null(np.nan).to_numpy(zero_copy_only=False))
    return np.frombuffer(chunk.buffers()[1], dtype=np.float64, count=len(chunk), offset=chunk.offset * 8)


def check_trace(trace: pd.DataFrame, source: str) -> pd.DataFrame:
    """``trace`` when it is one: the time column first, every column numbers; raises AnalysisError naming ``source``."""
    import pandas as pd

    columns = list(trace.columns)
    if not columns or columns[0] != TIME_COLUMN:
        first = repr(columns[0]) if columns else "no column"
        raise AnalysisError(f"{source}: first column {first} is not the time; expected {TIME_COLUMN!r} first")
    for name in columns:
        if not pd.api.types.is_numeric_dtype(trace[name]) or pd.api.types.is_bool_dtype(trace[name]):
            raise AnalysisError(f"{source}: column {name!r}: values of type {trace[name].dtype} are not numbers; "
                                f"expected one number per sample")
    return trace


def _complete_parts(parts_dir: Path) -> list[Path]:
    """The chunk files under their final names, in the order they were written."""
    numbered = []
    for path in parts_dir.iterdir():
        match = _PART_NAME.fullmatch(path.name)
        if match:
            numbered.append((int(match.group(1)), path))
    return [path for _, path in sorted(numbered)]


def _check_columns(columns: list[str]) -> None:
    if not columns or columns[0] != TIME_COLUMN:
        first = repr(columns[0]) if columns else "nothing"
        raise ValueError(f"a trace's first column must be {TIME_COLUMN!r}, not {first}")
    names = set()
    for name in columns:
        if not isinstance(name, str) or not name:
            raise ValueError(f"trace column names must be non-empty strings, not {name!r}")
        if name in names:
            raise ValueError(f"trace column {name!r} appears twice")
        names.add(name)


def _read_part(path: Path) -> pa.Table:
    """One chunk file (``pq.ParquetFile``: ``pq.read_table`` loads the datasets library, 65 MB of RSS)."""
    with pq.ParquetFile(path) as part:
        return part.read()
