"""Fly and compare: a scenario's run checked against its reference history (``sortie check``).

:func:`check_run` compares a run already flown; :func:`check_scenario_reference` flies, then
calls it.

The store is :mod:`sortie.runner.record.references`, the tolerances
:mod:`sortie.runner.record.manifest`, CSV histories :mod:`sortie.runner.record.csv_import` and
the comparison :func:`sortie.analysis.regression.compare_traces`; this module compares and, on
failure, writes the obtained history and one plot per failing signal beside the reference.
"""

from __future__ import annotations

import contextlib
import re
import tempfile
import time
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from sortie import project
from sortie.analysis.regression import RegressionReport, align_signal, compare_traces
from sortie.errors import AnalysisError
from sortie.io import ARCHIVE_PARQUET_OPTIONS, write_parquet
from sortie.provenance import Provenance
from sortie.runner.record.csv_import import ColumnMapping, import_csv_reference
from sortie.runner.record.manifest import MANIFEST_NAME, Manifest, load_manifest
from sortie.runner.record.references import (
    OBTAINED_NAME,
    Reference,
    ReferenceMeta,
    clear_check_outputs,
    list_references,
    read_reference,
    write_reference,
)
from sortie.runner.record.run_record import RunStatus
from sortie.runner.record.sources import (
    SourcesReference,
    is_sources_reference,
    read_csv_sources,
    read_sources_reference,
)
from sortie.runner.run import RunResult, run_scenario
from sortie.runner.scenario.model import Scenario
from sortie.runner.studies.after_flight import STUDY_STEPS
from sortie.trace import TIME_COLUMN

if TYPE_CHECKING:
    from sortie.analysis.multi_source import MultiSourceReport
    from sortie.runner.record.run_record import RunRecord


@dataclass(frozen=True)
class CheckResult:
    """One scenario checked against its reference."""

    scenario: str
    report: RegressionReport | MultiSourceReport  # the latter for a multi-source reference
    reference_dir: Path
    run_dir: Path | None  # None when nothing was flown
    obtained_path: Path | None  # the obtained history, written beside the reference on failure
    plot_paths: tuple[Path, ...]  # overlay-and-difference plot per failing signal
    wall_time_s: float
    error: str | None = None  # the run could not be flown (a trim failure, an error): its stop reason

    @property
    def passed(self) -> bool:
        return self.error is None and self.report.passed

    def to_dict(self) -> dict:
        return {
            "scenario": self.scenario, "report": self.report.to_dict(), "reference_dir": str(self.reference_dir),
            "run_dir": str(self.run_dir) if self.run_dir else None,
            "obtained_path": str(self.obtained_path) if self.obtained_path else None,
            "plot_paths": [str(p) for p in self.plot_paths], "wall_time_s": self.wall_time_s, "error": self.error,
        }


def update_reference(scenario: Scenario, references_dir: Path | str | None = None,
                     out_dir: Path | str | None = None) -> ReferenceMeta:
    """Fly ``scenario`` and write its trace as its reference, with the metadata beside it.

    Parameters
    ----------
    scenario
        A validated scenario; its name is the reference's name.
    references_dir
        The reference store (default the project's ``references/``).
    out_dir
        Parent of the run directory (default: a temporary folder, removed afterwards).
    """
    references_dir = references_dir if references_dir is not None else project.references_dir()
    if is_sources_reference(Path(references_dir) / scenario.name):
        raise AnalysisError(f"{Path(references_dir) / scenario.name}: a multi-source reference (histories from "
                            f"other tools); re-import it with `sortie check {scenario.name} --against CSV CSV ... "
                            f"--mapping TOML --update`, or remove the folder to make a sortie reference")
    with _run_parent(out_dir) as parent:
        result = flown_whole(run_scenario(scenario, parent, after=STUDY_STEPS))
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


def check_scenario_reference(
    scenario: Scenario,
    references_dir: Path | str | None = None,
    out_dir: Path | str | None = None,
    manifest: Manifest | None = None,
    plots: bool = True,
) -> CheckResult:
    """Fly ``scenario`` and compare its trace with its reference (:func:`check_run`).

    Parameters
    ----------
    scenario
        A validated scenario; its name selects the reference (none: nothing is flown).
    references_dir
        The reference store (default the project's ``references/``).
    out_dir
        Parent of the run directory (default: a temporary folder, removed afterwards).
    manifest
        Tolerances (default: ``manifest.toml`` of ``references_dir``).
    plots
        Draw the plots of failing signals.
    """
    started = time.perf_counter()
    references_dir = Path(references_dir) if references_dir is not None else project.references_dir()
    if scenario.name not in list_references(references_dir):
        return _missing(scenario.name, references_dir, started)
    reference = _read_any_reference(references_dir, scenario.name)  # a broken reference fails before the flight
    manifest = manifest if manifest is not None else load_manifest(references_dir / MANIFEST_NAME)
    with _run_parent(out_dir) as parent:
        checked = _check_against(flown_whole(run_scenario(scenario, parent, after=STUDY_STEPS)), reference, manifest,
                                 plots, started)
    return replace(checked, run_dir=checked.run_dir if out_dir is not None else None,
                   wall_time_s=time.perf_counter() - started)


