"""Where a sweep's cases fly: local worker processes or a Dask cluster, both through :func:`run_case`."""

from __future__ import annotations

import concurrent.futures
import concurrent.futures.process
import contextlib
import hashlib
import itertools
import multiprocessing
import multiprocessing.connection
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator

from sortie.errors import SweepError
from sortie.runner.studies.sweep_case import run_case, unreturned_case_row


def _pool_context():
    # JSBSim is a C++ extension: a child forked from a parent that has imported it may inherit
    # its state; forkserver children fork from a clean server process, spawn ones start afresh.
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


_STOP = None  # in a pool's worker process: the sweep's event "fly no more cases" (from _start_worker)
PARENT_GONE_GRACE_S = 0.5  # a worker whose sweep died lets a flight under way close its files, then exits
RowCallback = Callable[[dict], None]


def _start_worker(stop) -> None:
    """A pool worker's start: it keeps the sweep's stop event, ignores SIGINT between flights
    (Ctrl-C reaches the whole process group: the sweep decides; a flight under way stops through
    its own handler, :func:`~sortie.runner.record.interrupts.interrupt_handlers`), and watches the
    sweep's process: should it die (SIGKILL), the worker stops its flight and exits."""
    global _STOP
    _STOP = stop
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_with_parent, args=(parent.sentinel,), daemon=True,
                         name="sortie-parent-watch").start()


def _exit_with_parent(sentinel) -> None:
    # The sentinel is a pipe the sweep's process holds open: readable (at end of file) once it is gone.
    # Without this a worker waits on its call queue for ever, keeping the forkserver and the
    # resource tracker alive with it.
    multiprocessing.connection.wait([sentinel])
    os.kill(os.getpid(), signal.SIGINT)  # a flight under way ends "interrupted", its files whole
    time.sleep(PARENT_GONE_GRACE_S)
    os._exit(1)


def _run_pooled_case(case, out: str) -> dict | None:
    """:func:`run_case` in a pool worker; None (not flown) once the sweep is stopping."""
    return None if _STOP.is_set() else run_case(case, out)


def run_on_processes(cases: Iterable[dict], out: str, workers: int, on_row: RowCallback) -> None:
    """Fly ``cases`` on ``workers`` local processes, calling ``on_row`` with each case's row as it ends.

    At most ``2 * workers`` cases are handed to the pool at a time, so the cases waiting are never
    all in memory. A worker that dies (a crash in JSBSim, the OOM killer) breaks the pool and the
    cases it held: each of those is flown again alone in a pool of its own, so the case that kills
    its worker again gets a row with the reason and the others their results; the remaining cases
    go on in a new pool. On KeyboardInterrupt no further case starts, the flights under way are
    asked to stop (SIGINT: each ends "interrupted" at its next logged sample), and their rows are
    taken in before the KeyboardInterrupt goes on.
    """
    cases = iter(cases)
    while True:
        suspects: list[dict] = []
        broken = _fly_on_pool(cases, workers, out, on_row, suspects)
        for case in suspects:
            _fly_on_pool(iter([case]), 1, out, on_row, None)
        if not broken:
            return


def _fly_on_pool(cases: Iterator[dict], workers: int, out: str, on_row: RowCallback,
                 suspects: list[dict] | None) -> bool:
    """Fly ``cases`` on a new pool until they run out or the pool breaks (True). The cases of a broken
    pool go to ``suspects`` (None: each gets its row, with the reason)."""
    context = _pool_context()
    stop = context.Event()
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                                initializer=_start_worker, initargs=(stop,)) as pool:
        pending: dict[concurrent.futures.Future, dict] = {}
        try:
            return _fly_in_pool(pool, cases, pending, out, on_row, 2 * workers, suspects)
        except KeyboardInterrupt:
            stop.set()
            for future in pending:
                future.cancel()
            for pid in list(pool._processes or {}):  # the pool's workers (there is no public way to them)
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGINT)
            for future in concurrent.futures.as_completed([f for f in pending if not f.cancelled()]):
                _take_row(future, pending[future], out, on_row, None)
            raise


def _fly_in_pool(pool, cases: Iterator[dict], pending: dict, out: str, on_row: RowCallback, window: int,
                 suspects: list[dict] | None) -> bool:
    """Keep ``window`` cases in ``pool`` until ``cases`` runs out; True when the pool broke (a worker died)."""
    broken = False
    while True:
        while not broken and len(pending) < window:
            case = next(cases, None)
            if case is None:
                break
            try:
                pending[pool.submit(_run_pooled_case, case, out)] = case
            except concurrent.futures.process.BrokenProcessPool:
                (suspects if suspects is not None else []).append(case)  # not flown: flown alone
                broken = True
        if not pending:
            return broken
        done, _ = concurrent.futures.wait(list(pending), return_when=concurrent.futures.FIRST_COMPLETED)
        for future in done:
            broken |= isinstance(future.exception(), concurrent.futures.process.BrokenProcessPool)
            _take_row(future, pending.pop(future), out, on_row, suspects)


def _take_row(future, case: dict, out: str, on_row: RowCallback, suspects: list[dict] | None) -> None:
    try:
        row = future.result()
    except concurrent.futures.process.BrokenProcessPool as exc:
        if suspects is not None:  # which of the pool's cases killed it is not known: each is flown again alone
            suspects.append(case)
            return
        row = unreturned_case_row(case, out, exc)
    except Exception as exc:  # noqa: BLE001 -- the task itself failed to reach the worker or come back
        row = unreturned_case_row(case, out, exc)
    if row is not None:  # None: not flown, the sweep is stopping
        on_row(row)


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


DASK_WINDOW_MIN = 64  # cases handed to a Dask cluster at a time, at least (two per worker thread beyond that)


def run_on_dask(cases: Iterable[dict], out: str, address, on_row: RowCallback) -> None:
    """Fly ``cases`` on the Dask cluster at ``address`` (or a ``distributed.Client``), calling
    ``on_row`` with each case's row as it ends; at most a window of cases is submitted at a time.
    On KeyboardInterrupt the sweep stops waiting: the tasks not started are cancelled, those under
    way finish on their workers."""
    from distributed import Client, as_completed

    own_client = not isinstance(address, Client) or getattr(address, "_sortie_owned", False)
    client = Client(address, set_as_default=False) if not isinstance(address, Client) else address
    submitted: dict[str, dict] = {}
    try:
        token = hashlib.sha256(f"{out}{time.time_ns()}".encode()).hexdigest()[:8]
        window = max(DASK_WINDOW_MIN, 2 * sum(client.nthreads().values()))
        cases = iter(cases)
        running = as_completed(loop=client.loop)

        def submit(case: dict) -> None:
            future = client.submit(run_case, case, out, pure=False, key=f"sortie-sweep-{case['name']}-{token}")
            submitted[future.key] = case
            running.add(future)

        for case in itertools.islice(cases, window):
            submit(case)
        for future in running:
            case = submitted.pop(future.key)
            try:
                row = future.result()
            except Exception as exc:  # noqa: BLE001 -- the worker died or the task was lost
                row = unreturned_case_row(case, out, exc)
            future.release()
            on_row(row)
            following = next(cases, None)
            if following is not None:
                submit(following)
    finally:
        if submitted:  # interrupted: the cases not started are not flown for no one
            with contextlib.suppress(Exception):
                client.cancel([f for f in running.futures if f.key in submitted])
        if own_client:
            client.close()
