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

import numpy as np
import pandas as pd

from sortie.errors import SweepError
from sortie.io import PARQUET_OPTIONS, atomic_write, jsonable, write_json
from sortie.provenance import Provenance
from sortie.runner.studies.sweep_file import TIMING_COLUMNS, Sweep

if TYPE_CHECKING:
    from sortie.analysis.field_performance import PowerLawFit
    from sortie.analysis.monte_carlo import ResultStatistics

RESULTS_FILE = "results.parquet"
SUMMARY_PLOT_FILE = "summary.png"
SCALING_PLOT_FILE = "scaling.png"
SWEEP_RECORD_FILE = "sweep.json"
CONVERGENCE_PLOT_FILE = "convergence.png"


@dataclass(frozen=True)
class SweepScaling:
    """The ``[scaling]`` power law y ~ x^p fitted to the cases that gave both values."""

    x: str  # a column of the results
    y: str
    expected_exponent: float  # what the formula predicts
    fit: PowerLawFit | None  # None: not fitted (``error`` says why)
    error: str | None = None
    plot_path: Path | str | None = None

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
    summary_plot: Path | str | None = None  # a URL when the sweep went to a store
    scaling: SweepScaling | None = None  # only with a [scaling] table
    resumed_cases: int = 0  # cases whose rows were kept from an earlier run (--resume), not flown again
    statistics: tuple[ResultStatistics, ...] = ()  # random mode: each result's Monte Carlo statistics
    convergence_plot: Path | str | None = None

    def to_dict(self) -> dict:
        data = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        if self.scaling is None:
            del data["scaling"]
        if self.mode != "random":
            del data["statistics"], data["convergence_plot"]
        return jsonable(data)


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: its table (one row per case, in case order) and where it was written."""

    table: pd.DataFrame
    out_dir: Path | str  # <out>/<sweep name>: a folder, or a URL in a store
    results_path: Path | str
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


class ResultsWriter:
    """``results.parquet`` written as rows arrive, in case order: a row is held only until the rows
    of the cases before it have come, then written in batches, so the table is never all in memory.

    The file appears (atomically) at :meth:`close`, once every case has its row.
    """

    def __init__(self, sweep: Sweep, path: Path, batch_rows: int = 256) -> None:
        import pyarrow.parquet as pq

        self.sweep, self.path, self.batch_rows = sweep, Path(path), batch_rows
        self.schema = results_schema(sweep)
        self._next_case = 0
        self._waiting: dict[int, Mapping[str, Any]] = {}
        self._batch: list[Mapping[str, Any]] = []
        self._file_context = atomic_write(self.path)
        self._writer = pq.ParquetWriter(self._file_context.__enter__(), self.schema, **PARQUET_OPTIONS)

    def add(self, row: Mapping[str, Any]) -> None:
        self._waiting[int(row["case"])] = row
        while self._next_case in self._waiting:
            self._batch.append(self._waiting.pop(self._next_case))
            self._next_case += 1
            if len(self._batch) >= self.batch_rows:
                self._flush()

    def close(self) -> Path:
        """Write what is left and put the file in place; every case must have its row."""
        if self._next_case != self.sweep.case_count or self._waiting:
            raise SweepError(f"{self.path}: rows of {self._next_case} of {self.sweep.case_count} cases in order; "
                             "expected a row for every case")
        self._flush()
        self._writer.close()
        self._file_context.__exit__(None, None, None)
        return self.path

    def abort(self) -> None:
        """Drop the file being written (``path`` is left as it was)."""
        self._writer.close()
        error = SweepError("the results table was abandoned")
        self._file_context.__exit__(SweepError, error, None)

    def _flush(self) -> None:
        import pyarrow as pa

        if self._batch:
            frame = sweep_table(self._batch, self.sweep.columns(), self.sweep)
            self._writer.write_table(pa.Table.from_pandas(frame, schema=self.schema, preserve_index=False))
            self._batch = []


def results_schema(sweep: Sweep):
    """The Arrow schema of ``results.parquet``: each parameter's type from its values (a
    distribution's draws are floats), the results and timings float64, the texts strings."""
    import pyarrow as pa

    types = {"case": pa.int64()}
    for parameter in sweep.parameters:
        if parameter.distribution in ("uniform", "normal"):
            types[parameter.key_path] = pa.float64()
        else:
            types[parameter.key_path] = pa.array(list(parameter.values or parameter.arguments)).type
    types.update({spec: pa.float64() for spec in sweep.results if spec not in ("status", "stop_reason")})
    types.update({column: pa.float64() for column in TIMING_COLUMNS})
    return pa.schema([(column, types.get(column, pa.string())) for column in sweep.columns()])


