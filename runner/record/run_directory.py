"""A run directory kept whole on any exit: trace writer, run record, live sink, signal handlers.

A run directory and everything a run removes or writes in it are real folders and files, never
symbolic links: a link there (``runs/NAME -> /elsewhere``, ``runs/NAME/stores -> ~``) is refused
before anything is removed or written, as it would send the run's deletions and files elsewhere.
"""

from __future__ import annotations

import math
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from sortie.errors import OutputError
from sortie.io import is_disk_full, make_dir, refuse_link, to_json
from sortie.provenance import Provenance, file_hash, scenario_text_hash
from sortie.runner.record.interrupts import Interrupted, interrupt_handlers
from sortie.runner.record.run_lock import LOCK_FILE
from sortie.runner.record.run_record import EventRecord, RunRecord
from sortie.trace import TIME_COLUMN

if TYPE_CHECKING:  # the trace writer (pyarrow) is loaded when a run starts: `sortie validate` never needs it
    from sortie.runner.record.trace_writer import TraceWriter


def new_run_record(name: str, source_path: Path | None, source_text: str, source: dict,
                   aircraft: str, aircraft_file: Path) -> RunRecord:
    """The record of a run about to start: what is flown, on what (the aircraft's name and JSBSim
    file), by which versions."""
    return RunRecord(
        scenario_name=name,
        scenario_path=str(source_path) if source_path else None,
        scenario=source,
        scenario_text=source_text,
        aircraft=aircraft,
        aircraft_file=str(aircraft_file),
        provenance=Provenance.capture(scenario_text_hash(source_text), file_hash(aircraft_file)),
    )


# What a run leaves in its directory; a rerun removes all of it first.
RUN_FILES = ("trace.parquet", "run.json", "plot.png", "stores.png", "modes.json")
BASELINE_RUN_NAME = "baseline"  # the companion run's folder inside the run directory
STORES_DIR = "stores"  # stores/<name>/trace.parquet, stores/<name>/model/
RUN_FOLDERS = ("trace.parts", BASELINE_RUN_NAME, STORES_DIR)


def make_run_dir(run_dir: Path) -> Path:
    """Make the run directory ``run_dir`` unless it exists; refuse it when it, or a path a run
    removes or writes in it, is a symbolic link.

    Raises
    ------
    OutputError
        A link is in the way (the message names it and its target), or the folder cannot be made.
    """
    refuse_link(run_dir)
    make_dir(run_dir, "run directory")
    check_run_paths(run_dir)
    return run_dir


def check_run_paths(run_dir: Path) -> None:
    """Raise OutputError when a path a run removes or writes in ``run_dir`` is a link, or a folder
    where a run keeps a file (a file where it keeps a folder)."""
    for name in (*RUN_FILES, *RUN_FOLDERS, LOCK_FILE):
        path = run_dir / name
        refuse_link(path)
        if path.exists() and path.is_dir() != (name in RUN_FOLDERS):
            kind, expected = ("a folder", "a file") if path.is_dir() else ("a file", "a folder")
            raise OutputError(f"{path}: is {kind}, not what a run leaves there; expected {expected} of a "
                              f"previous run, or none: remove it or give another --out")


def clear_run_directory(run_dir: Path) -> None:
    """Remove every output of a previous run from ``run_dir`` (and nothing else; never through a link)."""
    check_run_paths(run_dir)
    for name in RUN_FILES:
        (run_dir / name).unlink(missing_ok=True)
    for name in RUN_FOLDERS:
        shutil.rmtree(run_dir / name, ignore_errors=True)


def trace_metadata(record: RunRecord) -> dict[str, str]:
    """What a run's trace file says made it: the provenance, the scenario's name, the aircraft and the
    planet flown on (the scenario's ``planet`` as JSON: its axes, GM, J2, rotation rate, gravity, source)."""
    planet = record.scenario.get("planet")
    return {**record.provenance.to_metadata(), "scenario": record.scenario_name, "aircraft": record.aircraft,
            "aircraft_file": record.aircraft_file, **({"planet": to_json(planet).strip()} if planet else {})}


