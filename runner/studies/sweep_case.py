"""One case of a sweep: build its scenario, fly it, and collect its results into a row.

:func:`run_case` is pure and picklable, the same function on local processes and on Dask
workers, so both give the same row. A case that cannot be built, flown or analysed is a row with
status ``"error"`` (or the run's ``"failed"``) and its error.
"""

from __future__ import annotations

import contextlib
import json
import math
import shutil
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sortie.io import child_path, refuse_link, write_json, write_text
from sortie.runner.record.run_directory import make_run_dir
from sortie.schema import show_value
from sortie.trace import TIME_COLUMN

CASES_DIR = "cases"
CASE_SCENARIO_FILE = "scenario.toml"  # the case's scenario as flown, in its run directory
CASE_ROW_FILE = "case.json"  # the case's hash and row, in its run directory
UNFINISHED_STATUSES = ("interrupted", "killed")  # a case stopped from outside: --resume flies it again


def run_case(case: Mapping[str, Any], out: str) -> dict[str, Any]:
    """Build, fly and measure one case; never raises: a failure is the row's status and error.

    Pure and picklable, the same function on local processes and on Dask workers. ``case`` is
    :meth:`SweepCase.to_dict`; ``out`` is the sweep's folder, a local path or a store's URL
    (:mod:`~sortie.runner.record.out_store`): the run directory is ``<out>/cases/<case name>``, flown
    in place on a local folder, else in a local staging folder uploaded when the case has ended.
    The row is written beside the run (``case.json``, with the case's hash: what ``--resume`` keeps)
    and returned: the sweep's table is made of the returned rows, no file is read back.

    Returns
    -------
    dict
        The row: case, name, parameters, status, stop_reason, results, error, run_dir (relative
        to ``out``), wall_time_s.
    """
    from sortie.runner.record.out_store import OutStore, local_path

    started = time.perf_counter()
    folder = local_path(out)
    if folder is not None:
        with contextlib.suppress(OSError):  # an earlier run's row goes before the case flies again
            (folder / CASES_DIR / case["name"] / CASE_ROW_FILE).unlink(missing_ok=True)
        row = _fly_case(case, folder, started)
        _write_case_row(folder / CASES_DIR / case["name"], case, row)
        return row
    staging = Path(tempfile.mkdtemp(prefix="sortie-case-"))
    try:
        row = _fly_case(case, staging, started)
        run_dir = staging / CASES_DIR / case["name"]
        if run_dir.is_dir():
            _write_case_row(run_dir, case, row)
            try:
                OutStore(out).put_dir(run_dir, f"{CASES_DIR}/{case['name']}")
            except Exception as exc:  # noqa: BLE001 -- the row says the run was not stored, the sweep goes on
                row["status"], row["error"] = "error", f"the run folder could not be stored: {type(exc).__name__}: {exc}"
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return row


def _fly_case(case: Mapping[str, Any], folder: Path, started: float) -> dict[str, Any]:
    """Fly ``case`` into ``folder/cases/<case name>`` and collect its row."""
    row = _blank_row(case)
    try:
        from sortie.runner.run import run_scenario
        from sortie.runner.scenario.parse import parse_scenario
        from sortie.runner.studies.after_flight import STUDY_STEPS

        refuse_link(folder / CASES_DIR)  # never written through a link sortie did not make
        run_dir = make_run_dir(child_path(folder / CASES_DIR, case["name"], "case name"))
        for name in (CASE_SCENARIO_FILE, CASE_ROW_FILE):
            refuse_link(run_dir / name)
        write_text(run_dir / CASE_SCENARIO_FILE, case["scenario_text"], durable=False)  # as the run's own files
        scenario = parse_scenario(case["scenario_text"], f"sweep case {case['name']}")
        result = run_scenario(scenario, run_dir.parent, after=STUDY_STEPS)
        _collect_results(row, case, result.record.to_dict(), result.run_dir)
    except Exception as exc:  # noqa: BLE001 -- the case fails, not the sweep
        row["status"], row["error"] = "error", f"{type(exc).__name__}: {exc}"
    row["wall_time_s"] = time.perf_counter() - started
    return row


def _write_case_row(run_dir: Path, case: Mapping[str, Any], row: Mapping[str, Any]) -> None:
    """``case.json`` in the case's run folder: its hash and its row (a case whose run stopped with
    the sweep is not kept by ``--resume``, so its row is not written)."""
    if row["status"] in UNFINISHED_STATUSES or not run_dir.is_dir() or run_dir.is_symlink() \
            or (run_dir / CASE_ROW_FILE).is_symlink():  # never through a link sortie did not make
        return
    with contextlib.suppress(OSError):  # a row that cannot be kept is flown again by --resume
        write_json(run_dir / CASE_ROW_FILE, {"hash": case["hash"], "row": row}, durable=False)


