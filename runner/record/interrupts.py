"""SIGINT and SIGTERM during a run: noted by a handler, acted on at the next logged sample."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager


class Interrupted(Exception):
    """Raised inside the step loop when SIGINT or SIGTERM arrives."""


_INTERRUPT: list[str] = []  # the signal that asked the current run to stop, if any


def _request_interrupt(signum, frame) -> None:
    """SIGINT/SIGTERM during a run: remembered, acted on at the next logged sample (so the trace
    and every sink hold the same samples: nothing is cut half-way through a row)."""
    _INTERRUPT.append(signal.Signals(signum).name)


@contextmanager
def interrupt_handlers() -> Iterator[None]:
    """SIGINT and SIGTERM request a clean stop inside the block (on the main thread only: Dask
    workers run tasks on other threads, where the worker's own handling stays)."""
    _INTERRUPT.clear()
    on_main_thread = threading.current_thread() is threading.main_thread()
    previous = ({s: signal.signal(s, _request_interrupt) for s in (signal.SIGTERM, signal.SIGINT)}
                if on_main_thread else {})
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def check_interrupt() -> None:
    """Raise :class:`Interrupted` if a run's stop was requested by a signal."""
    if _INTERRUPT:
        raise Interrupted(_INTERRUPT[0])