def check_run(result: RunResult, references_dir: Path | str | None = None, manifest: Manifest | None = None,
              plots: bool = True) -> CheckResult:
    """Compare a run already flown with its scenario's reference, single- or multi-source.

    On failure the obtained history (``obtained.parquet``) and one plot per failing signal (an
    overlay and difference, or the sources' band) are written in the reference's folder; on
    success stale ones are removed. The run directory is only read.

    Parameters
    ----------
    result
        The run (:func:`sortie.runner.run.run_scenario`); its scenario's name selects the reference.
    references_dir
        The reference store (default the project's ``references/``).
    manifest
        Tolerances (default: ``manifest.toml`` of ``references_dir``).
    plots
        Draw the plots of failing signals.
    """
    started = time.perf_counter()
    name = result.record.scenario_name
    references_dir = Path(references_dir) if references_dir is not None else project.references_dir()
    if name not in list_references(references_dir):
        return _missing(name, references_dir, started)
    manifest = manifest if manifest is not None else load_manifest(references_dir / MANIFEST_NAME)
    return _check_against(result, _read_any_reference(references_dir, name), manifest, plots, started)


def _read_any_reference(references_dir: Path, name: str) -> Reference | SourcesReference:
    """The reference of ``name``: its single history, or the other tools' histories (a sources reference)."""
    if is_sources_reference(references_dir / name):
        return read_sources_reference(references_dir, name)
    return read_reference(references_dir, name)


def _check_against(result: RunResult, reference: Reference | SourcesReference, manifest: Manifest, plots: bool,
                   started: float) -> CheckResult:
    """:func:`check_run` once the reference is read."""
    name = result.record.scenario_name
    if isinstance(reference, SourcesReference):
        origins = sorted({entry.origin.rsplit("/", 1)[0] for entry in reference.meta.sources})
        flag = f"{len(reference.traces)} sources imported from other tools ({'; '.join(origins)})"
        report = compare_sources(name, result.trace, reference.traces, manifest, (flag,))
        outputs = write_sources_outputs(report, result.trace, reference.traces, reference.folder, manifest, plots)
    else:
        report = compare_traces(result.trace, reference.trace, manifest.tolerances_for(name),
                                manifest.wrap_angles_for(name), name, allow_extra=reference.meta.origin == "imported")
        flags = provenance_flags(reference.meta, result.record)
        if manifest.known_outside_for(name) or manifest.known_early_end_for(name):
            flags += (f"{manifest.source}: known_outside/known_early_end of {name!r} ignored: they apply to "
                      f"multi-source references only",)
        report = replace(report, provenance_flags=flags)
        outputs = write_check_outputs(report, result.trace, reference, manifest, plots)
    return CheckResult(name, report, reference.folder, result.run_dir, *outputs, time.perf_counter() - started,
                       _run_error(result))


def _missing(name: str, references_dir: Path, started: float) -> CheckResult:
    return CheckResult(name, missing_reference_report(name, references_dir), references_dir / name, None, None, (),
                       time.perf_counter() - started)


def flown_whole(result: RunResult) -> RunResult:
    """``result``, unless Ctrl-C or SIGTERM stopped its flight: then KeyboardInterrupt (part of a
    flight is neither checked nor stored as a reference), saying where the flight stopped."""
    if result.record.status == RunStatus.INTERRUPTED:
        raise KeyboardInterrupt(f"{result.record.scenario_name} {result.record.stop_reason}")
    return result


def _run_error(result: RunResult) -> str | None:
    """The run's stop reason when it could not be flown."""
    return result.record.stop_reason if result.record.status == "failed" else None


def compare_sources(name: str, obtained: pd.DataFrame, sources: Mapping[str, pd.DataFrame], manifest: Manifest,
                    flags: tuple[str, ...] = ()) -> MultiSourceReport:
    """The multi-source comparison with the manifest's tolerances (the band's widening), wrap-around angles
    and known-outside signals."""
    from sortie.analysis.multi_source import compare_to_sources

    report = compare_to_sources(obtained, sources, manifest.tolerances_for(name), manifest.wrap_angles_for(name), name,
                                manifest.known_outside_for(name), manifest.known_early_end_for(name))
    return replace(report, provenance_flags=flags)


