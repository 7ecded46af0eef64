"""What a sweep writes: the results table, its record ``sweep.json``, the summary plot and the
``[scaling]`` power-law fit, and the :class:`SweepResult` that holds them."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import pandas as pd

from sortie.io import jsonable, write_json, write_parquet
from sortie.provenance import Provenance
from sortie.runner.studies.sweep_file import TIMING_COLUMNS, Sweep

if TYPE_CHECKING:
    from sortie.analysis.field_performance import PowerLawFit

RESULTS_FILE = "results.parquet"
SUMMARY_PLOT_FILE = "summary.png"
SCALING_PLOT_FILE = "scaling.png"
SWEEP_RECORD_FILE = "sweep.json"


@dataclass(frozen=True)
class SweepScaling:
    """The ``[scaling]`` power law y ~ x^p fitted to the cases that gave both values."""

    x: str  # a column of the results
    y: str
    expected_exponent: float  # what the formula predicts
    fit: PowerLawFit | None  # None: not fitted (``error`` says why)
    error: str | None = None
    plot_path: Path | None = None

    def to_dict(self) -> dict:
        """As in ``sweep.json``: x, y, expected_exponent, then the fit's fields (or the error) and the plot."""
        entry = {"x": self.x, "y": self.y, "expected_exponent": self.expected_exponent}
        entry.update({"error": self.error} if self.fit is None else self.fit.to_dict())
        if self.plot_path is not None:
            entry["plot"] = self.plot_path
        return jsonable(entry)


@dataclass(frozen=True)
class SweepRecord:
    """What produced a sweep's table (``sweep.json``)."""

    sweep_name: str
    sweep_path: Path | None  # the sweep file (None: given as text)
    sweep_hash: str
    scenario_path: Path | None  # the base scenario's file (None: embedded in the sweep file)
    mode: str
    seed: int | None
    cases: int
    parameters: tuple[str, ...]  # the swept key paths
    results: tuple[str, ...]  # the collected result specifications
    status_counts: Mapping[str, int]  # cases per status
    executor: str  # "local processes (N)" or "dask <address>"
    provenance: Provenance
    wall_time_s: float  # flying and tabulating the cases
    summary_plot: Path | None = None
    scaling: SweepScaling | None = None  # only with a [scaling] table

    def to_dict(self) -> dict:
        data = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        if self.scaling is None:
            del data["scaling"]
        return jsonable(data)


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: its table (one row per case, in case order) and where it was written."""

    table: pd.DataFrame
    out_dir: Path  # <out>/<sweep name>
    results_path: Path
    record: SweepRecord

    @property
    def failed(self) -> pd.DataFrame:
        """The cases that did not complete: status "error", "failed" or "interrupted"."""
        return self.table[self.table["status"].isin(("error", "failed", "interrupted"))]

    def to_dict(self) -> dict:
        return jsonable({"out_dir": self.out_dir, "results": self.results_path, "record": self.record,
                         "table": self.table.to_dict(orient="records")})

    def to_pandas(self) -> pd.DataFrame:
        return self.table


def write_sweep_outputs(sweep: Sweep, rows: Sequence[Mapping[str, Any]], sweep_dir: Path, executor: str,
                        provenance: Provenance, started: float, plot: bool) -> SweepResult:
    """Write the table of ``rows`` (``results.parquet``), the plots and ``sweep.json`` into ``sweep_dir``.

    ``started`` is the sweep's start on :func:`time.perf_counter` [s]: its wall time runs to the
    table written.
    """
    table = sweep_table(rows, sweep.columns(), sweep)
    results_path = sweep_dir / RESULTS_FILE
    import pyarrow as pa

    arrow_table = pa.Table.from_pandas(table, preserve_index=False)
    write_parquet(arrow_table, results_path)
    table = arrow_table.to_pandas()  # the table as any reader of the file sees it (dtypes included)
    wall_time_s = time.perf_counter() - started
    summary_plot = _plot_summary(sweep, table, sweep_dir / SUMMARY_PLOT_FILE) if plot else None
    scaling = None
    if sweep.scaling is not None:
        scaling = _fit_scaling(sweep, table, sweep_dir / SCALING_PLOT_FILE if plot else None)
    record = _sweep_record(sweep, table, executor, provenance, wall_time_s, summary_plot, scaling)
    write_json(sweep_dir / SWEEP_RECORD_FILE, record)
    return SweepResult(table=table, out_dir=sweep_dir, results_path=results_path, record=record)


def sweep_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str], sweep: Sweep) -> pd.DataFrame:
    """The rows as one table: sorted by case, columns in order, results as floats."""
    table = pd.DataFrame(sorted(rows, key=lambda r: r["case"]), columns=list(columns))
    table = table.reset_index(drop=True)
    table["case"] = table["case"].astype("int64")
    for spec in sweep.results:
        if spec not in ("status", "stop_reason"):
            table[spec] = table[spec].astype("float64")
    for column in TIMING_COLUMNS:
        table[column] = table[column].astype("float64")
    for column in ("name", "status", "stop_reason", "error", "run_dir"):
        table[column] = table[column].astype(object).where(table[column].notna(), None)
    return table


def _sweep_record(sweep: Sweep, table: pd.DataFrame, executor: str, provenance: Provenance, wall_time_s: float,
                  summary_plot: Path | None, scaling: SweepScaling | None) -> SweepRecord:
    counts = table["status"].value_counts().to_dict()
    return SweepRecord(
        sweep_name=sweep.name, sweep_path=sweep.source_path, sweep_hash=sweep.sweep_hash(),
        scenario_path=sweep.scenario_path, mode=sweep.mode, seed=sweep.seed, cases=len(table),
        parameters=sweep.parameter_names(), results=sweep.results,
        status_counts=MappingProxyType({str(k): int(v) for k, v in counts.items()}), executor=executor,
        provenance=provenance, wall_time_s=wall_time_s, summary_plot=summary_plot, scaling=scaling)


def _fit_scaling(sweep: Sweep, table: pd.DataFrame, path: Path | None) -> SweepScaling:
    """The power law of ``[scaling]`` fitted to the cases that gave both values (and its plot)."""
    from sortie.analysis.field_performance import fit_power_law, plot_scaling
    from sortie.errors import AnalysisError

    spec = sweep.scaling
    x, y = table[spec["x"]].to_numpy(dtype=float), table[spec["y"]].to_numpy(dtype=float)
    head = {"x": spec["x"], "y": spec["y"], "expected_exponent": spec["expected_exponent"]}
    try:
        fit = fit_power_law(x, y)
    except AnalysisError as exc:
        return SweepScaling(**head, fit=None, error=str(exc))
    plot_path = None
    if path is not None:
        plot_path = plot_scaling(x, y, spec["expected_exponent"], spec["x_label"], spec["y_label"],
                                 f"sweep {sweep.name}", path)
    return SweepScaling(**head, fit=fit, plot_path=plot_path)


def _plot_summary(sweep: Sweep, table: pd.DataFrame, path: Path) -> Path | None:
    from sortie.analysis.sweep_plots import plot_sweep_summary

    results = [r for r in ("end_time_s", *sweep.results) if r not in ("status", "stop_reason")]
    results = list(dict.fromkeys(r for r in results if r in table.columns))
    varied = [p.key_path for p in sweep.parameters if not p.fixed]
    return plot_sweep_summary(table, varied, results, f"sweep {sweep.name}", path)
