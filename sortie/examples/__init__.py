"""The examples shipped with sortie: ``scenarios/`` and ``sweeps/`` (data, found by name by :mod:`sortie.project`).

Installed, they are this package's data folders (``pyproject.toml`` maps the repository's
``scenarios/`` and ``sweeps/`` here, so a sweep's ``../scenarios/...`` path holds); in a source
tree or an editable install, the repository's own folders.
"""

from __future__ import annotations

from pathlib import Path

KINDS = ("scenarios", "sweeps")


def examples_dir(kind: str) -> Path:
    """The folder of the shipped examples of ``kind`` (``"scenarios"`` or ``"sweeps"``)."""
    if kind not in KINDS:
        raise ValueError(f"{kind!r} is not a kind of example (expected one of {', '.join(KINDS)})")
    installed = Path(__file__).resolve().parent / kind
    return installed if installed.is_dir() else Path(__file__).resolve().parents[2] / kind
