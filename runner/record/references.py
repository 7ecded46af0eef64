"""Reference histories: the store under ``references/``, its manifest of tolerances, and checks.

One folder per scenario, keyed by the scenario's name (not by a test's)::

    references/manifest.toml                tolerances per kind of signal, per signal, per scenario
    references/<scenario>/trace.parquet     the reference history (zstd-compressed Parquet)
    references/<scenario>/meta.json         what made it: scenario and aircraft hashes, versions, date
    references/<scenario>/obtained.parquet  after a failed check only: the history obtained (git-ignored)
    references/<scenario>/<signal>.png      after a failed check only: overlay and difference (git-ignored)

References are only written on request (:func:`update_reference`, :func:`import_reference`,
``sortie check --update``). The comparison itself is :func:`sortie.analysis.regression.compare_traces`.
"""

from __future__ import annotations

import contextlib
import json
import math
import tempfile
import time
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import pandas as pd
import pyarrow.parquet as pq

from sortie.analysis.regression import (
    DEFAULT_KIND_TOLERANCES,
    DEFAULT_TOLERANCE,
    DEFAULT_WRAP_ANGLES,
    RegressionReport,
    Tolerance,
    ToleranceTable,
    align_signal,
    compare_traces,
    import_csv_reference,
    plot_signal_regression,
    sanitise_signal_name,
)
from sortie.errors import AnalysisError
from sortie.io import ARCHIVE_PARQUET_OPTIONS, write_json, write_parquet
from sortie.provenance import Provenance
from sortie.runner.scenario.model import Scenario
from sortie.trace import TIME_COLUMN

ROOT = Path(__file__).resolve().parents[2]
REFERENCES_DIR = ROOT / "references"
SCENARIOS_DIR = ROOT / "scenarios"
MANIFEST_NAME = "manifest.toml"
TRACE_NAME = "trace.parquet"
META_NAME = "meta.json"
OBTAINED_NAME = "obtained.parquet"
ORIGINS = ("sortie", "imported")


