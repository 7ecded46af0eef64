"""One provenance record: what made a result (scenario and model hashes, versions, UTC time).

Run records, reference histories, linearizations and sweeps all carry it under ``provenance``.
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from sortie.errors import SortieError
from sortie.schema import Reader, without_schema_directive


@dataclass(frozen=True)
class Provenance:
    """What produced a result.

    ``scenario_hash`` and ``model_hash`` are SHA-256 hex digests of the scenario file's text and of
    the aircraft's main XML file (``None`` where there is none, e.g. a history imported from CSV);
    ``jsbsim_version`` is ``None`` where JSBSim took no part.
    """

    scenario_hash: str | None
    model_hash: str | None
    jsbsim_version: str | None
    sortie_version: str
    created_utc: str  # ISO 8601, seconds

    @classmethod
    def capture(cls, scenario_hash: str | None = None, model_hash: str | None = None,
                with_jsbsim: bool = True) -> Provenance:
        """The provenance of a result made now, by the installed sortie (and JSBSim)."""
        return cls(scenario_hash=scenario_hash, model_hash=model_hash,
                   jsbsim_version=_distribution_version("jsbsim") if with_jsbsim else None,
                   sortie_version=sortie_version(),
                   created_utc=datetime.now(timezone.utc).isoformat(timespec="seconds"))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def to_metadata(self) -> dict[str, str]:
        """The fields as key-value strings for a file's own metadata (a Parquet schema's); absent ones left out."""
        return {name: value for name, value in asdict(self).items() if value is not None}

    @classmethod
    def from_dict(cls, data: Any, source: str, error: type[SortieError]) -> Provenance:
        """Read a stored provenance record; ``error`` is raised naming ``source`` when it is malformed."""
        reader = Reader(source, error)
        reader.table(data, "provenance", dict.fromkeys(cls.__dataclass_fields__, True), "a provenance record")
        for name, value in data.items():
            if value is not None or name in ("sortie_version", "created_utc"):
                reader.string(data, name, "provenance", non_empty=False)
        return cls(**data)


def file_hash(path: Path | str) -> str:
    """SHA-256 hex digest of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def text_hash(text: str) -> str:
    """SHA-256 hex digest of a text's UTF-8 bytes."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def scenario_text_hash(text: str) -> str:
    """The hash of a scenario file's text, without its editor ``#:schema`` line (not what is flown)."""
    return text_hash(without_schema_directive(text))


@functools.cache
def sortie_version() -> str:
    """The installed sortie's version (``sortie.__version__``); ``0+unknown`` in a source tree never installed."""
    return _distribution_version("sortie-flight") or "0+unknown"


def _distribution_version(name: str) -> str | None:
    # imported when a provenance is captured: importlib.metadata costs about 80 ms to load
    # (email parsing and all), which `sortie validate` and `--help` never need
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return None
