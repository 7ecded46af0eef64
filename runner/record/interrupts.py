"""SIGINT and SIGTERM: during a run, noted by a handler and acted on at the next logged sample;
around a sweep and around every ``sortie`` command, raised as KeyboardInterrupt. Both installed
explicitly, whatever disposition the process inherited (a background job, ``nohup ... &``, starts
with SIGINT ignored, and Python then installs no Ctrl-C handler of its own). SIGHUP (a closed
terminal) is handled the same way, unless it was inherited ignored (``nohup``).

A signal noted during a run but not acted on (it came after the last sample: while the trace was
merged or ``run.json`` written) is delivered again once the run's handlers are gone, so the
command around the run stops as it would have (its own handler, or the inherited disposition)."""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager


class Interrupted(Exception):
    """Raised inside the step loop when SIGINT or SIGTERM arrives."""


_INTERRUPT: list[int] = []  # the signals that asked the current run to stop and were not acted on yet


def _request_interrupt(signum, frame) -> None:
    """SIGINT/SIGTERM during a run: remembered, acted on at the next logged sample (so the trace
    and every sink hold the same samples: nothing is cut half-way through a row)."""
    _INTERRUPT.append(signum)


def _raise_keyboard_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt(f"{signal.Signals(signum).name}; what was written so far is kept")


def _stop_signals() -> tuple[signal.Signals, ...]:
    """SIGINT and SIGTERM always; SIGHUP (the terminal closed, an ssh session dropped) unless it is
    ignored -- ``nohup`` ignores it on purpose, and that is kept."""
    hangup = getattr(signal, "SIGHUP", None)
    keep_hangup = hangup is not None and signal.getsignal(hangup) is not signal.SIG_IGN
    return (signal.SIGTERM, signal.SIGINT) + ((hangup,) if keep_hangup else ())


@contextmanager
def _handlers(handler: Callable) -> Iterator[None]:
    """``handler`` for the stop signals inside the block, on the main thread only (Dask workers
    run tasks on other threads, where the worker's own handling stays); the previous ones after."""
    on_main_thread = threading.current_thread() is threading.main_thread()
    previous = {s: signal.signal(s, handler) for s in _stop_signals()} if on_main_thread else {}
    try:
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)


@contextmanager
def interrupt_handlers() -> Iterator[None]:
    """SIGINT and SIGTERM request a clean stop of the run inside the block (:func:`check_interrupt`);
    one that came too late to stop it is delivered again after the block."""
    _INTERRUPT.clear()
    try:
        with _handlers(_request_interrupt):
            yield
    finally:
        late, _INTERRUPT[:] = _INTERRUPT[:1], []
    if late:
        signal.raise_signal(late[0])


@contextmanager
def keyboard_interrupt_handlers() -> Iterator[None]:
    """SIGINT and SIGTERM raise KeyboardInterrupt inside the block (a sweep waiting on its cases)."""
    with _handlers(_raise_keyboard_interrupt):
        yield


def check_interrupt() -> None:
    """Raise :class:`Interrupted` if a run's stop was requested by a signal (the request is then acted on)."""
    if _INTERRUPT:
        signum = _INTERRUPT[0]
        _INTERRUPT.clear()
        raise Interrupted(signal.Signals(signum).name)
