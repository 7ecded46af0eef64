"""SIGINT and SIGTERM: during a run, noted by a handler and acted on at the next logged sample;
around a sweep, raised as KeyboardInterrupt. Both installed explicitly, whatever disposition the
process inherited (a background job, ``nohup ... &``, starts with SIGINT ignored, and Python then
installs no Ctrl-C handler of its own)."""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager


class Interrupted(Exception):
    """Raised inside the step loop when SIGINT or SIGTERM arrives."""


_INTERRUPT: list[str] = []  # the signal that asked the current run to stop, if any


def _request_interrupt(signum, frame) -> None:
    """SIGINT/SIGTERM during a run: remembered, acted on at the next logged sample (so the trace
    and every sink hold the same samples: nothing is cut half-way through a row)."""
    _INTERRUPT.append(signal.Signals(signum).name)


def _raise_keyboard_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt(signal.Signals(signum).name)


@contextmanager
def _handlers(handler: Callable) -> Iterator[None]:
    """``handler`` for SIGINT and SIGTERM inside the block, on the main thread only (Dask workers
    run tasks on other threads, where the worker's own handling stays); the previous ones after."""
    on_main_thread = threading.current_thread() is threading.main_thread()
    previous = {s: signal.signal(s, handler) for s in (signal.SIGTERM, signal.SIGINT)} if on_main_thread else {}
    try:
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)


@contextmanager
def interrupt_handlers() -> Iterator[None]:
    """SIGINT and SIGTERM request a clean stop of the run inside the block (:func:`check_interrupt`)."""
    _INTERRUPT.clear()
    with _handlers(_request_interrupt):
        yield


@contextmanager
def keyboard_interrupt_handlers() -> Iterator[None]:
    """SIGINT and SIGTERM raise KeyboardInterrupt inside the block (a sweep waiting on its cases)."""
    with _handlers(_raise_keyboard_interrupt):
        yield


def check_interrupt() -> None:
    """Raise :class:`Interrupted` if a run's stop was requested by a signal."""
    if _INTERRUPT:
        raise Interrupted(_INTERRUPT[0])