def write_sources_outputs(report: MultiSourceReport, obtained: pd.DataFrame, sources: Mapping[str, pd.DataFrame],
                          folder: Path, manifest: Manifest, plots: bool = True) -> tuple[Path | None, tuple[Path, ...]]:
    """After a multi-source check: on failure the obtained history and a band plot per failing signal; else clean up."""
    clear_check_outputs(folder)
    if report.passed:
        return None, ()
    obtained_path = write_parquet(obtained, folder / OBTAINED_NAME, ARCHIVE_PARQUET_OPTIONS)
    plot_paths = []
    if plots:
        from sortie.analysis.multi_source import signal_band
        from sortie.analysis.multi_source_plots import plot_signal_band

        tolerances = manifest.tolerances_for(report.scenario)
        wrap = set(manifest.wrap_angles_for(report.scenario))
        for row in report.rows:
            if row.passed or not row.sources:
                continue
            band = signal_band(obtained, sources, row.signal, tolerances.for_signal(row.signal), row.signal in wrap)
            title = (f"{report.scenario}: {row.signal}  {row.outside_max:.3g} outside the band"
                     + (f" from {row.time_outside_s:.2f} s" if row.time_outside_s is not None else ""))
            plot_paths.append(plot_signal_band(band, folder / f"{sanitise_signal_name(row.signal)}.png", title))
    return obtained_path, tuple(plot_paths)


def check_against_sources(
    scenario: Scenario,
    csv_files: Mapping[str, Path | str],
    mapping: ColumnMapping,
    out_dir: Path | str = "runs/check",
    manifest: Manifest | None = None,
    plots: bool = True,
) -> CheckResult:
    """Fly ``scenario`` and compare it with several CSV histories of the same case, without storing them."""
    started = time.perf_counter()
    sources = read_csv_sources(csv_files, mapping)
    manifest = manifest if manifest is not None else load_manifest()
    result = flown_whole(run_scenario(scenario, out_dir, after=STUDY_STEPS))
    report = compare_sources(scenario.name, result.trace, sources, manifest,
                             (f"{len(sources)} sources from CSV files: {', '.join(map(str, csv_files.values()))}",))
    obtained_path, plot_paths = write_sources_outputs(report, result.trace, sources, result.run_dir, manifest, plots)
    return CheckResult(scenario.name, report, result.run_dir, result.run_dir, obtained_path, plot_paths,
                       time.perf_counter() - started, _run_error(result))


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
    result = flown_whole(run_scenario(scenario, out_dir, after=STUDY_STEPS))
    report = compare_traces(result.trace, reference_trace, manifest.tolerances_for(scenario.name),
                            manifest.wrap_angles_for(scenario.name), scenario.name, allow_extra=True)
    report = replace(report, provenance_flags=(f"reference imported from {csv_path}",))
    meta = ReferenceMeta(scenario=scenario.name, origin="imported", provenance=Provenance.capture(with_jsbsim=False),
                         signals=(), samples=len(reference_trace), start_s=0.0, end_s=0.0, source=str(csv_path))
    reference = Reference(scenario.name, result.run_dir, reference_trace, meta)
    obtained_path, plot_paths = write_check_outputs(report, result.trace, reference, manifest, plots)
    return CheckResult(scenario.name, report, result.run_dir, result.run_dir, obtained_path, plot_paths,
                       time.perf_counter() - started, _run_error(result))


def missing_reference_report(name: str, references_dir: Path | str) -> RegressionReport:
    """A failed report for a scenario that has no reference."""
    return RegressionReport(scenario=name, passed=False, rows=(), missing_signals=(), extra_signals=(),
                            duration_mismatch=None,
                            provenance_flags=(f"no reference in {Path(references_dir) / name} "
                                              f"(make one with `sortie check --update`)",))


def provenance_flags(meta: ReferenceMeta, record: RunRecord) -> tuple[str, ...]:
    """What differs between what made the reference and this run (its record says what it flew)."""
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
    if made.scenario_hash != now.scenario_hash:
        flags.append(f"scenario file changed since the reference "
                     f"(hash {_short(made.scenario_hash)} -> {_short(now.scenario_hash)})")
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
        from sortie.analysis.regression_plots import plot_signal_regression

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


def sanitise_signal_name(signal: str) -> str:
    """A file name for a signal's plot: ``aero/alpha-deg`` -> ``aero_alpha-deg``."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", signal).strip("_") or "signal"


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
        return path.relative_to(project.project_dir().resolve()).as_posix()
    except ValueError:
        return str(path)


def _short(digest: str | None) -> str:
    return digest[:12] if digest else "none"
