"""The reference store, a project's ``references/`` (:mod:`sortie.project`): one folder per scenario, keyed by its name (not by a test's)::

    references/manifest.toml                tolerances (sortie.runner.record.manifest)
    references/<scenario>/trace.parquet     the reference history (zstd-compressed Parquet)
    references/<scenario>/meta.json         what made it: provenance, origin, signals, span
    references/<scenario>/sources.json      or, instead of those two, several histories (sortie.runner.record.sources)
    references/<scenario>/obtained.parquet  after a failed check only: the history obtained (git-ignored)
    references/<scenario>/<signal>.png      after a failed check only: overlay and difference (git-ignored)

Reading and writing only: no JSBSim. References are made on request, by flying
(:func:`sortie.runner.studies.check.update_reference`) or from a CSV history
(:func:`sortie.runner.record.csv_import.import_reference`); ``sortie check --update`` does both.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from sortie import project
from sortie.errors import AnalysisError
from sortie.io import (
    ARCHIVE_PARQUET_OPTIONS,
    child_path,
    fsync_dir,
    make_dir,
    make_staging_dir,
    read_json,
    read_parquet,
    refuse_link,
    write_json,
    write_parquet,
)
from sortie.provenance import Provenance
from sortie.runner.record.trace_writer import check_trace
from sortie.schema import Reader

TRACE_NAME = "trace.parquet"
META_NAME = "meta.json"
OBTAINED_NAME = "obtained.parquet"
SOURCES_NAME = "sources.json"  # a multi-source reference (sortie.runner.record.sources) instead of trace.parquet
ORIGINS = ("sortie", "imported")
_META_REQUIRED = ("scenario", "origin", "provenance", "signals", "samples", "start_s", "end_s")
_META_OPTIONAL_STRINGS = ("scenario_file", "aircraft", "aircraft_file", "run_status", "stop_reason", "source")


@dataclass(frozen=True)
class ReferenceMeta:
    """What made a reference (``meta.json``)."""

    scenario: str
    origin: str  # "sortie" (flown by sortie) or "imported" (a CSV history from another tool)
    provenance: Provenance  # of the reference: the run's (flown) or the import's (no model, no JSBSim)
    signals: tuple[str, ...]
    samples: int
    start_s: float
    end_s: float
    scenario_file: str | None = None  # relative to the repository when inside it
    aircraft: str | None = None
    aircraft_file: str | None = None
    run_status: str | None = None
    stop_reason: str | None = None
    source: str | None = None  # imported: the CSV file
    import_mapping: Mapping[str, Any] | None = None  # imported: columns, units, time column

    def to_dict(self) -> dict:
        data = asdict(self)
        data["provenance"] = self.provenance.to_dict()
        data["signals"] = list(self.signals)
        data["import_mapping"] = dict(self.import_mapping) if self.import_mapping is not None else None
        return data

    @classmethod
    def from_dict(cls, data: Any, source: str = "meta.json") -> ReferenceMeta:
        """Read a stored ``meta.json``; raises AnalysisError naming ``source``, the key and the value."""
        reader = Reader(source, AnalysisError)
        reader.table(data, "", {name: name in _META_REQUIRED for name in cls.__dataclass_fields__}, "meta.json")
        reader.choice(data, "origin", "", ORIGINS)
        reader.string(data, "scenario", "")
        for name in _META_OPTIONAL_STRINGS:
            if data.get(name) is not None:
                reader.string(data, name, "", non_empty=False)
        if data.get("import_mapping") is not None:
            reader.mapping(data["import_mapping"], "import_mapping", "a table of the CSV import's columns and units")
        return cls(**{**data, "signals": reader.strings(data, "signals", "", "a signal name"),
                      "samples": reader.integer(data, "samples", "", low=0),
                      "start_s": reader.number(data, "start_s", ""), "end_s": reader.number(data, "end_s", ""),
                      "provenance": Provenance.from_dict(data["provenance"], source, AnalysisError)})


@dataclass(frozen=True)
class Reference:
    """A stored reference: its history and what made it."""

    name: str
    folder: Path
    trace: pd.DataFrame
    meta: ReferenceMeta


def write_reference(references_dir: Path | str, trace: pd.DataFrame, meta: ReferenceMeta) -> Path:
    """Write ``trace`` and ``meta`` as the reference of ``meta.scenario``; returns its folder.

    The folder is replaced whole (the new reference is written beside it, then renamed over it),
    so stale results of a previous failed check (obtained history, plots) go with the old one and
    an interrupted update leaves the old reference as it was.
    """
    def fill(staging: Path) -> None:
        write_parquet(trace, staging / TRACE_NAME, ARCHIVE_PARQUET_OPTIONS)
        write_json(staging / META_NAME, meta)

    return replace_reference_folder(references_dir, meta.scenario, fill)


def replace_reference_folder(references_dir: Path | str, name: str, fill: Callable[[Path], None]) -> Path:
    """Make the reference folder ``name`` whole beside the old one (``fill`` writes into it), then swap it in.

    On any failure, Ctrl-C included, the new folder is dropped and the old reference is left as it was.
    """
    folder = child_path(references_dir, name, "reference name")
    # a link there (a reference shared from elsewhere) would be swapped for a local folder, the shared
    # one left as it was and the link left behind as .NAME.old
    refuse_link(folder, "update the reference where the link points")
    store = make_dir(references_dir, "reference store")
    staging = make_staging_dir(store, f".{name}.", ".new")
    old = store / f".{name}.old"
    try:
        fill(staging)
        shutil.rmtree(old, ignore_errors=True)
        if folder.exists():
            os.replace(folder, old)
        os.replace(staging, folder)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        if not folder.exists() and old.exists():
            os.replace(old, folder)  # put the old reference back
        raise
    shutil.rmtree(old, ignore_errors=True)
    fsync_dir(store)
    return folder


def read_reference(references_dir: Path | str, name: str) -> Reference:
    """Read the reference of scenario ``name``.

    Raises
    ------
    AnalysisError
        No reference of that name, or its ``meta.json`` is invalid.
    """
    folder = child_path(references_dir, name, "reference name")
    trace_path, meta_path = folder / TRACE_NAME, folder / META_NAME
    if not trace_path.is_file() or not meta_path.is_file():
        raise AnalysisError(f"{folder}: no reference for {name!r} (needs {TRACE_NAME} and {META_NAME}; "
                            f"make one with `sortie check --update SCENARIO_FILE`)")
    data = read_json(meta_path, AnalysisError, f"a {META_NAME} written by sortie")
    meta = ReferenceMeta.from_dict(data, str(meta_path))
    trace = check_trace(read_parquet(trace_path, AnalysisError, "reference trace"), str(trace_path))
    return Reference(name=name, folder=folder, trace=trace, meta=meta)


def list_references(references_dir: Path | str | None = None) -> list[str]:
    """Names of the scenarios that have a reference in ``references_dir`` (default the project's), sorted."""
    folder = Path(references_dir) if references_dir is not None else project.references_dir()
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir()
                  if ((p / TRACE_NAME).is_file() and (p / META_NAME).is_file()) or (p / SOURCES_NAME).is_file())


def clear_check_outputs(folder: Path) -> None:
    """Remove what a failed check left in a reference folder (obtained history, plots)."""
    for path in list(folder.glob("obtained*")) + list(folder.glob("*.png")):
        path.unlink(missing_ok=True)

