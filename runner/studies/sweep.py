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
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from sortie.errors import OutputError, SweepError
from sortie.io import child_path, make_dir
from sortie.provenance import Provenance
from sortie.runner.record.interrupts import keyboard_interrupt_handlers
from sortie.runner.studies.sweep_case import unreturned_case_row
from sortie.runner.studies.sweep_executors import connect_dask, run_on_dask, run_on_processes
from sortie.runner.studies.sweep_file import Sweep
from sortie.runner.studies.sweep_outputs import SweepResult, write_sweep_outputs

ProgressCallback = Callable[[int, int, Mapping[str, Any]], None]


def run_sweep(sweep: Sweep, out_dir: str | Path = "runs", workers: int | None = None,
              dask_address: Any = None, progress: ProgressCallback | None = None,
              plot: bool = True) -> SweepResult:
    """Fly every case of ``sweep`` and write ``out_dir/<sweep name>/results.parquet``.

    Parameters
    ----------
    sweep
        A validated sweep (:func:`load_sweep`).
    out_dir
        Parent of the sweep's folder; on a Dask cluster it must be visible to every worker at
        the same path (a shared file system).
    workers
        Local worker processes (default: the CPU count); ignored with ``dask_address``.
    dask_address
        A Dask scheduler's address (``tcp://127.0.0.1:8786``) or a ``distributed.Client``: run
        the cases there instead of on local processes.
    progress
        Called as each case ends with (cases done, cases in all, the case's row).
    plot
        Draw ``summary.png`` for a one- or two-parameter sweep.

    Raises
    ------
    SweepError
        ``workers`` is not a positive integer.
    """
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SweepError(f"workers: value {workers!r} is not a positive integer")
    sweep_dir = child_path(Path(out_dir).absolute(), sweep.name, "sweep name")
    executor = f"dask {dask_address if isinstance(dask_address, str) else type(dask_address).__name__}"
    if isinstance(dask_address, str):  # fail fast, before anything is written, when no scheduler answers
        dask_address = connect_dask(dask_address)
    try:
        make_dir(sweep_dir, "sweep folder")
    except OutputError:
        if getattr(dask_address, "_sortie_owned", False):
            dask_address.close()
        raise
    cases = [case.to_dict() for case in sweep.cases()]
    from sortie.runner.flight.fdm import resolve_aircraft

    provenance = Provenance.capture(sweep.sweep_hash(), resolve_aircraft(sweep.base["scenario"]["aircraft"]).file_hash())
    started = time.perf_counter()
    rows: list[dict[str, Any]] = []  # filled as cases end, so an interrupted sweep keeps them
    interrupted = False
    try:
        with keyboard_interrupt_handlers():
            if dask_address is not None:
                run_on_dask(cases, sweep_dir, dask_address, progress, rows)
            else:
                workers = workers or os.cpu_count() or 1
                executor = f"local processes ({workers})"
                run_on_processes(cases, sweep_dir, workers, progress, rows)
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM: write what was flown, the rest as interrupted
        interrupted = True
        done = {row["case"] for row in rows}
        stopped = KeyboardInterrupt("the sweep was interrupted")
        rows += [unreturned_case_row(case, sweep_dir, stopped) for case in cases if case["index"] not in done]
    result = write_sweep_outputs(sweep, rows, sweep_dir, executor, provenance, started, plot)
    if interrupted:
        finished = int((result.table["status"] != "interrupted").sum())
        raise KeyboardInterrupt(f"sweep {sweep.name} interrupted after {finished} of {len(cases)} cases; "
                                f"{result.results_path} holds every case (the rest as 'interrupted')")
    return result
