"""Histories from other tools (flight test, another simulator, JSBSim's CSV output) as references.

A CSV file's columns are mapped onto JSBSim properties, with unit conversions, by a mapping file
(TOML, docs/regression.md) or ``--map COLUMN=PROPERTY[:CONVERSION]`` items. The history read is a
trace that :func:`sortie.analysis.regression.compare_traces` takes as it is, and that
:func:`import_reference` stores as a scenario's reference. No JSBSim.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pandas as pd

from sortie import project
from sortie.analysis.regression import time_base
from sortie.errors import AnalysisError
from sortie.provenance import Provenance
from sortie.runner.record.references import ReferenceMeta, write_reference
from sortie.schema import Reader, key_path, read_toml
from sortie.trace import TIME_COLUMN
from sortie.units import FT, KT, LBF

UNIT_CONVERSIONS: Mapping[str, Callable[[np.ndarray], np.ndarray]] = MappingProxyType({
    "ft->m": lambda x: x * FT,
    "m->ft": lambda x: x / FT,
    "deg->rad": np.deg2rad,
    "rad->deg": np.rad2deg,
    "kts->m/s": lambda x: x * KT,
    "m/s->kts": lambda x: x / KT,
    "kts->fps": lambda x: x * KT / FT,
    "fps->kts": lambda x: x * FT / KT,
    "m/s->fps": lambda x: x / FT,
    "fps->m/s": lambda x: x * FT,
    "km/h->kts": lambda x: x / 3.6 / KT,
    "deg/s->rad/s": np.deg2rad,
    "rad/s->deg/s": np.rad2deg,
    "ms->s": lambda x: x / 1000.0,
    "percent->norm": lambda x: x / 100.0,
    "lbs->N": lambda x: x * LBF,
    "N->lbs": lambda x: x / LBF,
    "none": lambda x: x,
})


def import_csv_reference(
    csv_path: Path | str,
    mapping: Mapping[str, str],
    units: Mapping[str, str] | None = None,
    time_column: str = "Time",
) -> pd.DataFrame:
    """Read a history written by another tool as a reference trace.

    Parameters
    ----------
    csv_path
        CSV file with a header row (flight test, another simulator, JSBSim's own CSV output).
    mapping
        CSV column -> JSBSim property name (the signal it is compared with). Columns not named
        are dropped.
    units
        CSV column -> conversion into the property's unit, one of :data:`UNIT_CONVERSIONS`
        (``"m->ft"``, ``"rad->deg"``, ``"kts->fps"`` ...). The time column may be converted too
        (``"ms->s"``).
    time_column
        The CSV's time column [s, unless converted]; it becomes ``time_s``.

    Returns
    -------
    pandas.DataFrame
        ``time_s`` then the mapped signals, float64, in the mapping's order.

    Raises
    ------
    AnalysisError
        The file cannot be read, a named column is missing, a conversion is unknown, two
        columns map to one signal, or a value is not a number.
    """
    csv_path = Path(csv_path)
    try:
        table = pd.read_csv(csv_path, skipinitialspace=True)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise AnalysisError(f"{csv_path}: cannot read the CSV file ({exc})") from None
    return map_columns(table, csv_path, mapping, units, time_column)


def map_columns(table: pd.DataFrame, source: Path | str, mapping: Mapping[str, str],
                units: Mapping[str, str] | None = None, time_column: str = "Time") -> pd.DataFrame:
    """A table read from ``source`` (CSV or Parquet) as a trace: its mapped columns, converted, as in
    :func:`import_csv_reference`. Missing values (empty cells, NaN) stay NaN."""
    units = dict(units or {})
    table.columns = [str(c).strip() for c in table.columns]
    wanted = [time_column, *(c for c in mapping if c != time_column)]
    absent = [c for c in wanted + list(units) if c not in table.columns]
    if absent:
        raise AnalysisError(f"{source}: no column {', '.join(map(repr, absent))}; the columns are "
                            f"{', '.join(map(repr, table.columns))}")
    for column, conversion in units.items():
        if conversion not in UNIT_CONVERSIONS:
            raise AnalysisError(f"{source}: column {column!r}: unknown unit conversion {conversion!r}; "
                                f"expected one of {', '.join(UNIT_CONVERSIONS)}")
    targets = [mapping[c] for c in wanted[1:]]
    repeated = sorted({t for t in targets if targets.count(t) > 1} | ({TIME_COLUMN} & set(targets)))
    if repeated:
        raise AnalysisError(f"{source}: several columns map to {', '.join(map(repr, repeated))}")
    out = {}
    for column, target in zip(wanted, [TIME_COLUMN, *targets]):
        try:
            values = pd.to_numeric(table[column], errors="raise").to_numpy(dtype=float)
        except (ValueError, TypeError) as exc:
            raise AnalysisError(f"{source}: column {column!r} is not numeric ({exc})") from None
        out[target] = UNIT_CONVERSIONS[units[column]](values) if column in units else values
    trace = pd.DataFrame(out)
    time_base(trace, f"{source}")
    return trace


@dataclass(frozen=True)
class ColumnMapping:
    """How a CSV history maps onto JSBSim properties: columns, unit conversions, time column."""

    columns: Mapping[str, str]  # CSV column -> JSBSim property
    units: Mapping[str, str]  # CSV column -> conversion (UNIT_CONVERSIONS)
    time_column: str = "Time"


_MAPPING_KEYS = {"time_column": False, "time_convert": False, "columns": False}
_COLUMN_KEYS = {"signal": True, "convert": False}


def load_column_mapping(path: Path | str) -> ColumnMapping:
    """Read a mapping file (TOML)::

        time_column = "Time"            # default "Time"
        time_convert = "ms->s"          # optional
        [columns]
        "/fdm/jsbsim/aero/alpha-deg" = "aero/alpha-deg"
        "alpha_rad" = { signal = "aero/alpha-deg", convert = "rad->deg" }

    Raises
    ------
    AnalysisError
        Not TOML, an unknown key, or a value of the wrong type; the message names the file, the
        key path, the value and what was expected.
    """
    _, data = read_toml(path, AnalysisError, "mapping file")
    reader = Reader(str(path), AnalysisError)
    reader.table(data, "", _MAPPING_KEYS, "the mapping file")
    time_column = reader.string(data, "time_column", "", "Time", expected="a column name")
    columns, units = {}, {}
    if "time_convert" in data:
        units[time_column] = reader.choice(data, "time_convert", "", UNIT_CONVERSIONS)
    for column, entry in reader.mapping(data.get("columns", {}), "columns",
                                        "a table of CSV column = property or { signal, convert }").items():
        where = key_path("columns", column)
        if isinstance(entry, str):
            columns[column] = entry
            continue
        reader.table(entry, where, _COLUMN_KEYS, "a column mapping")
        columns[column] = reader.string(entry, "signal", where, expected="the JSBSim property it is compared with")
        if "convert" in entry:
            units[column] = reader.choice(entry, "convert", where, UNIT_CONVERSIONS)
    if not columns:
        raise reader.fail("columns", "no columns: map at least one CSV column to a JSBSim property")
    return ColumnMapping(MappingProxyType(columns), MappingProxyType(units), time_column)


def parse_column_maps(items: Iterable[str], base: ColumnMapping | None = None) -> ColumnMapping:
    """Add ``COLUMN=PROPERTY[:CONVERSION]`` items (``--map``) to ``base``; ``COLUMN=time_s`` names the time column.

    Raises
    ------
    AnalysisError
        An item without ``=`` or with an empty side.
    """
    columns = dict(base.columns) if base else {}
    units = dict(base.units) if base else {}
    time_column = base.time_column if base else "Time"
    for item in items:
        column, equals, target = item.partition("=")
        conversion = None
        if ":" in target:
            target, _, conversion = target.rpartition(":")
        column, target = column.strip(), target.strip()
        if not equals or not column or not target:
            raise AnalysisError(f"--map {item!r}: expected COLUMN=PROPERTY or COLUMN=PROPERTY:CONVERSION "
                                f"(e.g. 'alpha_rad=aero/alpha-deg:rad->deg', 'Time=time_s')")
        if target == TIME_COLUMN:
            time_column = column
        else:
            columns[column] = target
        if conversion:
            units[column] = conversion.strip()
    if not columns:
        raise AnalysisError("no CSV column mapped to a JSBSim property (give --mapping FILE or --map COLUMN=PROPERTY)")
    return ColumnMapping(MappingProxyType(columns), MappingProxyType(units), time_column)


def import_reference(name: str, csv_path: Path | str, mapping: Mapping[str, str],
                     units: Mapping[str, str] | None = None, time_column: str = "Time",
                     references_dir: Path | str | None = None) -> ReferenceMeta:
    """Store a CSV history from another tool as the reference of scenario ``name``.

    Parameters are those of :func:`import_csv_reference`. Its checks allow the extra signals
    sortie logs that the CSV lacks; the report flags it as imported.
    """
    trace = import_csv_reference(csv_path, mapping, units, time_column)
    meta = ReferenceMeta(
        scenario=name, origin="imported", provenance=Provenance.capture(with_jsbsim=False),
        signals=tuple(c for c in trace.columns if c != TIME_COLUMN),
        samples=len(trace), start_s=float(trace[TIME_COLUMN].iloc[0]), end_s=float(trace[TIME_COLUMN].iloc[-1]),
        source=str(Path(csv_path)),
        import_mapping={"time_column": time_column, "columns": dict(mapping), "units": dict(units or {})},
    )
    write_reference(references_dir if references_dir is not None else project.references_dir(), trace, meta)
    return meta