# --- metadata ----------------------------------------------------------------------------------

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
    def from_dict(cls, data: Mapping[str, Any], source: str = "meta.json") -> ReferenceMeta:
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - known)
        if unknown:
            raise AnalysisError(f"{source}: unknown key {', '.join(map(repr, unknown))}; "
                                f"valid keys: {', '.join(sorted(known))}")
        required = ("scenario", "origin", "provenance", "signals", "samples", "start_s", "end_s")
        absent = [k for k in required if k not in data]
        if absent:
            raise AnalysisError(f"{source}: missing key {', '.join(map(repr, absent))}")
        if data["origin"] not in ORIGINS:
            raise AnalysisError(f"{source}: origin = {data['origin']!r}; expected one of {', '.join(ORIGINS)}")
        return cls(**{**data, "signals": tuple(data["signals"]),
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

    Stale results of a previous failed check (obtained history, plots) are removed.
    """
    folder = Path(references_dir) / meta.scenario
    folder.mkdir(parents=True, exist_ok=True)
    write_parquet(trace, folder / TRACE_NAME, ARCHIVE_PARQUET_OPTIONS)
    write_json(folder / META_NAME, meta)
    clear_check_outputs(folder)
    return folder


def read_reference(references_dir: Path | str, name: str) -> Reference:
    """Read the reference of scenario ``name``.

    Raises
    ------
    AnalysisError
        No reference of that name, or its ``meta.json`` is invalid.
    """
    folder = Path(references_dir) / name
    trace_path, meta_path = folder / TRACE_NAME, folder / META_NAME
    if not trace_path.is_file() or not meta_path.is_file():
        raise AnalysisError(f"{folder}: no reference for {name!r} (needs {TRACE_NAME} and {META_NAME}; "
                            f"make one with `sortie check --update SCENARIO_FILE`)")
    try:
        data = json.loads(meta_path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise AnalysisError(f"{meta_path}: not JSON ({exc})") from None
    meta = ReferenceMeta.from_dict(data, str(meta_path))
    return Reference(name=name, folder=folder, trace=pq.read_table(trace_path).to_pandas(), meta=meta)


def list_references(references_dir: Path | str = REFERENCES_DIR) -> list[str]:
    """Names of the scenarios that have a reference in ``references_dir``, sorted."""
    folder = Path(references_dir)
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir() if (p / TRACE_NAME).is_file() and (p / META_NAME).is_file())


def clear_check_outputs(folder: Path) -> None:
    """Remove what a failed check left in a reference folder (obtained history, plots)."""
    for path in list(folder.glob("obtained*")) + list(folder.glob("*.png")):
        path.unlink(missing_ok=True)


# --- manifest of tolerances ----------------------------------------------------------------------

@dataclass(frozen=True)
class Manifest:
    """``references/manifest.toml``: tolerances and wrap-around angles, with per-scenario overrides."""

    default: Tolerance = DEFAULT_TOLERANCE
    kinds: Mapping[str, Tolerance] = field(default_factory=lambda: DEFAULT_KIND_TOLERANCES)
    signals: Mapping[str, Tolerance] = field(default_factory=lambda: MappingProxyType({}))
    wrap_angles: tuple[str, ...] = DEFAULT_WRAP_ANGLES
    scenarios: Mapping[str, Mapping[str, Any]] = field(default_factory=lambda: MappingProxyType({}))
    source: str = "<defaults>"

    def tolerances_for(self, scenario: str) -> ToleranceTable:
        """The tolerance table of one scenario: the manifest's, then the scenario's overrides."""
        own = self.scenarios.get(scenario, {})
        return ToleranceTable(
            default=own.get("default", self.default),
            kinds=MappingProxyType({**self.kinds, **own.get("kinds", {})}),
            signals=MappingProxyType({**self.signals, **own.get("tolerances", {})}),
        )

    def wrap_angles_for(self, scenario: str) -> tuple[str, ...]:
        return tuple(self.scenarios.get(scenario, {}).get("wrap_angles", self.wrap_angles))


_MANIFEST_KEYS = ("wrap_angles", "tolerances", "scenarios")
_TOLERANCES_KEYS = ("default", "kinds", "signals")
_SCENARIO_KEYS = ("default", "kinds", "tolerances", "wrap_angles")
_TOLERANCE_KEYS = ("abs", "rel")


def load_manifest(path: Path | str | None = None) -> Manifest:
    """Read a manifest of tolerances; a missing file gives the defaults.

    Parameters
    ----------
    path
        The manifest (default ``references/manifest.toml``).

    Raises
    ------
    AnalysisError
        Not TOML, an unknown key, or a tolerance that is not a number >= 0; the message names the
        file, the key path and the valid keys.
    """
    path = Path(path) if path is not None else REFERENCES_DIR / MANIFEST_NAME
    if not path.is_file():
        return Manifest(source=str(path))
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise AnalysisError(f"{path}: not TOML ({exc})") from None
    where = str(path)
    _only(data, _MANIFEST_KEYS, where, "")
    tolerances = _table(data.get("tolerances", {}), where, "tolerances")
    _only(tolerances, _TOLERANCES_KEYS, where, "tolerances")
    default = _tolerance(tolerances["default"], where, "tolerances.default") if "default" in tolerances else DEFAULT_TOLERANCE
    kinds = {**DEFAULT_KIND_TOLERANCES, **_tolerance_map(tolerances.get("kinds", {}), where, "tolerances.kinds")}
    signals = _tolerance_map(tolerances.get("signals", {}), where, "tolerances.signals")
    wrap = _names(data["wrap_angles"], where, "wrap_angles") if "wrap_angles" in data else DEFAULT_WRAP_ANGLES
    scenarios = {}
    for name, entry in _table(data.get("scenarios", {}), where, "scenarios").items():
        key = f'scenarios."{name}"'
        entry = _table(entry, where, key)
        _only(entry, _SCENARIO_KEYS, where, key)
        own: dict[str, Any] = {}
        if "default" in entry:
            own["default"] = _tolerance(entry["default"], where, f"{key}.default")
        if "kinds" in entry:
            own["kinds"] = _tolerance_map(entry["kinds"], where, f"{key}.kinds")
        if "tolerances" in entry:
            own["tolerances"] = _tolerance_map(entry["tolerances"], where, f"{key}.tolerances")
        if "wrap_angles" in entry:
            own["wrap_angles"] = _names(entry["wrap_angles"], where, f"{key}.wrap_angles")
        scenarios[name] = MappingProxyType(own)
    return Manifest(default=default, kinds=MappingProxyType(kinds), signals=MappingProxyType(signals),
                    wrap_angles=wrap, scenarios=MappingProxyType(scenarios), source=where)


def _only(table: Mapping[str, Any], keys: Iterable[str], where: str, path: str) -> None:
    keys = tuple(keys)
    for key in table:
        if key not in keys:
            at = f"{path}.{key}" if path else key
            raise AnalysisError(f"{where}: unknown key {at!r}; valid keys{' in ' + path if path else ''}: "
                                f"{', '.join(keys)}")


def _table(value: Any, where: str, path: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise AnalysisError(f"{where}: {path} = {value!r}: expected a table")
    return value


def _tolerance(value: Any, where: str, path: str) -> Tolerance:
    value = _table(value, where, path)
    _only(value, _TOLERANCE_KEYS, where, path)
    if not value:
        raise AnalysisError(f"{where}: {path} is empty; give abs, rel or both")
    numbers = {}
    for key in _TOLERANCE_KEYS:
        number = value.get(key, 0.0)
        if isinstance(number, bool) or not isinstance(number, (int, float)) or not math.isfinite(number) or number < 0:
            raise AnalysisError(f"{where}: {path}.{key} = {number!r}: expected a number >= 0")
        numbers[key] = float(number)
    return Tolerance(**numbers)


def _tolerance_map(value: Any, where: str, path: str) -> dict[str, Tolerance]:
    return {name: _tolerance(entry, where, f'{path}."{name}"') for name, entry in _table(value, where, path).items()}


def _names(value: Any, where: str, path: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise AnalysisError(f"{where}: {path} = {value!r}: expected a list of property names")
    return tuple(value)


# --- scenarios by name -------------------------------------------------------------------------------

def scenario_files(scenarios_dir: Path | str = SCENARIOS_DIR) -> dict[str, Path]:
    """Scenario name -> file, from the ``[scenario] name`` of every ``*.toml`` in ``scenarios_dir``.

    Files that are not TOML or have no name are skipped (``sortie validate`` reports them).
    """
    found: dict[str, Path] = {}
    for path in sorted(Path(scenarios_dir).glob("*.toml")):
        try:
            name = tomllib.loads(path.read_text(encoding="utf-8"))["scenario"]["name"]
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, KeyError, TypeError):
            continue
        if isinstance(name, str):
            found.setdefault(name, path)
    return found


# --- writing references ---------------------------------------------------------------------------

def update_reference(scenario: Scenario, references_dir: Path | str = REFERENCES_DIR,
                     out_dir: Path | str | None = None) -> ReferenceMeta:
    """Fly ``scenario`` and write its trace as its reference, with the metadata beside it.

    Parameters
    ----------
    scenario
        A validated scenario; its name is the reference's name.
    references_dir
        The reference store.
    out_dir
        Parent of the run directory (default: a temporary folder, removed afterwards).
    """
    with _run_parent(out_dir) as parent:
        from sortie.runner.run import run_scenario

        result = run_scenario(scenario, parent, plot=False)
    record = result.record
    trace = result.trace
    meta = ReferenceMeta(
        scenario=scenario.name, origin="sortie", provenance=record.provenance,
        signals=tuple(c for c in trace.columns if c != TIME_COLUMN),
        samples=len(trace), start_s=float(trace[TIME_COLUMN].iloc[0]), end_s=float(trace[TIME_COLUMN].iloc[-1]),
        scenario_file=_relative(scenario.source_path),
        aircraft=record.aircraft, aircraft_file=_relative(Path(record.aircraft_file)),
        run_status=record.status, stop_reason=record.stop_reason,
    )
    write_reference(references_dir, trace, meta)
    return meta


def import_reference(name: str, csv_path: Path | str, mapping: Mapping[str, str],
                     units: Mapping[str, str] | None = None, time_column: str = "Time",
                     references_dir: Path | str = REFERENCES_DIR) -> ReferenceMeta:
    """Store a CSV history from another tool as the reference of scenario ``name``.

    Parameters are those of :func:`sortie.analysis.regression.import_csv_reference`. Its checks allow
    the extra signals sortie logs that the CSV lacks; the report flags it as imported.
    """
    trace = import_csv_reference(csv_path, mapping, units, time_column)
    meta = ReferenceMeta(
        scenario=name, origin="imported", provenance=Provenance.capture(with_jsbsim=False),
        signals=tuple(c for c in trace.columns if c != TIME_COLUMN),
        samples=len(trace), start_s=float(trace[TIME_COLUMN].iloc[0]), end_s=float(trace[TIME_COLUMN].iloc[-1]),
        source=str(Path(csv_path)),
        import_mapping={"time_column": time_column, "columns": dict(mapping), "units": dict(units or {})},
    )
    write_reference(references_dir, trace, meta)
    return meta


# --- checking ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class CheckResult:
    """One scenario checked against its reference."""

    scenario: str
    report: RegressionReport
    reference_dir: Path
    run_dir: Path | None  # None when nothing was flown
    obtained_path: Path | None  # the obtained history, written beside the reference on failure
    plot_paths: tuple[Path, ...]  # overlay-and-difference plot per failing signal
    wall_time_s: float

    @property
    def passed(self) -> bool:
        return self.report.passed

    def to_dict(self) -> dict:
        return {
            "scenario": self.scenario, "report": self.report.to_dict(), "reference_dir": str(self.reference_dir),
            "run_dir": str(self.run_dir) if self.run_dir else None,
            "obtained_path": str(self.obtained_path) if self.obtained_path else None,
            "plot_paths": [str(p) for p in self.plot_paths], "wall_time_s": self.wall_time_s,
        }


def check_scenario_reference(
    scenario: Scenario,
    references_dir: Path | str = REFERENCES_DIR,
    out_dir: Path | str | None = None,
    manifest: Manifest | None = None,
    plots: bool = True,
) -> CheckResult:
    """Fly ``scenario`` and compare its trace with its reference.

    On failure the obtained history (``obtained.parquet``) and one overlay-and-difference plot
    per failing signal are written in the reference's folder; on success stale ones are removed.

    Parameters
    ----------
    scenario
        A validated scenario; its name selects the reference.
    references_dir
        The reference store.
    out_dir
        Parent of the run directory (default: a temporary folder, removed afterwards).
    manifest
        Tolerances (default: ``manifest.toml`` of ``references_dir``).
    plots
        Draw the plots of failing signals.
    """
    started = time.perf_counter()
    references_dir = Path(references_dir)
    folder = references_dir / scenario.name
    if scenario.name not in list_references(references_dir):
        return CheckResult(scenario.name, missing_reference_report(scenario.name, references_dir), folder,
                           None, None, (), time.perf_counter() - started)
    reference = read_reference(references_dir, scenario.name)
    manifest = manifest if manifest is not None else load_manifest(references_dir / MANIFEST_NAME)
    with _run_parent(out_dir) as parent:
        from sortie.runner.run import run_scenario

        result = run_scenario(scenario, parent, plot=False)
        run_dir = result.run_dir if out_dir is not None else None
    report = compare_traces(result.trace, reference.trace, manifest.tolerances_for(scenario.name),
                            manifest.wrap_angles_for(scenario.name), scenario.name,
                            allow_extra=reference.meta.origin == "imported")
    flags = provenance_flags(reference.meta, scenario, result.record)
    report = replace(report, provenance_flags=flags)
    obtained_path, plot_paths = write_check_outputs(report, result.trace, reference, manifest, plots)
    return CheckResult(scenario.name, report, folder, run_dir, obtained_path, plot_paths,
                       time.perf_counter() - started)


def check_against_csv(
    scenario: Scenario,
    csv_path: Path | str,
    mapping: Mapping[str, str],
    units: Mapping[str, str] | None = None,
    time_column: str = "Time",
    out_dir: Path | str = "runs/check",
    manifest: Manifest | None = None,
    plots: bool = True,
) -> CheckResult:
    """Fly ``scenario`` and compare it with a CSV history from another tool, without storing it.

    Only the CSV's mapped signals are compared (sortie's other signals are listed as extra, not
    failures). On failure the obtained history and the plots go to the run directory.
    """
    started = time.perf_counter()
    reference_trace = import_csv_reference(csv_path, mapping, units, time_column)
    manifest = manifest if manifest is not None else load_manifest()
    from sortie.runner.run import run_scenario

    result = run_scenario(scenario, out_dir, plot=False)
    report = compare_traces(result.trace, reference_trace, manifest.tolerances_for(scenario.name),
                            manifest.wrap_angles_for(scenario.name), scenario.name, allow_extra=True)
    report = replace(report, provenance_flags=(f"reference imported from {csv_path}",))
    meta = ReferenceMeta(scenario=scenario.name, origin="imported", provenance=Provenance.capture(with_jsbsim=False),
                         signals=(), samples=len(reference_trace), start_s=0.0, end_s=0.0, source=str(csv_path))
    reference = Reference(scenario.name, result.run_dir, reference_trace, meta)
    obtained_path, plot_paths = write_check_outputs(report, result.trace, reference, manifest, plots)
    return CheckResult(scenario.name, report, result.run_dir, result.run_dir, obtained_path, plot_paths,
                       time.perf_counter() - started)


def missing_reference_report(name: str, references_dir: Path | str) -> RegressionReport:
    """A failed report for a scenario that has no reference."""
    return RegressionReport(scenario=name, passed=False, rows=(), missing_signals=(), extra_signals=(),
                            duration_mismatch=None,
                            provenance_flags=(f"no reference in {Path(references_dir) / name} "
                                              f"(make one with `sortie check --update`)",))


def provenance_flags(meta: ReferenceMeta, scenario: Scenario | None, record) -> tuple[str, ...]:
    """What differs between what made the reference and this run (``record``: its RunRecord)."""
    if meta.origin == "imported":
        return (f"reference imported from {meta.source} (not flown by sortie: versions and model unknown)",)
    flags = []
    made, now = meta.provenance, record.provenance
    if made.jsbsim_version != now.jsbsim_version:
        flags.append(f"reference made with jsbsim {made.jsbsim_version}, this run {now.jsbsim_version}")
    if meta.aircraft != record.aircraft:
        flags.append(f"reference made with aircraft {meta.aircraft}, this run {record.aircraft}")
    elif made.model_hash != now.model_hash:
        flags.append(f"aircraft model {record.aircraft} changed since the reference "
                     f"(file hash {_short(made.model_hash)} -> {_short(now.model_hash)})")
    if scenario is not None and made.scenario_hash != scenario.scenario_hash():
        flags.append(f"scenario file changed since the reference "
                     f"(hash {_short(made.scenario_hash)} -> {_short(scenario.scenario_hash())})")
    if made.sortie_version != now.sortie_version:
        flags.append(f"reference made with sortie {made.sortie_version}, this run {now.sortie_version}")
    if meta.run_status is not None and meta.run_status != record.status:
        flags.append(f"reference run {meta.run_status}, this run {record.status} ({record.stop_reason})")
    return tuple(flags)


def write_check_outputs(report: RegressionReport, obtained: pd.DataFrame, reference: Reference,
                        manifest: Manifest, plots: bool = True) -> tuple[Path | None, tuple[Path, ...]]:
    """After a check: on failure the obtained history and plots in the reference's folder; else clean up."""
    folder = reference.folder
    clear_check_outputs(folder)
    if report.passed:
        return None, ()
    obtained_path = write_parquet(obtained, folder / OBTAINED_NAME, ARCHIVE_PARQUET_OPTIONS)
    plot_paths = []
    if plots:
        tolerances = manifest.tolerances_for(report.scenario)
        wrap = set(manifest.wrap_angles_for(report.scenario))
        for row in report.rows:
            if row.passed or row.signal == TIME_COLUMN or row.signal not in reference.trace.columns \
                    or row.signal not in obtained.columns:
                continue
            aligned = align_signal(obtained, reference.trace, row.signal, tolerances.for_signal(row.signal),
                                   row.signal in wrap)
            if len(aligned.time_s) == 0:
                continue
            title = (f"{report.scenario}: {row.signal}  max |err| {row.max_abs_error:.4g} at {row.time_of_max_s:.2f} s"
                     + (f", first > tol at {row.first_exceedance_s:.2f} s" if row.first_exceedance_s is not None else ""))
            plot_paths.append(plot_signal_regression(aligned, folder / f"{sanitise_signal_name(row.signal)}.png", title))
    return obtained_path, tuple(plot_paths)


# --- files --------------------------------------------------------------------------------------

@contextlib.contextmanager
def _run_parent(out_dir: Path | str | None):
    if out_dir is not None:
        yield Path(out_dir)
        return
    with tempfile.TemporaryDirectory(prefix="sortie-check-") as temporary:
        yield Path(temporary)


def _relative(path: Path | None) -> str | None:
    if path is None:
        return None
    path = Path(path).resolve()
    try:
        return path.relative_to(ROOT).as_posix()
    except ValueError:
        return str(path)


def _short(digest: str | None) -> str:
    return digest[:12] if digest else "none"








# --- column mappings for CSV references --------------------------------------------------------------

@dataclass(frozen=True)
class ColumnMapping:
    """How a CSV history maps onto JSBSim properties: columns, unit conversions, time column."""

    columns: Mapping[str, str]  # CSV column -> JSBSim property
    units: Mapping[str, str]  # CSV column -> conversion (sortie.analysis.regression.UNIT_CONVERSIONS)
    time_column: str = "Time"


_MAPPING_KEYS = ("time_column", "time_convert", "columns")
_COLUMN_KEYS = ("signal", "convert")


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
        Not TOML, an unknown key, or a value of the wrong type.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise AnalysisError(f"{path}: no such mapping file") from None
    except tomllib.TOMLDecodeError as exc:
        raise AnalysisError(f"{path}: not TOML ({exc})") from None
    where = str(path)
    _only(data, _MAPPING_KEYS, where, "")
    time_column = data.get("time_column", "Time")
    if not isinstance(time_column, str):
        raise AnalysisError(f"{where}: time_column = {time_column!r}: expected a column name")
    columns, units = {}, {}
    if "time_convert" in data:
        units[time_column] = _string(data["time_convert"], where, "time_convert")
    for column, entry in _table(data.get("columns", {}), where, "columns").items():
        key = f'columns."{column}"'
        if isinstance(entry, str):
            columns[column] = entry
            continue
        entry = _table(entry, where, key)
        _only(entry, _COLUMN_KEYS, where, key)
        if "signal" not in entry:
            raise AnalysisError(f"{where}: {key} has no 'signal' (the JSBSim property it is compared with)")
        columns[column] = _string(entry["signal"], where, f"{key}.signal")
        if "convert" in entry:
            units[column] = _string(entry["convert"], where, f"{key}.convert")
    if not columns:
        raise AnalysisError(f"{where}: no [columns]: map at least one CSV column to a JSBSim property")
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


def _string(value: Any, where: str, path: str) -> str:
    if not isinstance(value, str):
        raise AnalysisError(f"{where}: {path} = {value!r}: expected a string")
    return value
