"""The record of one run, ``run.json``: what was flown, with what, and how it ended.

``run.json`` starts with ``format_version`` (:data:`RUN_RECORD_FORMAT`, raised when a field changes
meaning or type). Every field has one JSON type; ``null`` stands for "none" (a step input without
a duration, a run still going, an initial condition not given), never a second type.
"""

from __future__ import annotations

import enum
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from sortie.io import jsonable, write_json
from sortie.provenance import Provenance
from sortie.runner.record.run_lock import in_use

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
    # (runner/studies/field_performance.py), stored as its to_dict()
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


def read_run_record(run_dir: Path) -> dict:
    """Read ``run_dir/run.json`` as a dict.

    A record still ``running`` whose process is gone (no live owner of ``run.lock``) is returned
    as ``killed``, with a stop reason saying so.

    Raises
    ------
    FileNotFoundError
        ``run_dir`` has no ``run.json``.
    ValueError
        ``run.json`` is not valid JSON (the message names the file, line and column), or was written
        in a newer format than this sortie reads.
    """
    path = Path(run_dir) / RUN_RECORD_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{Path(run_dir)}: no {RUN_RECORD_FILE}")
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as error:
        raise ValueError(f"{path}: not valid JSON: {error}") from None
    if not isinstance(record, dict):
        raise ValueError(f"{path}: value {type(record).__name__} is not a run record; expected a JSON object")
    version = record.get("format_version", 0)  # 0: before versions
    if not isinstance(version, int) or isinstance(version, bool) or version > RUN_RECORD_FORMAT:
        raise ValueError(f"{path}: format_version: value {version!r} is not a run record format this sortie reads "
                         f"(expected an integer up to {RUN_RECORD_FORMAT}; a newer sortie wrote it?)")
    if record.get("status") == RunStatus.RUNNING and not in_use(Path(run_dir)):
        record["status"] = str(RunStatus.KILLED)
        record["stop_reason"] = ("killed: its process ended without closing the run (SIGKILL, a crash or power "
                                 "loss); the trace holds the chunks written before")
    return record


def _check_status(status: str) -> None:
    try:
        RunStatus(status)
    except ValueError:
        choices = ", ".join(repr(str(s)) for s in RunStatus)
        raise ValueError(f"run status {status!r} is not one of {choices}") from None
