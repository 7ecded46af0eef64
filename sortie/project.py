"""Where a project's files are, and scenarios and sweeps found by name.

A project is a folder holding ``scenarios/``, ``sweeps/`` and ``references/``: the working
directory, or the folder named by the environment variable ``SORTIE_PROJECT`` (which must then be
an existing folder: a missing folder or a file is refused, never created). Commands that take
``--scenarios`` or ``--references`` look there only.

A name that is not a file is the **file name** of a project scenario or sweep: ``NAME`` is
``<project>/scenarios/NAME.toml`` (``sweeps/NAME.toml``) whenever that path exists -- even when it
is broken, a folder or a dangling link, which then fails loudly as it is read -- and only when it
does not exist, the shipped example of that name (:func:`example_files`). The ``[scenario]`` (or
``[sweep]``) ``name`` inside the file names its run directory and its reference, not the file: a
name that only a project file's ``name`` key gives (``scenarios/mine.toml`` saying
``name = "NAME"``) is refused, naming that file, rather than flying the example of that name.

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

from sortie.errors import ScenarioError, SettingError, SweepError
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
    """The project folder: ``$SORTIE_PROJECT`` when set (and not empty), else the working directory.

    Raises
    ------
    SettingError
        ``$SORTIE_PROJECT`` names no existing folder (a missing path, a file, a NUL in it).
    """
    text = os.environ.get(PROJECT_ENV)
    if not text:
        return Path(".")
    path = Path(text)
    try:
        problem = None if path.is_dir() else "is a file, not a folder" if path.exists() else "does not exist"
    except (OSError, ValueError) as exc:  # a NUL, a name too long, a permission denied on the way
        problem = f"cannot be read ({getattr(exc, 'strerror', None) or exc})"
    if problem:
        if text.startswith("~") and not path.exists():
            problem += " (a quoted ~ is not expanded: give the full path)"
        raise SettingError(f"environment variable {PROJECT_ENV}: value {text!r} {problem}; expected an existing "
                           f"project folder (holding scenarios/, sweeps/, references/), or unset it to use the "
                           f"working directory")
    return path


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
    """The shipped examples of ``kind``, by file name (each file's ``name`` is its file name)."""
    return {path.stem: path for path in sorted(examples_dir(kind).glob("*.toml"))}


def find_file(item: str | Path, kind: str = SCENARIOS, folder: Path | str | None = None) -> Path | None:
    """The file ``item`` names: itself when it is a file or ends in ``.toml`` / ``.xml``, else
    ``folder/<item>.toml`` (default the project's ``scenarios/`` or ``sweeps/``) whenever that path
    exists, even broken (reading it then fails loudly), else the shipped example of that file name;
    ``None`` when there is none.

    Raises
    ------
    ScenarioError, SweepError
        ``folder`` is there but is not a folder, or ``item`` is not a file name there but some
        project file's ``name`` key says ``item`` (a project scenario is found by its file name).
    """
    path = Path(item)
    if path.suffix in (".toml", ".xml") or _is_file(path):
        return path
    error = SweepError if kind == SWEEPS else ScenarioError
    folder = Path(folder) if folder is not None else project_dir() / kind
    if os.path.lexists(folder) and not folder.is_dir():
        raise error(f"{folder}: not a folder; expected the project's folder of {_TABLES[kind]} files "
                    f"(looking up {str(item)!r})")
    own = folder / f"{item}.toml"
    if "/" not in str(item) and str(item) not in ("", ".", "..") and os.path.lexists(own):
        return own  # the project's own file wins, broken or not: its reader says what is wrong
    declared = named_files(folder, kind).get(str(item))
    if declared is not None:
        raise error(f"{item}: no {own}, but {declared} has {_TABLES[kind]}.name = {str(item)!r}; expected a "
                    f"{_TABLES[kind]} name to be its file's name: rename the file to {item}.toml or give its path")
    return example_files(kind).get(str(item))


def _is_file(path: Path) -> bool:
    """``path.is_file()``, false for a name no file can have (a component over 255 bytes)."""
    try:
        return path.is_file()
    except OSError:
        return False


def resolve_file(item: str | Path, kind: str = SCENARIOS, folder: Path | str | None = None) -> Path:
    """:func:`find_file`, raising ScenarioError (SweepError for sweeps) naming where it looked."""
    path = find_file(item, kind, folder)
    if path is None:
        error = SweepError if kind == SWEEPS else ScenarioError
        where = Path(folder) if folder is not None else project_dir() / kind
        raise error(f"{item}: neither a file nor the name of a {_TABLES[kind]} in {where} or the shipped examples "
                    f"(`sortie examples` lists them)")
    return path
