"""Multi-source references: several histories of one case (other simulations, other tools) in one reference.

A folder of the reference store (:mod:`sortie.runner.record.references`) that holds, instead of
one ``trace.parquet``::

    references/<scenario>/sources.json           what the sources are: names, files, origins, the column mapping
    references/<scenario>/sources/<source>.parquet  one history per source: time_s and the mapped signals

Each history is a CSV file read through a column mapping (:mod:`sortie.runner.record.csv_import`)
into JSBSim property names and units, so only the mapped columns are kept (zstd Parquet). The
comparison is :func:`sortie.analysis.multi_source.compare_to_sources`. No JSBSim.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from sortie.errors import AnalysisError
from sortie.io import ARCHIVE_PARQUET_OPTIONS, child_path, read_json, read_parquet, write_json, write_parquet
from sortie.provenance import Provenance, file_hash
from sortie.runner.record.csv_import import ColumnMapping, import_csv_reference
from sortie.runner.record.references import SOURCES_NAME, replace_reference_folder
from sortie.runner.record.trace_writer import check_trace
from sortie.schema import FOLDER_NAME_EXPECTED, Reader, folder_name_problem, show_value
from sortie.trace import TIME_COLUMN

SOURCES_DIR = "sources"
_SOURCE_KEYS = {"name": True, "file": True, "origin": True, "sha256": True, "samples": True, "start_s": True,
                "end_s": True, "signals": True}
_META_KEYS = {"scenario": True, "description": True, "provenance": True, "mapping": True, "sources": True}


@dataclass(frozen=True)
class SourceEntry:
    """One source of a multi-source reference."""

    name: str  # a folder-name-safe label, e.g. "sim-01"
    file: str  # its history, relative to the reference folder: sources/<name>.parquet
    origin: str  # where the CSV came from (a path, or repository@commit:path)
    sha256: str  # of the CSV file as read
    samples: int
    start_s: float
    end_s: float
    signals: tuple[str, ...]


@dataclass(frozen=True)
class SourcesMeta:
    """``sources.json``: the sources of a multi-source reference and how their columns were mapped."""

    scenario: str
    description: str
    provenance: Provenance  # of the import (sortie's version; no JSBSim)
    mapping: Mapping[str, Any]  # time_column, columns, units of the column mapping
    sources: tuple[SourceEntry, ...]

    def to_dict(self) -> dict:
        return {"scenario": self.scenario, "description": self.description, "provenance": self.provenance.to_dict(),
                "mapping": dict(self.mapping), "sources": [asdict(s) | {"signals": list(s.signals)} for s in self.sources]}

    @classmethod
    def from_dict(cls, data: Any, source: str) -> SourcesMeta:
        reader = Reader(source, AnalysisError)
        reader.table(data, "", _META_KEYS, SOURCES_NAME)
        entries = []
        for i, entry in enumerate(reader.array(data, "sources", "")):
            where = f"sources[{i}]"
            reader.table(entry, where, _SOURCE_KEYS, "a source")
            entries.append(SourceEntry(
                name=reader.folder_name(entry, "name", where), file=reader.string(entry, "file", where),
                origin=reader.string(entry, "origin", where), sha256=reader.string(entry, "sha256", where),
                samples=reader.integer(entry, "samples", where, low=0), start_s=reader.number(entry, "start_s", where),
                end_s=reader.number(entry, "end_s", where), signals=reader.strings(entry, "signals", where, "a signal")))
        if not entries:
            raise reader.fail("sources", "no sources; expected at least one")
        return cls(scenario=reader.string(data, "scenario", ""),
                   description=reader.string(data, "description", "", non_empty=False),
                   provenance=Provenance.from_dict(data["provenance"], source, AnalysisError),
                   mapping=reader.mapping(data["mapping"], "mapping", "the column mapping"), sources=tuple(entries))


@dataclass(frozen=True)
class SourcesReference:
    """A stored multi-source reference: every source's history and what they are."""

    name: str
    folder: Path
    meta: SourcesMeta
    traces: Mapping[str, pd.DataFrame]  # source name -> history


def is_sources_reference(folder: Path) -> bool:
    """Whether a reference folder holds several sources (``sources.json``) rather than one trace."""
    return (Path(folder) / SOURCES_NAME).is_file()


