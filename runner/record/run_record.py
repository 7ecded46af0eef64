"""The record of one run, ``run.json``: what was flown, with what, and how it ended.

``run.json`` starts with ``format_version`` (:data:`RUN_RECORD_FORMAT`, raised when a field changes
meaning or type). Every field has one JSON type; ``null`` stands for "none" (a step input without
a duration, a run still going, an initial condition not given), never a second type.
:func:`read_run_record` gives it back as the :class:`RunRecord` that wrote it.
"""

from __future__ import annotations

import enum
import math
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from sortie.io import jsonable, read_json, write_json
from sortie.provenance import Provenance
from sortie.runner.record.run_lock import in_use
from sortie.schema import Reader

RUN_RECORD_FILE = "run.json"
RUN_RECORD_FORMAT = 1  # the format_version this sortie writes and reads


class RunStatus(enum.StrEnum):
    """How a run stands; members are strings, so ``"completed"`` and ``COMPLETED`` compare equal."""

    RUNNING = "running"
    COMPLETED = "completed"
    STOPPED = "stopped"
    INTERRUPTED = "interrupted"
    FAILED = "failed"
    KILLED = "killed"  # only as read: run.json said "running" and no process owns the run any more


@dataclass(frozen=True)
class EventRecord:
    """Something that happened during a run, at a simulation time [s]."""

    name: str
    time_s: float
    detail: str = ""


@dataclass
class RunRecord:
    """What produced a run and how it ended; updated while the run goes on.

    ``status`` is one of :class:`RunStatus`; ``stop_reason`` says why the run ended in words
    ("end time", "ground contact", "interrupted (SIGINT) at t=12.3 s", "error: ...").
    ``end_time_s`` is simulation time [s], ``wall_time_s`` elapsed wall-clock time [s].
    """

    scenario_name: str
    scenario_path: str | None
    scenario: dict
    scenario_text: str  # the scenario file's text, whole: what mode analysis re-reads
    aircraft: str
    aircraft_file: str
    provenance: Provenance  # scenario and model hashes, versions, start time (UTC)
    status: str = "running"
    stop_reason: str = ""
    end_time_s: float | None = None
    wall_time_s: float | None = None
    trim: dict | None = None
    events: list[EventRecord] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    # take-off or landing figures: a FieldPerformanceReport or FieldPerformanceFailure
    # (runner/studies/field_performance.py), stored as its to_dict() and read back typed
    field_performance: Any = None
    stores: list[dict] = field(default_factory=list)  # per store: release, impact, vacuum prediction (runner/stores.py)

    def __post_init__(self) -> None:
        _check_status(self.status)

    def to_dict(self) -> dict:
        """The record as JSON-ready data, exactly as :meth:`write` stores it.

        Non-finite numbers (NaN, ±inf) become ``None``; NumPy scalars become Python numbers.

        Raises
        ------
        ValueError
            ``status`` is not one of :class:`RunStatus`.
        TypeError
            A value cannot be stored in JSON; the message names where it is.
        """
        _check_status(self.status)
        typed = {"provenance": self.provenance.to_dict(), "field_performance": self.field_performance}
        return jsonable({"format_version": RUN_RECORD_FORMAT} | asdict(self) | typed, "run record")

    @classmethod
    def from_dict(cls, data: Any, source: str = RUN_RECORD_FILE) -> RunRecord:
        """The record :meth:`to_dict` gave ``data`` (``run.json``'s content), with its typed parts.

        Numbers stored as ``null`` come back as None where a field may be None, else as NaN (an
        event's time). A record without ``format_version`` (before versions) is read as format 1.

        Raises
        ------
        ValueError
            ``data`` is not a run record (a key missing or unknown, a value of the wrong type) or
            is of a newer format than this sortie reads; the message names ``source`` and the key.
        """
        reader = Reader(source, ValueError)
        reader.mapping(data, "", "a run record (a JSON object)")
        version = data.get("format_version", RUN_RECORD_FORMAT)
        if not isinstance(version, int) or isinstance(version, bool) or version > RUN_RECORD_FORMAT:
            raise reader.bad_value("format_version", version, "is not a run record format this sortie reads",
                                   f"an integer up to {RUN_RECORD_FORMAT} (a newer sortie wrote it?)")
        keys = {f.name: f.default is MISSING and f.default_factory is MISSING for f in fields(cls)}
        reader.table(data, "", {"format_version": False, **keys}, "a run record")

        def nullable(key: str, read) -> Any:
            return None if data.get(key) is None else read(key)

        def text(key: str) -> str:
            return reader.string(data, key, "", "", non_empty=False)

        def field_performance(key: str):
            # imported here: its types load pandas, which a record without field figures does not need
            from sortie.analysis.field_performance_report import read_field_performance

            return read_field_performance(data[key], reader, key)

        return cls(
            scenario_name=text("scenario_name"),
            scenario_path=nullable("scenario_path", text),
            scenario=reader.mapping(data["scenario"], "scenario"),
            scenario_text=text("scenario_text"),
            aircraft=text("aircraft"),
            aircraft_file=text("aircraft_file"),
            provenance=Provenance.from_dict(data["provenance"], source, ValueError),
            status=reader.choice(data, "status", "", [str(s) for s in RunStatus], str(RunStatus.RUNNING)),
            stop_reason=text("stop_reason"),
            end_time_s=nullable("end_time_s", lambda key: reader.number(data, key, "")),
            wall_time_s=nullable("wall_time_s", lambda key: reader.number(data, key, "")),
            trim=nullable("trim", lambda key: reader.mapping(data[key], key)),
            events=[_event(item, reader, f"events[{i}]") for i, item in enumerate(reader.array(data, "events", ""))],
            notes=list(reader.strings(data, "notes", "", "a note")),
            field_performance=nullable("field_performance", field_performance),
            stores=[reader.mapping(item, f"stores[{i}]", "a store's record")
                    for i, item in enumerate(reader.array(data, "stores", ""))],
        )

    def write(self, run_dir: Path) -> Path:
        """Write ``run_dir/run.json`` atomically (temporary file, rename: whole after a kill; not
        fsynced, as nothing of a run is: docs/architecture.md, "Durability").

        Parameters
        ----------
        run_dir
            The run's folder; created if missing.

        Returns
        -------
        Path
            The path of ``run.json``.
        """
        run_dir = Path(run_dir)
        run_dir.mkdir(parents=True, exist_ok=True)
        return write_json(run_dir / RUN_RECORD_FILE, self.to_dict(), durable=False)


