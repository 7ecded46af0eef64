"""The layers go one way; a rule that breaks fails here, naming the file, the line and the import.

aircraft data -> runner (only its ``flight`` subpackage talks to JSBSim) -> analysis (pure numerics
on traces). Imports are read from the source with ``ast``: every import in a file, including those
inside functions, with relative imports resolved against the file's package. What each package
may import is the table of ``docs/architecture.md``, read from there: the doc and the check cannot
differ. The CLI is lazy: importing it loads no numerics, plotting or JSBSim (checked in a fresh
interpreter).
"""

from __future__ import annotations

import ast
import json
import os
import re
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIRS = {package: ROOT / folder for package, folder in
                tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
                ["tool"]["setuptools"]["package-dir"].items()}
HEAVY_MODULES = ("numpy", "matplotlib", "pandas", "jsbsim", "scipy", "pyarrow", "control")
ARCHITECTURE_DOC = ROOT / "docs" / "architecture.md"
TABLE_HEADER = "| package | what it holds | may import |"


@dataclass(frozen=True)
class Import:
    """One imported module name, where it is imported."""

    file: Path
    line: int
    module: str

    def __str__(self) -> str:
        return f"{self.file.relative_to(ROOT).as_posix()}:{self.line} imports {self.module}"


def module_name(path: Path) -> str:
    """The dotted name a source file installs as (``runner/flight/fdm.py`` -> ``sortie.runner.flight.fdm``)."""
    package, folder = max(((p, f) for p, f in PACKAGE_DIRS.items() if path.is_relative_to(f)),
                          key=lambda item: len(item[1].parts))
    parts = [*package.split("."), *path.relative_to(folder).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(source: str, name: str, is_package: bool, file: Path = ROOT) -> list[Import]:
    """Every module ``source`` (the module ``name``) imports, anywhere in its tree.

    ``from a import b`` counts as importing ``a`` and ``a.b`` (``b`` may be a submodule); a
    relative import is resolved against the module's package; ``importlib.import_module("x")``
    and ``__import__("x")`` with a literal name count too.
    """
    package = name if is_package else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [Import(file, node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            found.append(Import(file, node.lineno, module))
            found += [Import(file, node.lineno, f"{module}.{alias.name}") for alias in node.names if alias.name != "*"]
        elif (isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant)
              and isinstance(node.args[0].value, str)
              and (isinstance(node.func, ast.Name) and node.func.id == "__import__"
                   or isinstance(node.func, ast.Attribute) and node.func.attr == "import_module")):
            found.append(Import(file, node.lineno, node.args[0].value))
    return found


def imports_under(package: str) -> list[Import]:
    """The imports of every source file of ``package`` (a folder of pyproject's package-dir)."""
    folder = PACKAGE_DIRS[package]
    nested = [f for p, f in PACKAGE_DIRS.items() if p != package and f.is_relative_to(folder)]
    found = []
    for path in sorted(folder.rglob("*.py")):
        if any(path.is_relative_to(other) for other in nested):  # another package's folder
            continue
        found += imports_of(path.read_text(encoding="utf-8"), module_name(path), path.name == "__init__.py", path)
    return found


def within(module: str, *prefixes: str) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


def holds(rule: str, offending: list[Import]) -> None:
    """Fail naming every import that breaks ``rule``."""
    if offending:
        pytest.fail(f"{rule}:\n  " + "\n  ".join(sorted({str(i) for i in offending})), pytrace=False)


def architecture_table(text: str) -> dict[str, frozenset[str]]:
    """The table of ``docs/architecture.md``: each package (a folder ``runner/flight/`` or a file
    ``runner/run.py``, in backticks in the first column) -> the packages it may import (those in
    backticks in the third column)."""
    lines = text.splitlines()
    start = lines.index(TABLE_HEADER) + 2  # past the header and its rule
    table = {}
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        package, _, allowed = (cell.strip() for cell in line.strip().strip("|").split("|"))
        table[package.strip("`")] = frozenset(re.findall(r"`([^`]+)`", allowed))
    return table


def package_of(path: Path, table: dict) -> str | None:
    """The table's package a source file belongs to: the row naming the file, else its deepest folder."""
    relative = path.relative_to(ROOT).as_posix()
    rows = [p for p in table if relative == p or (p.endswith("/") and relative.startswith(p))]
    return max(rows, key=len) if rows else None


def source_of(module: str) -> Path | None:
    """The project file that defines ``module`` or, for a name inside a module, that module's file
    (None outside the project)."""
    parts = module.split(".")
    for package in sorted(PACKAGE_DIRS, key=len, reverse=True):
        if module != package and not module.startswith(package + "."):
            continue
        folder, rest = PACKAGE_DIRS[package], parts[len(package.split(".")):]
        for n in range(len(rest), -1, -1):
            base = folder.joinpath(*rest[:n])
            for candidate in (base / "__init__.py", base.with_suffix(".py") if n else None):
                if candidate is not None and candidate.is_file() and not any(
                        candidate.is_relative_to(f) for p, f in PACKAGE_DIRS.items()
                        if len(p) > len(package) and f.is_relative_to(folder)):
                    return candidate
    return None


def disallowed(imports: list[Import], table: dict) -> list[Import]:
    """The imports the table does not allow: into another package that the importer's row does not list.

    ``from a import b`` names ``a`` only as the way to ``a.b`` when ``b`` is a submodule: the package
    ``a`` itself is not counted then (its ``__init__`` runs whatever is imported below it).
    """
    via = {(i.file, i.line, i.module.rpartition(".")[0]) for i in imports if source_of(i.module) is not None
           and source_of(i.module) != source_of(i.module.rpartition(".")[0])}
    offending = []
    for i in imports:
        target = source_of(i.module)
        if target is None or (i.file, i.line, i.module) in via:
            continue
        source, imported = package_of(i.file, table), package_of(target, table)
        if imported != source and imported not in table.get(source, frozenset()):
            offending.append(i)
    return offending


def project_imports() -> list[Import]:
    return [i for package in PACKAGE_DIRS for i in imports_under(package)]


# ----------------------------------------------------------------------------------------------
# The scanner sees what it must see


def test_the_scanner_finds_imports_in_functions_relative_ones_and_dynamic_ones():
    source = '''
import os
from . import loop
from ..studies import sweep as s
from .. import viz

def later():
    import jsbsim
    from sortie.runner.viz.plots import plot_run
    importlib.import_module("matplotlib.pyplot")

class C:
    def m(self):
        from ...analysis import regression
'''
    found = {i.module for i in imports_of(source, "sortie.runner.flight.fdm", is_package=False)}
    assert found >= {"os", "sortie.runner.flight", "sortie.runner.flight.loop", "sortie.runner.studies",
                     "sortie.runner.studies.sweep", "sortie.runner", "sortie.runner.viz", "jsbsim",
                     "sortie.runner.viz.plots", "matplotlib.pyplot", "sortie.analysis", "sortie.analysis.regression"}
    in_package = {i.module for i in imports_of("from . import fdm\nfrom .loop import x\n", "sortie.runner.flight", True)}
    assert in_package >= {"sortie.runner.flight.fdm", "sortie.runner.flight.loop"}
    assert module_name(ROOT / "runner" / "flight" / "fdm.py") == "sortie.runner.flight.fdm"
    assert module_name(ROOT / "analysis" / "__init__.py") == "sortie.analysis"
    assert module_name(ROOT / "sortie" / "errors.py") == "sortie.errors"


def test_the_table_check_fails_on_an_import_the_table_does_not_allow():
    table = architecture_table(ARCHITECTURE_DOC.read_text(encoding="utf-8"))
    run_py, plotter = ROOT / "runner" / "run.py", ROOT / "runner" / "viz" / "plots.py"
    source = """
from sortie.runner.flight.plan import plan_flight
from sortie.runner.record import run_directory

def later():
    from sortie.runner.studies.field_performance import add_field_performance
    from .viz.plots import plot_trace_file
"""
    found = disallowed(imports_of(source, "sortie.runner.run", is_package=False, file=run_py), table)
    assert {(i.line, i.module) for i in found} == {
        (6, "sortie.runner.studies.field_performance"), (6, "sortie.runner.studies.field_performance.add_field_performance"),
        (7, "sortie.runner.viz.plots"), (7, "sortie.runner.viz.plots.plot_trace_file")}
    # a plotter that reaches the flight (and so jsbsim) for a constant
    found = disallowed(imports_of("from sortie.runner.flight.stores import FT\n", "sortie.runner.viz.store_plot",
                                  is_package=False, file=plotter), table)
    assert [i.module for i in found] == ["sortie.runner.flight.stores", "sortie.runner.flight.stores.FT"]
    # `from sortie import project` runs the API's __init__ only on the way to sortie.project; asking it
    # for a name of its own (`__version__`) is importing the API
    base = ROOT / "sortie" / "trace.py"
    assert not disallowed(imports_of("from sortie import project\n", "sortie.trace", False, base), table)
    assert disallowed(imports_of("from sortie import __version__\n", "sortie.trace", False, base), table)


def test_every_package_folder_has_sources():
    for package in ("sortie", "sortie.aircraft", "sortie.runner", "sortie.analysis"):
        assert imports_under(package), package


# ----------------------------------------------------------------------------------------------
# The rules


def test_the_architecture_table_covers_every_source_file_and_names_only_its_packages():
    table = architecture_table(ARCHITECTURE_DOC.read_text(encoding="utf-8"))
    unplaced = [path.relative_to(ROOT).as_posix() for folder in PACKAGE_DIRS.values()
                for path in folder.rglob("*.py") if package_of(path, table) is None]
    assert not unplaced, f"{ARCHITECTURE_DOC.name}: no row for {unplaced}"
    unknown = {name for may in table.values() for name in may} - set(table)
    assert not unknown, f"{ARCHITECTURE_DOC.name}: 'may import' names no row: {sorted(unknown)}"


def test_the_architecture_table_has_no_cycle():
    table = architecture_table(ARCHITECTURE_DOC.read_text(encoding="utf-8"))
    below = {package: set(may) - {package} for package, may in table.items()}
    placed: set[str] = set()  # from the bottom up: a package whose every import is placed
    while len(placed) < len(below):
        ready = {p for p in below if p not in placed and below[p] <= placed}
        assert ready, f"{ARCHITECTURE_DOC.name}: a cycle among {sorted(set(below) - placed)}"
        placed |= ready


def test_each_package_imports_only_what_the_architecture_table_allows():
    table = architecture_table(ARCHITECTURE_DOC.read_text(encoding="utf-8"))
    holds(f"an import {ARCHITECTURE_DOC.relative_to(ROOT)}'s table does not allow (package -> may import)",
          disallowed(project_imports(), table))


def test_analysis_imports_neither_the_runner_nor_jsbsim():
    offending = [i for i in imports_under("sortie.analysis") if within(i.module, "sortie.runner", "jsbsim")]
    holds("analysis must not import sortie.runner or jsbsim", offending)


def test_only_the_flight_subpackage_imports_jsbsim():
    flight = PACKAGE_DIRS["sortie.runner"] / "flight"
    offending = [i for package in PACKAGE_DIRS for i in imports_under(package)
                 if within(i.module, "jsbsim") and not i.file.is_relative_to(flight)]
    holds("only runner/flight/ may import jsbsim", offending)


def test_aircraft_imports_no_runner():
    offending = [i for i in imports_under("sortie.aircraft") if within(i.module, "sortie.runner")]
    holds("aircraft must not import sortie.runner", offending)


def test_the_flight_core_imports_no_study_and_no_plotter():
    flight = PACKAGE_DIRS["sortie.runner"] / "flight"
    offending = [i for i in imports_under("sortie.runner") if i.file.is_relative_to(flight)
                 and within(i.module, "sortie.runner.studies", "sortie.runner.viz")]
    holds("runner/flight/ must not import sortie.runner.studies or sortie.runner.viz", offending)


def import_chains(module: str, cwd: Path) -> tuple[list[str], dict[str, str]]:
    """In a fresh interpreter: the heavy modules ``import module`` loads, and the chain that loaded each."""
    code = (f"import sys, json; import {module}; "
            f"print(json.dumps(sorted(m for m in {HEAVY_MODULES!r} if m in sys.modules)))")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SORTIE_TEST_FDM_LOG")}
    done = subprocess.run([sys.executable, "-X", "importtime", "-c", code], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    loaded = json.loads(done.stdout.splitlines()[-1])
    # -X importtime prints each module when it is done, indented by depth: a module's importer is
    # the next line printed with less indentation
    rows = []
    for line in done.stderr.splitlines():
        if line.startswith("import time:") and "|" in line and "imported package" not in line:
            name = line.rsplit("|", 1)[1]
            rows.append((len(name) - len(name.lstrip()), name.strip()))
    chains = {}
    for heavy in loaded:
        at = next(i for i, (_, name) in enumerate(rows) if name == heavy)
        chain, depth = [heavy], rows[at][0]
        for d, name in rows[at + 1:]:
            if d < depth:
                chain.append(name)
                depth = d
        chains[heavy] = " <- ".join(chain)
    return loaded, chains


@pytest.mark.parametrize("module", ["sortie", "sortie.runner.cli"])
def test_importing_loads_no_numerics_plotting_or_jsbsim(module, tmp_path):
    loaded, chains = import_chains(module, tmp_path)
    if loaded:
        pytest.fail(f"import {module} loads {', '.join(loaded)}:\n  " + "\n  ".join(chains.values()), pytrace=False)