def import_sources(
    name: str,
    csv_files: Mapping[str, Path | str],
    mapping: ColumnMapping,
    references_dir: Path | str,
    origins: Mapping[str, str] | None = None,
    description: str = "",
) -> SourcesMeta:
    """Store CSV histories of one case, each mapped by ``mapping``, as the multi-source reference ``name``.

    Parameters
    ----------
    name
        The scenario's name (the reference folder).
    csv_files
        Source name (a folder name: letters, digits, ``_ - .``) -> CSV file. A column of the
        mapping that a file lacks is left out of that source (the NESC simulations do not all
        write every column); a file with none of the mapped columns is an error.
    mapping
        The column mapping (:func:`sortie.runner.record.csv_import.load_column_mapping`).
    references_dir
        The reference store.
    origins
        Source name -> where its file came from, for ``sources.json`` (default: the file's path).
    description
        What the sources are.

    Raises
    ------
    AnalysisError
        No files, a source name that is not a folder name, a file that cannot be read, has no
        mapped column or a time column that is not increasing.
    """
    if not csv_files:
        raise AnalysisError(f"{name}: no CSV files to import as sources")
    for source in csv_files:
        problem = folder_name_problem(source)
        if problem:
            raise AnalysisError(f"{name}: source name {show_value(source)} {problem}; expected {FOLDER_NAME_EXPECTED}")
    made: list[SourcesMeta] = []

    def fill(staging: Path) -> None:
        (staging / SOURCES_DIR).mkdir()
        entries = []
        for source, path in csv_files.items():
            trace = _read_source(path, mapping)
            relative = f"{SOURCES_DIR}/{source}.parquet"
            write_parquet(trace, staging / relative, ARCHIVE_PARQUET_OPTIONS)
            t = trace[TIME_COLUMN]
            entries.append(SourceEntry(source, relative, (origins or {}).get(source, str(path)), file_hash(path),
                                       len(trace), float(t.iloc[0]), float(t.iloc[-1]),
                                       tuple(c for c in trace.columns if c != TIME_COLUMN)))
        made.append(SourcesMeta(name, description, Provenance.capture(with_jsbsim=False),
                                {"time_column": mapping.time_column, "columns": dict(mapping.columns),
                                 "units": dict(mapping.units)}, tuple(entries)))
        write_json(staging / SOURCES_NAME, made[0])

    replace_reference_folder(references_dir, name, fill)
    return made[0]


def read_sources_reference(references_dir: Path | str, name: str) -> SourcesReference:
    """Read the multi-source reference ``name``.

    Raises
    ------
    AnalysisError
        No such reference, an invalid ``sources.json`` or a source history that cannot be read.
    """
    folder = child_path(references_dir, name, "reference name")
    meta_path = folder / SOURCES_NAME
    if not meta_path.is_file():
        raise AnalysisError(f"{folder}: no multi-source reference for {name!r} (needs {SOURCES_NAME})")
    data = read_json(meta_path, AnalysisError, f"a {SOURCES_NAME} written by sortie")
    meta = SourcesMeta.from_dict(data, str(meta_path))
    traces = {}
    for entry in meta.sources:
        path = folder / entry.file
        traces[entry.name] = check_trace(read_parquet(path, AnalysisError, "source history"), str(path))
    return SourcesReference(name, folder, meta, traces)


def read_csv_sources(csv_files: Mapping[str, Path | str], mapping: ColumnMapping) -> dict[str, pd.DataFrame]:
    """CSV histories read through ``mapping``, by source name (for a comparison without storing them)."""
    return {source: _read_source(path, mapping) for source, path in csv_files.items()}


def _read_source(path: Path | str, mapping: ColumnMapping) -> pd.DataFrame:
    try:
        header = pd.read_csv(path, nrows=0, skipinitialspace=True).columns
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise AnalysisError(f"{path}: cannot read the CSV file ({exc})") from None
    present = {str(c).strip() for c in header}
    columns = {c: s for c, s in mapping.columns.items() if c in present}
    if not columns:
        raise AnalysisError(f"{path}: none of the mapped columns ({', '.join(mapping.columns)}) is in the file")
    units = {c: u for c, u in mapping.units.items() if c in columns or c == mapping.time_column}
    return import_csv_reference(path, columns, units, mapping.time_column)
