"""The record of one run, ``run.json``: what was flown, with what, and how it ended."""

from __future__ import annotations

import enum
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from sortie.runner.record.trace_writer import atomic_write

RUN_RECORD_FILE = "run.json"


class RunStatus(enum.StrEnum):
    """How a run stands; members are strings, so ``"completed"`` and ``COMPLETED`` compare equal."""

    RUNNING = "running"
    COMPLETED = "completed"
    STOPPED = "stopped"
    INTERRUPTED = "interrupted"
    FAILED = "failed"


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
    scenario_hash: str
    scenario: dict
    aircraft: str
    aircraft_file: str
    aircraft_hash: str
    jsbsim_version: str
    sortie_version: str
    started_utc: str
    status: str = "running"
    stop_reason: str = ""
    end_time_s: float | None = None
    wall_time_s: float | None = None
    trim: dict | None = None
    events: list[EventRecord] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    field_performance: dict | None = None  # take-off or landing figures (runner/field_performance.py)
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
        return _json_ready(asdict(self), "run record")

    def write(self, run_dir: Path) -> Path:
        """Write ``run_dir/run.json`` atomically (temporary file, fsync, rename).

        Parameters
        ----------
        run_dir
            The run's folder; created if missing.

        Returns
        -------
        Path
            The path of ``run.json``.
        """
        text = json.dumps(self.to_dict(), indent=2, sort_keys=False, allow_nan=False) + "\n"
        run_dir = Path(run_dir)
        run_dir.mkdir(parents=True, exist_ok=True)
        path = run_dir / RUN_RECORD_FILE
        with atomic_write(path) as file:
            file.write(text.encode("utf-8"))
        return path


def read_run_record(run_dir: Path) -> dict:
    """Read ``run_dir/run.json`` as a dict.

    Raises
    ------
    FileNotFoundError
        ``run_dir`` has no ``run.json``.
    ValueError
        ``run.json`` is not valid JSON (the message names the file, line and column).
    """
    path = Path(run_dir) / RUN_RECORD_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{Path(run_dir)}: no {RUN_RECORD_FILE}")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not valid JSON: {error}") from error


def _check_status(status: str) -> None:
    try:
        RunStatus(status)
    except ValueError:
        choices = ", ".join(repr(str(s)) for s in RunStatus)
        raise ValueError(f"run status {status!r} is not one of {choices}") from None


def _json_ready(value, where: str):
    """``value`` with NaN/inf as None, NumPy scalars and arrays as Python values, tuples as lists."""
    if isinstance(value, np.generic | np.ndarray):
        value = value.tolist()
    if value is None or isinstance(value, bool | int):
        return value
    if isinstance(value, str):
        return str(value)  # a plain str, also for a RunStatus
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        ready = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise TypeError(f"{where}: key {key!r} is a {type(key).__name__}; JSON keys are strings")
            ready[key] = _json_ready(item, f"{where}.{key}")
        return ready
    if isinstance(value, list | tuple):
        return [_json_ready(item, f"{where}[{i}]") for i, item in enumerate(value)]
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{where}: a {type(value).__name__} ({value!r}) cannot be stored in JSON")