def record_run(
    run_dir: Path,
    record: RunRecord,
    signals: tuple[str, ...],
    fly: Callable[[TraceWriter, Path], None],
    sim_time_s: Callable[[], float],
    sink=None,
) -> RunRecord:
    """Run ``fly`` with the run directory's trace writer and record, keeping all on any exit; return the record.

    ``fly`` logs into the writer and sets the record's status and stop reason; an exception,
    Ctrl-C or SIGTERM inside it ends the run as "failed" or "interrupted" with the trace so far.
    With a ``sink`` every logged row and event also goes there, and the sink is closed (its
    recording complete) on any exit. From the clearing of the folder to the last ``run.json`` a
    signal never cuts a write: one that comes after the last sample is delivered again on return.

    Raises
    ------
    OutputError
        The disk filled up (the record says so when it could still be written): the message names
        the file that did not fit; every file written before is whole, the trace's chunks included.
    """
    from sortie.runner.record.trace_writer import TraceWriter

    make_dir(run_dir, "run directory")
    disk_full: OSError | None = None
    with interrupt_handlers():
        clear_run_directory(run_dir)
        record.write(run_dir)
        started = time.perf_counter()
        tee = None
        try:
            if sink is not None:
                sink.start(tuple(signals))
            with TraceWriter(run_dir, (TIME_COLUMN,) + tuple(signals), metadata=trace_metadata(record)) as writer:
                if sink is not None:
                    tee = _SinkTee(writer, sink, record.events)
                fly(writer if tee is None else tee, run_dir)
        except (Interrupted, KeyboardInterrupt):
            record.status, record.stop_reason = "interrupted", f"interrupted at t = {sim_time_s():.3f} s"
        except Exception as exc:  # the run failed: keep what it had and say why
            record.status, record.stop_reason = "failed", f"error: {type(exc).__name__}: {exc}"
            disk_full = exc if is_disk_full(exc) else None
        finally:
            record.end_time_s = sim_time_s()
            record.wall_time_s = time.perf_counter() - started
            try:
                record.write(run_dir)
            except OSError as exc:
                if not is_disk_full(exc):
                    raise
                disk_full = disk_full or exc
            finally:
                if sink is not None:
                    _close_sink(sink, tee, record)
    if disk_full is not None:
        raise disk_full
    return record


class _SinkTee:
    """The trace writer as ``_fly`` sees it when a sink listens: rows go to both, events follow.

    The hot path is two list-like appends and a comparison; the sink is asked to send, and run
    events are forwarded, once per ``sink.batch_s`` of simulated time.
    """

    __slots__ = ("writer_append", "rows_append", "sink", "events", "forwarded", "inputs_seen", "next_check",
                 "batch_s")

    def __init__(self, writer: TraceWriter, sink, events: list[EventRecord]) -> None:
        self.writer_append, self.sink, self.events = writer.append, sink, events
        self.rows_append = sink.append_unchecked
        self.batch_s = sink.batch_s
        self.forwarded = 0
        self.inputs_seen: dict[str, set[str]] = {}
        self.next_check = -math.inf

    def append(self, row) -> None:
        self.writer_append(row)
        self.rows_append(row)
        if row[0] >= self.next_check:
            self.next_check = row[0] + self.batch_s
            if len(self.events) > self.forwarded:
                self.forward_events()
            self.sink.maybe_send(row[0])

    def forward_events(self) -> None:
        for event in self.events[self.forwarded:]:
            self.sink.event(event.name, event.time_s, event.detail)
        self.forwarded = len(self.events)

    def watch_input(self, active, t: float) -> None:
        """Markers for an input's start and end (inputs are not run events)."""
        seen = self.inputs_seen.setdefault(active.signal.name, set())
        if active.start_s is not None and t >= active.start_s and "start" not in seen:
            seen.add("start")
            self.sink.event(f"input start: {active.signal.name}", active.start_s, active.signal.shape)
        if active.done and "end" not in seen:
            seen.add("end")
            self.sink.event(f"input end: {active.signal.name}", t, "")


def _close_sink(sink, tee: _SinkTee | None, record: RunRecord) -> None:
    """Forward the last events and the stop reason, then close the sink (a Ctrl-C here is let pass)."""
    try:
        if tee is not None:
            tee.forward_events()
        if record.end_time_s is not None:
            sink.event(f"end: {record.status}", record.end_time_s, record.stop_reason)
    finally:
        sink.close()
