"""Two traces compared with the reference tolerances (``sortie compare A B``): run folders or mapped CSV/Parquet files.

The comparison, report and plots are ``sortie check``'s (:func:`sortie.analysis.regression.compare_traces`,
:func:`sortie.runner.studies.check.write_check_outputs`); B plays the reference. The tolerances are
the manifest's for the scenario named (by default A's, when A is a run).
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

from sortie.analysis.regression import compare_traces
from sortie.io import make_dir
from sortie.provenance import Provenance
from sortie.runner.record.csv_import import ColumnMapping
from sortie.runner.record.manifest import Manifest, load_manifest
from sortie.runner.record.references import Reference, ReferenceMeta
from sortie.runner.record.trace_import import TraceSource, read_trace_source
from sortie.runner.studies.check import CheckResult, write_check_outputs
from sortie.trace import TIME_COLUMN


def compare_sources(a: Path | str, b: Path | str, mapping: ColumnMapping | None = None, name: str | None = None,
                    out_dir: Path | str = "runs/compare", manifest: Manifest | None = None,
                    plots: bool = True) -> CheckResult:
    """Compare trace A with trace B (the reference) as ``sortie check`` compares a run with its reference.

    Parameters
    ----------
    a, b
        Run directories, or CSV/Parquet files read through ``mapping``.
    mapping
        The column mapping of the files among ``a`` and ``b``.
    name
        The scenario whose tolerances apply (default: A's scenario if A is a run, else B's, else
        the manifest's defaults); it names the report.
    out_dir
        Where, on failure, A's history and the plots go (``out_dir/<name>/``).
    manifest
        The tolerances (default: the project's ``references/manifest.toml``).
    plots
        Write an overlay plot per failing signal.
    """
    started = time.perf_counter()
    sources = [read_trace_source(p, mapping if not Path(p).is_dir() else None) for p in (a, b)]
    name = name or next((s.record.scenario_name for s in sources if s.record is not None), Path(a).stem)
    manifest = manifest if manifest is not None else load_manifest()
    obtained, reference = sources[0].trace, sources[1].trace
    # a file holds the columns it was mapped to: the other side's extra signals are not failures
    imported = not all(s.is_run for s in sources)
    report = compare_traces(obtained, reference, manifest.tolerances_for(name), manifest.wrap_angles_for(name), name,
                            allow_extra=imported)
    report = replace(report, provenance_flags=report.provenance_flags + _flags(sources))
    folder = make_dir(Path(out_dir) / name, "output folder")
    meta = ReferenceMeta(scenario=name, origin="imported" if not sources[1].is_run else "sortie",
                         provenance=Provenance.capture(with_jsbsim=False),
                         signals=tuple(c for c in reference.columns if c != TIME_COLUMN), samples=len(reference),
                         start_s=float(reference[TIME_COLUMN].iloc[0]), end_s=float(reference[TIME_COLUMN].iloc[-1]),
                         source=str(b))
    obtained_path, plot_paths = write_check_outputs(report, obtained, Reference(name, folder, reference, meta),
                                                    manifest, plots)
    return CheckResult(name, report, folder, sources[0].path if sources[0].is_run else None, obtained_path,
                       plot_paths, time.perf_counter() - started)


def _flags(sources: list[TraceSource]) -> tuple[str, ...]:
    return tuple(f"{'A' if i == 0 else 'B'} read from {s.path} through a column mapping"
                 for i, s in enumerate(sources) if not s.is_run)