def read_case_row(data: bytes, case: Mapping[str, Any]) -> dict[str, Any] | None:
    """The row in a case's ``case.json`` (its bytes), if it is the row of ``case`` (same hash); else None."""
    try:
        stored = json.loads(data)
        row = stored["row"] if stored["hash"] == case["hash"] else None
    except (ValueError, KeyError, TypeError):
        return None
    if not isinstance(row, dict) or row.get("case") != case["index"] or row.get("status") in UNFINISHED_STATUSES:
        return None
    return row


def unreturned_case_row(case: Mapping[str, Any], out_dir: str | Path, exc: BaseException) -> dict[str, Any]:
    """The row of a case whose worker returned none: it died (``exc``), or the sweep stopped
    waiting for it (``exc`` a KeyboardInterrupt).

    A case whose run folder finished (its run ended and no process owns the folder) is a finished
    case: its results are collected from the folder, as :func:`run_case` would have. Otherwise
    the row says how the run stands: "killed" mid-flight, "interrupted" by the sweep, or "error".
    """
    from sortie.runner.record.out_store import OutStore, local_path
    from sortie.runner.record.run_lock import in_use
    from sortie.runner.record.run_record import read_run_record

    row = _blank_row(case)
    folder = local_path(out_dir)
    stored = None
    with contextlib.suppress(Exception):  # an unreadable row is as good as none: the folder is looked at
        if folder is not None:
            stored = read_case_row((folder / CASES_DIR / case["name"] / CASE_ROW_FILE).read_bytes(), case)
        else:
            found = OutStore(str(out_dir)).read_many(f"{CASES_DIR}/{case['name']}/{CASE_ROW_FILE}")
            stored = next((read_case_row(data, case) for data in found.values()), None)
    if stored is not None:
        return stored
    if folder is None:  # a store holds a case's folder only once it has ended, with its row
        if isinstance(exc, KeyboardInterrupt):
            row["status"], row["stop_reason"] = "interrupted", "sweep interrupted"
        row["error"] = f"{type(exc).__name__}: {exc}"
        return row
    run_dir = folder / CASES_DIR / case["name"]
    try:
        record = read_run_record(run_dir).to_dict()  # the results' key paths are run.json's
    except (OSError, ValueError):
        record = {}
    if record.get("status") not in (None, "running", "killed") and not in_use(run_dir):
        try:
            _collect_results(row, case, record, run_dir)
        except Exception as error:  # noqa: BLE001 -- e.g. a trace the dying worker left unreadable
            row["status"], row["error"] = "error", f"{type(error).__name__}: {error}"
        return row
    if record.get("status") == "killed":
        row["status"], row["stop_reason"] = "killed", record.get("stop_reason")
    elif isinstance(exc, KeyboardInterrupt):
        row["status"], row["stop_reason"] = "interrupted", "sweep interrupted"
    row["error"] = f"{type(exc).__name__}: {exc}"
    return row


def _blank_row(case: Mapping[str, Any]) -> dict[str, Any]:
    """A case's row before it has flown: status "error", no results (NaN)."""
    row: dict[str, Any] = {"case": int(case["index"]), "name": case["name"], **case["parameters"],
                           "status": "error", "stop_reason": None}
    row.update({r: math.nan for r in case["results"] if r not in ("status", "stop_reason")})
    row.update({"error": None, "run_dir": str(Path(CASES_DIR) / case["name"]), "wall_time_s": math.nan})
    return row


def _collect_results(row: dict[str, Any], case: Mapping[str, Any], record: Mapping[str, Any], run_dir: Path) -> None:
    """Fill ``row`` from a finished run: its record (as in ``run.json``) and the traces in ``run_dir``."""
    from sortie.runner.record.run_directory import BASELINE_RUN_NAME
    from sortie.runner.record.trace_writer import read_trace

    row["status"], row["stop_reason"] = str(record["status"]), record["stop_reason"]
    errors = []
    if record["status"] == "failed":
        errors.append(record["stop_reason"].removeprefix("error: "))
    else:
        baseline_dir = run_dir / BASELINE_RUN_NAME
        specs = [r for r in case["results"] if r not in ("status", "stop_reason")]
        if any(spec.startswith("modes.") for spec in specs):  # the mode fits take the whole trace
            trace = read_trace(run_dir)
            baseline = read_trace(baseline_dir) if baseline_dir.is_dir() else None
        else:  # only the signals the results name: most of a short case's read-back is not needed
            trace, baseline = _read_signals(run_dir, specs), None
        context = _CaseContext(record, trace, baseline)
        for spec in (r for r in case["results"] if r not in ("status", "stop_reason")):
            try:
                row[spec] = _collect(spec, context)
            except _ModesFailed as exc:
                errors += [] if str(exc) in errors else [str(exc)]
            except Exception as exc:  # noqa: BLE001 -- one result's failure is recorded, the rest go on
                errors.append(f"{spec}: {type(exc).__name__}: {exc}")
        if errors:
            row["status"] = "error"
    row["error"] = "; ".join(errors) if errors else None


