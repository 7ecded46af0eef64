"""Where a sweep's cases fly: local worker processes or a Dask cluster, both through :func:`run_case`."""

from __future__ import annotations

import concurrent.futures
import contextlib
import hashlib
import multiprocessing
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path

from sortie.errors import SweepError
from sortie.runner.studies.sweep_case import error_row, run_case


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM ends the sweep as Ctrl-C does (main thread only; elsewhere the default stays)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt(signal.Signals(signum).name)

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _pool_context():
    # JSBSim is a C++ extension: a child forked from a parent that has imported it may inherit
    # its state; forkserver children fork from a clean server process, spawn ones start afresh.
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def run_on_processes(cases, sweep_dir: Path, workers: int, progress, rows: list[dict]) -> None:
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=_pool_context()) as pool:
        futures = {pool.submit(run_case, case, str(sweep_dir)): case for case in cases}
        try:
            for future in concurrent.futures.as_completed(futures):
                try:
                    row = future.result()
                except Exception as exc:  # noqa: BLE001 -- a worker died (e.g. a crash in JSBSim)
                    row = error_row(futures[future], exc, sweep_dir)
                rows.append(row)
                if progress:
                    progress(len(rows), len(cases), row)
        except BaseException:
            for future in futures:
                future.cancel()
            raise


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
                row = error_row(futures[future], exc, sweep_dir)
            rows.append(row)
            if progress:
                progress(len(rows), len(cases), row)
            future.release()
    finally:
        if own_client:
            client.close()
