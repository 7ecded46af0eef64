"""Where a sweep's cases fly: local worker processes or a Dask cluster, both through :func:`run_case`."""

from __future__ import annotations

import concurrent.futures
import contextlib
import hashlib
import multiprocessing
import os
import signal
import time
from pathlib import Path

from sortie.errors import SweepError
from sortie.runner.studies.sweep_case import run_case, unreturned_case_row


def _pool_context():
    # JSBSim is a C++ extension: a child forked from a parent that has imported it may inherit
    # its state; forkserver children fork from a clean server process, spawn ones start afresh.
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


_STOP = None  # in a pool's worker process: the sweep's event "fly no more cases" (from _start_worker)


def _start_worker(stop) -> None:
    """A pool worker's start: it keeps the sweep's stop event, and ignores SIGINT between flights
    (Ctrl-C reaches the whole process group: the sweep decides; a flight under way stops through
    its own handler, :func:`~sortie.runner.record.interrupts.interrupt_handlers`)."""
    global _STOP
    _STOP = stop
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_pooled_case(case, out_dir: str) -> dict | None:
    """:func:`run_case` in a pool worker; None (not flown) once the sweep is stopping."""
    return None if _STOP.is_set() else run_case(case, out_dir)


def run_on_processes(cases, sweep_dir: Path, workers: int, progress, rows: list[dict]) -> None:
    """Fly ``cases`` on ``workers`` local processes, appending each case's row to ``rows`` as it ends.

    On KeyboardInterrupt no further case starts, the flights under way are asked to stop (SIGINT:
    each ends "interrupted" at its next logged sample), and their rows are taken in before the
    KeyboardInterrupt goes on.
    """
    context = _pool_context()
    stop = context.Event()
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_start_worker,
                                                initargs=(stop,)) as pool:
        pending: dict[concurrent.futures.Future, dict] = {}
        try:
            for case in cases:
                pending[pool.submit(_run_pooled_case, case, str(sweep_dir))] = case
            _take_rows(pending, sweep_dir, progress, rows, len(cases))
        except KeyboardInterrupt:
            stop.set()
            for future in pending:
                future.cancel()
            for pid in list(pool._processes or {}):  # the pool's workers (there is no public way to them)
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGINT)
            _take_rows({f: case for f, case in pending.items() if not f.cancelled()}, sweep_dir, progress, rows,
                       len(cases))
            raise


def _take_rows(pending: dict, sweep_dir: Path, progress, rows: list[dict], total: int) -> None:
    """Append the row of each future of ``pending`` (future: case) as it ends, taking it out of ``pending``."""
    for future in concurrent.futures.as_completed(list(pending)):
        case = pending.pop(future)
        try:
            row = future.result()
        except Exception as exc:  # noqa: BLE001 -- a worker died (e.g. a crash in JSBSim)
            row = unreturned_case_row(case, sweep_dir, exc)
        if row is None:  # not flown: the sweep is stopping
            continue
        rows.append(row)
        if progress:
            progress(len(rows), total, row)


DASK_CONNECT_TIMEOUT_S = 10.0  # how long a Dask scheduler has to answer before the sweep gives up


def connect_dask(address: str, timeout_s: float = DASK_CONNECT_TIMEOUT_S):
    """A Dask client of the scheduler at ``address``, with :func:`run_on_dask` closing it afterwards.

    Raises
    ------
    SweepError
        No scheduler answered at ``address`` within ``timeout_s``.
    """
    import socket
    from urllib.parse import urlsplit

    from distributed import Client

    try:
        parts = urlsplit(address if "://" in address else f"tcp://{address}")
        if parts.scheme == "tcp" and parts.hostname and parts.port:  # a refused port answers at once
            socket.create_connection((parts.hostname, parts.port), timeout=timeout_s).close()
        client = Client(address, set_as_default=False, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise SweepError(f"--dask: value {address!r}: no Dask scheduler answered within {timeout_s:g} s "
                         f"({type(exc).__name__}: {' '.join(str(exc).split())[:200]}); expected the address of a running "
                         f"scheduler, e.g. tcp://127.0.0.1:8786") from None
    client._sortie_owned = True
    return client


def run_on_dask(cases, sweep_dir: Path, address, progress, rows: list[dict]) -> None:
    """Fly ``cases`` on the Dask cluster at ``address`` (or a ``distributed.Client``), appending each
    case's row to ``rows`` as it ends; on KeyboardInterrupt the sweep stops waiting (the tasks
    under way finish on their workers)."""
    from distributed import Client, as_completed

    own_client = not isinstance(address, Client) or getattr(address, "_sortie_owned", False)
    client = Client(address, set_as_default=False) if not isinstance(address, Client) else address
    try:
        token = hashlib.sha256(f"{sweep_dir}{time.time_ns()}".encode()).hexdigest()[:8]
        futures = {client.submit(run_case, case, str(sweep_dir), pure=False,
                                 key=f"sortie-sweep-{case['name']}-{token}"): case for case in cases}
        for future in as_completed(list(futures), loop=client.loop):
            try:
                row = future.result()
            except Exception as exc:  # noqa: BLE001 -- the worker died or the task was lost
                row = unreturned_case_row(futures[future], sweep_dir, exc)
            rows.append(row)
            if progress:
                progress(len(rows), len(cases), row)
            future.release()
    finally:
        if own_client:
            client.close()
