"""Where a project's files are, and scenarios and sweeps found by name.

A project is a folder holding ``scenarios/``, ``sweeps/`` and ``references/``: the working
directory, or the folder named by the environment variable ``SORTIE_PROJECT``. Commands that take
``--scenarios`` or ``--references`` look there only. A name that is not a file is looked up in the
project's folder first, then among the examples shipped with sortie (:func:`example_files`).

A project may hold a settings file, ``sortie.toml``, with the defaults of its commands
(:func:`project_settings`); a command-line option overrides them::

    [run]
    plot = false     # sortie run: no plot.png unless --plot (default true)

    [sweep]
    plot = false     # sortie sweep: no summary plot unless --plot (default true)
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass
from pathlib import Path

from sortie.errors import ScenarioError, SweepError
from sortie.examples import examples_dir
from sortie.schema import Boolean, Key, Table

PROJECT_ENV = "SORTIE_PROJECT"
SCENARIOS = "scenarios"
SWEEPS = "sweeps"
REFERENCES = "references"
SETTINGS_FILE = "sortie.toml"
_TABLES = {SCENARIOS: "scenario", SWEEPS: "sweep"}  # the table whose `name` names a file of that kind


def _settings_table(command: str, what: str) -> Table:
    return Table(f"[{command}]", {"plot": Key(Boolean(), default=True, doc=f"sortie {command} draws {what}")})


# The declared keys of sortie.toml (sortie.schema's vocabulary): read by them, and `sortie schema project`.
PROJECT_FILE = Table("the project settings file", {
    "run": Key(_settings_table("run", "plot.png")), "sweep": Key(_settings_table("sweep", "its summary plot")),
})


def project_dir() -> Path:
    """The project folder: ``$SORTIE_PROJECT`` when set, else the working directory."""
    return Path(os.environ.get(PROJECT_ENV) or ".")


@dataclass(frozen=True)
class ProjectSettings:
    """A project's command defaults (``sortie.toml``)."""

    run_plot: bool = True  # sortie run draws plot.png
    sweep_plot: bool = True  # sortie sweep draws its summary plot

    def to_dict(self) -> dict[str, dict[str, bool]]:
        return {"run": {"plot": self.run_plot}, "sweep": {"plot": self.sweep_plot}}


def project_settings() -> ProjectSettings:
    """The project's ``sortie.toml`` (all defaults when there is none).

    Raises
    ------
    ScenarioError
        The file is not TOML, has an unknown table or key, or a value of the wrong type.
    """
    from sortie.schema import Reader, read_toml

    path = project_dir() / SETTINGS_FILE
    if not path.is_file():
        return ProjectSettings()
    _, data = read_toml(path, ScenarioError, "project settings file")
    reader = Reader(str(path), ScenarioError)
    reader.table(data, "", PROJECT_FILE, "the project settings file")
    plots = {}
    for command in ("run", "sweep"):
        spec = PROJECT_FILE.keys[command].kind
        table = reader.table(data.get(command, {}), command, spec, spec.label)
        plots[command] = reader.read(table, "plot", command, spec)
    return ProjectSettings(run_plot=plots["run"], sweep_plot=plots["sweep"])


def references_dir() -> Path:
    """The project's reference store, ``<project>/references``."""
    return project_dir() / REFERENCES


def scenarios_dir() -> Path:
    """The project's scenario folder, ``<project>/scenarios``."""
    return project_dir() / SCENARIOS


def named_files(folder: Path | str, kind: str = SCENARIOS) -> dict[str, Path]:
    """Name -> file, from the ``[scenario]`` (or ``[sweep]``) ``name`` of every ``*.toml`` in ``folder``.

    Files that are not TOML or have no name are skipped (``sortie validate`` reports them).
    """
    found: dict[str, Path] = {}
    for path in sorted(Path(folder).glob("*.toml")):
        try:
            name = tomllib.loads(path.read_text(encoding="utf-8"))[_TABLES[kind]]["name"]
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, KeyError, TypeError):
            continue
        if isinstance(name, str):
            found.setdefault(name, path)
    return found


def example_files(kind: str = SCENARIOS) -> dict[str, Path]:
    """The shipped examples of ``kind``, by name."""
    return named_files(examples_dir(kind), kind)


def find_file(item: str | Path, kind: str = SCENARIOS, folder: Path | str | None = None) -> Path | None:
    """The file ``item`` names: itself when it is a file or ends in ``.toml`` / ``.xml``, else the
    file of that name in ``folder`` (default the project's ``scenarios/`` or ``sweeps/``), else the
    shipped example of that name; ``None`` when there is none."""
    path = Path(item)
    if path.suffix in (".toml", ".xml") or path.is_file():
        return path
    folder = Path(folder) if folder is not None else project_dir() / kind
    return named_files(folder, kind).get(str(item)) or example_files(kind).get(str(item))


def resolve_file(item: str | Path, kind: str = SCENARIOS, folder: Path | str | None = None) -> Path:
    """:func:`find_file`, raising ScenarioError (SweepError for sweeps) naming where it looked."""
    path = find_file(item, kind, folder)
    if path is None:
        error = SweepError if kind == SWEEPS else ScenarioError
        where = Path(folder) if folder is not None else project_dir() / kind
        raise error(f"{item}: neither a file nor the name of a {_TABLES[kind]} in {where} or the shipped examples "
                    f"(`sortie examples` lists them)")
    return path