def _read_signals(run_dir: Path, specs: list[str]) -> pd.DataFrame:
    """The time column and the signals ``specs`` name (``max:SIGNAL``, ``at:EVENT:SIGNAL``) from a
    finished run's ``trace.parquet`` (the whole trace, as :func:`read_trace`, without one); a signal
    the trace lacks is left out, for the result to say so."""
    import pyarrow.parquet as pq

    from sortie.runner.record.trace_writer import TRACE_FILE, check_trace, read_trace

    names = {spec.partition(":")[2].rpartition(":")[2] if spec.startswith("at:") else spec.partition(":")[2]
             for spec in specs if ":" in spec and not spec.startswith("event:")}
    path = run_dir / TRACE_FILE
    if not path.is_file():
        return read_trace(run_dir)
    available = pq.ParquetFile(path).schema_arrow.names
    columns = [TIME_COLUMN] + [n for n in available if n in names and n != TIME_COLUMN]
    return check_trace(pq.read_table(path, columns=columns).to_pandas(), str(path))


class _ModesFailed(Exception):
    """The case's mode identification failed (one error for every modes.* result)."""


class _CaseContext:
    """A flown case as its results are collected: the run record (as in ``run.json``), the trace,
    the baseline run's trace (None without one), all in memory; the modes identified once, on first use."""

    def __init__(self, record: Mapping[str, Any], trace: pd.DataFrame, baseline: pd.DataFrame | None) -> None:
        self.record, self.trace, self.baseline = record, trace, baseline
        self._modes = None

    def modes(self) -> dict[str, dict]:
        if self._modes is None:
            # imported here, not with the module: a Dask worker that imports jsbsim while it
            # unpickles a task loses what JSBSim's trimmer prints (measured: the stop reason of
            # a failed trim then lacks the trimmer's words)
            from sortie.runner.studies.mode_analysis import analyse_modes

            try:
                analysis = analyse_modes(self.trace, baseline=self.baseline, linearize=False).to_dict()
                self._modes = {m["name"]: m for e in analysis["estimates"] for m in e["modes"]}
            except Exception as exc:  # noqa: BLE001 -- recorded once for all of the case's mode results
                self._modes = _ModesFailed(f"modes: {type(exc).__name__}: {exc}")
        if isinstance(self._modes, _ModesFailed):
            raise self._modes
        return self._modes

    def signal(self, name: str) -> pd.Series:
        if name not in self.trace.columns:
            raise KeyError(f"signal {name!r} is not in the trace; log it (scenario log.add)")
        return self.trace[name]

    def event_time_s(self, name: str) -> float:
        times = [e["time_s"] for e in self.record["events"] if e["name"] == name]
        return float(times[0]) if times else math.nan


def _collect(spec: str, context: _CaseContext) -> float:
    record = context.record
    if spec == "end_time_s":
        return _number(record["end_time_s"], spec)
    if spec.startswith("trim."):
        node: Any = record["trim"] or {}
        steps = spec[5:].split(".")
        if len(steps) == 1 and steps[0] not in node:
            node = node.get("state", {})
        for step in steps:
            if not isinstance(node, Mapping) or step not in node:
                raise KeyError(f"no {step!r} in the trim result")
            node = node[step]
        return _number(node, spec)
    if spec.startswith("field_performance."):
        report = record["field_performance"] or {}
        if "error" in report:
            raise KeyError(f"no field-performance figures: {report['error']}")
        return _number(_walk(report, spec[18:].split("."), "the field-performance report"), spec)
    if spec.startswith("modes."):
        mode, _, field = spec[6:].rpartition(".")
        found = context.modes().get(mode)
        return math.nan if found is None or not found.get("excited", True) else _number(found.get(field), spec)
    kind, _, rest = spec.partition(":")
    if kind == "event":
        return context.event_time_s(rest)
    if kind == "at":
        event, _, name = rest.rpartition(":")
        t = context.event_time_s(event)
        series = context.signal(name)
        return math.nan if math.isnan(t) else float(np.interp(t, context.trace[TIME_COLUMN], series))
    values = context.signal(rest).to_numpy(dtype=float)
    if values.size == 0:
        return math.nan
    return float({"max": np.max, "min": np.min, "mean": np.mean,
                  "initial": lambda v: v[0], "final": lambda v: v[-1]}[kind](values))


def _walk(node: Any, steps: list[str], what: str) -> Any:
    """Follow dotted ``steps`` into nested mappings; a key may itself hold dots
    (``distance_to_clear_m.50.0``): the shortest run of steps that names a key is taken."""
    i = 0
    while i < len(steps):
        for j in range(i + 1, len(steps) + 1):
            key = ".".join(steps[i:j])
            if isinstance(node, Mapping) and key in node:
                node, i = node[key], j
                break
        else:
            raise KeyError(f"no {steps[i]!r} in {what}")
    return node


def _number(value: Any, spec: str) -> float:
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise TypeError(f"{spec} is {show_value(value)}, not a number")
    return float(value)
