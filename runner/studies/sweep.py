"""Sweeps: one scenario flown over many conditions, in parallel, into one table.

A sweep file (:mod:`~sortie.runner.studies.sweep_file`) names a base scenario, the parameters to
vary and the results to collect. :func:`run_sweep` flies every case on local processes or on a
Dask cluster (:mod:`~sortie.runner.studies.sweep_executors`), always through the same pure
function :func:`~sortie.runner.studies.sweep_case.run_case`, so both give the same table
(:mod:`~sortie.runner.studies.sweep_outputs`): ``<out>/<sweep name>/results.parquet``, one row
per case, with each case's run directory under ``<out>/<sweep name>/cases/``.

A case that cannot be built, flown or analysed is a row with status ``"error"`` (or the run's
``"failed"``) and its error; the sweep goes on.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

from sortie.bounds import WORKERS_PER_CPU, max_local_workers
from sortie.errors import OutputError, SweepError
from sortie.io import child_path, make_dir
from sortie.provenance import Provenance
from sortie.runner.record.interrupts import keyboard_interrupt_handlers
from sortie.runner.record.out_store import OutStore, local_path, shown_url
from sortie.runner.studies.sweep_case import CASE_ROW_FILE, CASES_DIR, read_case_row, unreturned_case_row
from sortie.runner.studies.sweep_executors import connect_dask, run_on_dask, run_on_processes
from sortie.runner.studies.sweep_file import Sweep
from sortie.runner.studies.sweep_outputs import (
    CONVERGENCE_PLOT_FILE,
    RESULTS_FILE,
    SCALING_PLOT_FILE,
    SUMMARY_PLOT_FILE,
    SWEEP_RECORD_FILE,
    ResultsWriter,
    SweepResult,
    write_sweep_outputs,
)

ProgressCallback = Callable[[int, int, Mapping[str, Any]], None]


def run_sweep(sweep: Sweep, out_dir: str | Path = "runs", workers: int | None = None,
              dask_address: Any = None, progress: ProgressCallback | None = None,
              plot: bool = True, resume: bool = False) -> SweepResult:
    """Fly every case of ``sweep`` and write ``<out_dir>/<sweep name>/results.parquet``.

    Each case's row is returned by the worker that flew it and streamed into the table as it comes
    (nothing is read back); its run folder and row (``case.json``) are in ``cases/<case name>``.

    Parameters
    ----------
    sweep
        A validated sweep (:func:`load_sweep`).
    out_dir
        Parent of the sweep's folder: a local folder (on a Dask cluster, one every worker sees at
        the same path), or the URL of a store (``s3://bucket/prefix``, ``file://``, ``memory://``,
        any fsspec protocol installed), which every worker reaches with its own credentials.
    workers
        Local worker processes (default: the CPU count); ignored with ``dask_address``.
    dask_address
        A Dask scheduler's address (``tcp://127.0.0.1:8786``) or a ``distributed.Client``: run
        the cases there instead of on local processes.
    progress
        Called as each case ends with (cases done, cases in all, the case's row).
    plot
        Draw ``summary.png`` for a one- or two-parameter sweep.
    resume
        Keep the rows of the cases an earlier run of the same sweep finished (same case hash: the
        same scenario, parameters and results) and fly only the others.

    Raises
    ------
    SweepError
        ``workers`` is not an integer from 1 to :data:`~sortie.bounds.WORKERS_PER_CPU` per CPU.
    OutputError
        The sweep's folder cannot be made, or the store cannot be written (one line, naming the
        URL without credentials).
    """
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or not 1 <= workers <= max_local_workers()):
        raise SweepError(f"workers: value {workers!r} is not an integer in [1, {max_local_workers()}] "
                         f"({WORKERS_PER_CPU} per CPU)")
    folder = local_path(out_dir)
    store = None
    if folder is not None:
        sweep_dir = child_path(folder.absolute(), sweep.name, "sweep name")
        target = str(sweep_dir)
    else:
        store = OutStore(str(out_dir)).child(sweep.name)  # the URL as given is checked first
        target = store.url
    executor = f"dask {dask_address if isinstance(dask_address, str) else type(dask_address).__name__}"
    if isinstance(dask_address, str):  # fail fast, before anything is written, when no scheduler answers
        dask_address = connect_dask(dask_address)
    try:
        if store is None:
            make_dir(sweep_dir, "sweep folder")
        else:
            store.check_writable()
            sweep_dir = Path(tempfile.mkdtemp(prefix=f"sortie-sweep-{sweep.name}-"))  # the table and plots, until stored
    except OutputError:
        if getattr(dask_address, "_sortie_owned", False):
            dask_address.close()
        raise
    try:
        with keyboard_interrupt_handlers():  # from here to the plots: Ctrl-C is KeyboardInterrupt, even if inherited ignored
            return _fly_sweep(sweep, sweep_dir, target, store, workers, dask_address, executor, progress, plot, resume)
    finally:
        if store is not None:
            shutil.rmtree(sweep_dir, ignore_errors=True)


def _fly_sweep(sweep: Sweep, sweep_dir: Path, target: str, store: OutStore | None, workers: int | None,
               dask_address: Any, executor: str, progress: ProgressCallback | None, plot: bool,
               resume: bool) -> SweepResult:
    from sortie.runner.flight.fdm import resolve_aircraft

    provenance = Provenance.capture(sweep.sweep_hash(), resolve_aircraft(sweep.base["scenario"]["aircraft"]).file_hash())
    started = time.perf_counter()
    kept = _stored_rows(target) if resume else {}
    writer = ResultsWriter(sweep, sweep_dir / RESULTS_FILE)
    done: set[int] = set()
    resumed = 0

    def take(row: Mapping[str, Any]) -> None:
        writer.add(row)
        done.add(int(row["case"]))
        if progress:
            progress(len(done), sweep.case_count, row)

    def to_fly() -> Iterator[dict]:
        nonlocal resumed
        for case in sweep.iter_cases():
            case = case.to_dict()
            row = read_case_row(kept.pop(case["name"]), case) if case["name"] in kept else None
            if row is None:
                yield case
            else:
                resumed += 1
                take(row)

    interrupted = False
    try:
        try:
            if dask_address is not None:
                run_on_dask(to_fly(), target, dask_address, take)
            else:
                workers = workers or os.cpu_count() or 1
                executor = f"local processes ({workers})"
                run_on_processes(to_fly(), target, workers, take)
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM: the cases flown are kept, the rest marked interrupted
            interrupted = True
            stored = _stored_rows(target)  # the rows of cases that ended as the sweep stopped
            stopped = KeyboardInterrupt("the sweep was interrupted")
            for case in sweep.iter_cases():
                if case.index not in done:
                    case = case.to_dict()
                    row = read_case_row(stored[case["name"]], case) if case["name"] in stored else None
                    take(row or unreturned_case_row(case, target, stopped))
        results_path = writer.close()
    except BaseException:
        writer.abort()
        raise
    shown_dir = sweep_dir if store is None else shown_url(store.url)
    result = write_sweep_outputs(sweep, results_path, shown_dir, executor, provenance, started, plot, resumed)
    if store is not None:
        for name in (RESULTS_FILE, SWEEP_RECORD_FILE, SUMMARY_PLOT_FILE, SCALING_PLOT_FILE, CONVERGENCE_PLOT_FILE):
            if (sweep_dir / name).is_file():
                store.put_file(sweep_dir / name, name)
    if interrupted:
        finished = int((result.table["status"] != "interrupted").sum())
        raise KeyboardInterrupt(f"sweep {sweep.name} interrupted after {finished} of {sweep.case_count} cases; "
                                f"{result.results_path} holds every case (the rest as 'interrupted'; "
                                f"--resume flies them)")
    return result


def _stored_rows(target: str) -> dict[str, bytes]:
    """The ``case.json`` of every case folder under the sweep's folder or URL ``target``: case name -> bytes."""
    folder = local_path(target)
    if folder is not None:
        found = {}
        for path in (folder / CASES_DIR).glob(f"*/{CASE_ROW_FILE}"):
            try:
                found[path.parent.name] = path.read_bytes()
            except OSError:
                continue  # flown again
        return found
    return {relative.split("/")[-2]: data
            for relative, data in OutStore(target).read_many(f"{CASES_DIR}/*/{CASE_ROW_FILE}").items()}