def write_sweep_outputs(sweep: Sweep, results_path: Path, shown_dir: Path | str, executor: str,
                        provenance: Provenance, started: float, plot: bool, resumed_cases: int = 0) -> SweepResult:
    """Write the plots and ``sweep.json`` beside ``results_path`` (written by :class:`ResultsWriter`).

    ``shown_dir`` is where the sweep's files are to be found (its folder, or its URL in a store:
    the record and the result name them there). ``started`` is the sweep's start on
    :func:`time.perf_counter` [s]: its wall time runs to the table written.
    """
    import pyarrow.parquet as pq

    sweep_dir = results_path.parent
    table = pq.read_table(results_path).to_pandas()  # the table as any reader of the file sees it (dtypes included)
    wall_time_s = time.perf_counter() - started
    summary_plot = _plot_summary(sweep, table, sweep_dir / SUMMARY_PLOT_FILE) if plot else None
    scaling = None
    if sweep.scaling is not None:
        scaling = _fit_scaling(sweep, table, sweep_dir / SCALING_PLOT_FILE if plot else None)
    record = _sweep_record(sweep, table, executor, provenance, wall_time_s, summary_plot, scaling, resumed_cases)
    if sweep.statistics is not None:
        statistics, convergence_plot = _monte_carlo(sweep, table, sweep_dir / CONVERGENCE_PLOT_FILE if plot else None)
        record = dataclasses.replace(record, statistics=statistics, convergence_plot=convergence_plot)
    if str(shown_dir) != str(sweep_dir):  # the files' names where they are going
        record = dataclasses.replace(record, **{field: _shown(getattr(record, field), sweep_dir, shown_dir)
                                                for field in ("summary_plot", "convergence_plot")})
        if record.scaling is not None and record.scaling.plot_path is not None:
            record = dataclasses.replace(record, scaling=dataclasses.replace(
                record.scaling, plot_path=_shown(record.scaling.plot_path, sweep_dir, shown_dir)))
    write_json(sweep_dir / SWEEP_RECORD_FILE, record)
    return SweepResult(table=table, out_dir=shown_dir, results_path=_shown(results_path, sweep_dir, shown_dir),
                       record=record)


def _shown(path: Path | None, sweep_dir: Path, shown_dir: Path | str) -> Path | str | None:
    if path is None or str(shown_dir) == str(sweep_dir):
        return path
    return f"{shown_dir}/{Path(path).relative_to(sweep_dir).as_posix()}"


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
                  summary_plot: Path | None, scaling: SweepScaling | None, resumed_cases: int) -> SweepRecord:
    counts = table["status"].value_counts().to_dict()
    return SweepRecord(
        sweep_name=sweep.name, sweep_path=sweep.source_path, sweep_hash=sweep.sweep_hash(),
        scenario_path=sweep.scenario_path, mode=sweep.mode, seed=sweep.seed, cases=len(table),
        parameters=sweep.parameter_names(), results=sweep.results,
        status_counts=MappingProxyType({str(k): int(v) for k, v in counts.items()}), executor=executor,
        provenance=provenance, wall_time_s=wall_time_s, summary_plot=summary_plot, scaling=scaling,
        resumed_cases=resumed_cases)


def monte_carlo_values(sweep: Sweep, table: pd.DataFrame) -> dict[str, Any]:
    """Each numeric result's values over the cases, in case order, NaN where a case did not complete."""
    completed = (table["status"] == "completed").to_numpy()
    return {spec: np.where(completed, table[spec].to_numpy(dtype=float), np.nan)
            for spec in sweep.results if spec not in ("status", "stop_reason")}


def _monte_carlo(sweep: Sweep, table: pd.DataFrame, path: Path | None):
    """The statistics of each result (the completed cases') and their convergence plot."""
    from sortie.analysis.monte_carlo import convergence, result_statistics
    from sortie.analysis.sweep_plots import plot_convergence

    spec = sweep.statistics
    statistics, curves = [], []
    for result, values in monte_carlo_values(sweep, table).items():
        limit, above = spec.limits.get(result, (None, True))
        statistics.append(result_statistics(result, values, spec.confidence, spec.percentiles, limit, above))
        curves.append(convergence(result, values, spec.confidence, limit, above))
    plot = plot_convergence(curves, f"sweep {sweep.name}: convergence ({spec.confidence:.0%} intervals)",
                            path) if path is not None else None
    return tuple(statistics), plot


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