def read_run_record(run_dir: Path) -> RunRecord:
    """Read ``run_dir/run.json`` (:meth:`RunRecord.from_dict`).

    A record still ``running`` whose process is gone (no live owner of ``run.lock``) is returned
    as ``killed``, with a stop reason saying so.

    Raises
    ------
    FileNotFoundError
        ``run_dir`` has no ``run.json``.
    ValueError
        ``run.json`` is not valid JSON (the message names the file, line and column), is not a run
        record (the message names the key) or was written in a newer format than this sortie reads.
    """
    path = Path(run_dir) / RUN_RECORD_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{Path(run_dir)}: no {RUN_RECORD_FILE}")
    record = RunRecord.from_dict(read_json(path, ValueError, "a run.json written by sortie"), str(path))
    if record.status == RunStatus.RUNNING and not in_use(Path(run_dir)):
        record.status = str(RunStatus.KILLED)
        record.stop_reason = ("killed: its process ended without closing the run (SIGKILL, a crash or power "
                              "loss); the trace holds the chunks written before")
    return record


def _event(data: Any, reader: Reader, where: str) -> EventRecord:
    reader.table(data, where, {"name": True, "time_s": True, "detail": False}, "an event")
    time_s = math.nan if data["time_s"] is None else reader.number(data, "time_s", where)
    return EventRecord(reader.string(data, "name", where, non_empty=False), time_s,
                       reader.string(data, "detail", where, "", non_empty=False))


def _check_status(status: str) -> None:
    try:
        RunStatus(status)
    except ValueError:
        choices = ", ".join(repr(str(s)) for s in RunStatus)
        raise ValueError(f"run status {status!r} is not one of {choices}") from None
