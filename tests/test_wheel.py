"""The non-editable install works: the wheel holds every module and the aircraft data, and flies.

The wheel is built from a copy of the source tree (so no ``build/`` is left in the checkout) and
installed with ``pip install --target`` into a folder that is the only place ``sortie`` can come
from: the commands run from an empty folder with ``PYTHONPATH`` set to it, and the test asserts
that the modules were loaded from there, not from the editable install.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
NOT_SOURCES = shutil.ignore_patterns(".git", ".venv", "build", "dist", "runs", "*.egg-info", "__pycache__",
                                     ".pytest_cache", ".hypothesis", ".ruff_cache", "*.rrd")

pytestmark = [pytest.mark.slow, pytest.mark.jsbsim]  # builds and installs a wheel (about 10 s), then flies


def run(*args: str | Path, cwd: Path, env: dict | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    done = subprocess.run([str(a) for a in args], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{' '.join(map(str, args))} -> {done.returncode}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, Path]:
    """(the wheel, the folder it is installed in)."""
    work = tmp_path_factory.mktemp("wheel")
    source = work / "source"
    shutil.copytree(ROOT, source, ignore=NOT_SOURCES)
    run(sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "--wheel-dir", work / "dist", source, cwd=work)
    (wheel,) = (work / "dist").glob("sortie_flight-*.whl")  # the distribution sortie-flight
    target = work / "site"
    run(sys.executable, "-m", "pip", "install", "--no-deps", "--quiet", "--target", target, wheel, cwd=work)
    return wheel, target


def only_from(target: Path) -> dict[str, str]:
    """The environment of a Python that finds sortie in ``target`` only (the rest from this venv)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SORTIE_TEST_FDM_LOG")}
    return {**env, "PYTHONPATH": str(target), "PYTHONNOUSERSITE": "1"}


def test_the_wheel_holds_every_module_and_the_aircraft_data(installed):
    wheel, _ = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    for package, folder in PYPROJECT["tool"]["setuptools"]["package-dir"].items():
        for path in (ROOT / folder).rglob("*"):
            relative = path.relative_to(ROOT / folder)
            if path.is_dir() or "__pycache__" in relative.parts:
                continue
            if package == "sortie.aircraft" or path.suffix == ".py":
                assert "/".join([*package.split("."), *relative.parts]) in names, (path, wheel.name)
    assert {"sortie/aircraft/f18/f18.xml", "sortie/aircraft/f18/model.toml", "sortie/aircraft/f18/Engines/f18_engine.xml",
            "sortie/aircraft/pss/pss.xml", "sortie/aircraft/pss/model.toml"} <= names
    # the schemas the installed examples' "#:schema ../schemas/<kind>.schema.json" lines name
    assert {f"sortie/examples/schemas/{kind}.schema.json" for kind in ("scenario", "sweep", "manifest", "project")} <= names


def test_the_installed_package_imports_from_the_install_folder(installed, tmp_path):
    _, target = installed
    code = ("import json, sortie, sortie.runner.cli, sortie.analysis, sortie.aircraft; "
            "print(json.dumps([m.__file__ for m in (sortie, sortie.runner.cli, sortie.analysis, sortie.aircraft)]))")
    done = run(sys.executable, "-c", code, cwd=tmp_path, env=only_from(target))
    files = [Path(f) for f in json.loads(done.stdout.splitlines()[-1])]
    assert files[0] == target / "sortie" / "__init__.py"
    assert all(f.is_relative_to(target) for f in files), files


def test_the_installed_command_flies_the_pulse(installed, tmp_path):
    _, target = installed
    cwd = tmp_path / "empty"
    cwd.mkdir()
    env = only_from(target)
    assert "run" in run(sys.executable, "-m", "sortie", "--help", cwd=cwd, env=env).stdout
    out = tmp_path / "runs"
    run(sys.executable, "-m", "sortie", "run", ROOT / "scenarios" / "f18-elevator-pulse.toml", "--out", out, "--quiet",
        cwd=cwd, env=env)
    run_dir = out / "f18-elevator-pulse"
    assert (run_dir / "trace.parquet").is_file()
    record = json.loads((run_dir / "run.json").read_text(encoding="utf-8"))
    assert record["status"] == "completed"
    assert Path(record["aircraft_file"]).is_relative_to(target)  # the model shipped in the wheel
    assert not any(cwd.iterdir())


@pytest.fixture(scope="module")
def fresh_venv(installed, tmp_path_factory) -> Path:
    """A new virtual environment with the wheel installed by pip; its ``bin/`` holds the ``sortie`` script.

    The dependencies are this environment's, without network: a ``.pth`` file puts its
    site-packages on the new one's path (a ``.pth`` line adds a folder, and no ``.pth`` file of that
    folder runs, so this environment's editable sortie stays out). jsbsim is linked into the new
    site-packages itself, as ``jsbsim.get_default_root_dir()`` looks for its data there.
    """
    wheel, _ = installed
    venv = tmp_path_factory.mktemp("fresh") / "venv"
    run(sys.executable, "-m", "venv", "--without-pip", venv, cwd=venv.parent)
    (site_packages,) = (venv / "lib").glob("python3*/site-packages")
    import jsbsim

    ours = Path(jsbsim.__file__).parent.parent
    (site_packages / "dependencies.pth").write_text(f"{ours}\n")
    (site_packages / "jsbsim").symlink_to(ours / "jsbsim", target_is_directory=True)
    run(sys.executable, "-m", "pip", "--python", venv / "bin" / "python", "install", "--no-deps", "--quiet", wheel,
        cwd=venv.parent)
    return venv


def fresh_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SORTIE_TEST_FDM_LOG", "SORTIE_PROJECT")}
    return {**env, "PYTHONNOUSERSITE": "1"}


def test_the_fresh_install_runs_checks_analyses_and_sweeps_from_an_empty_directory(fresh_venv, tmp_path):
    sortie = fresh_venv / "bin" / "sortie"
    python = fresh_venv / "bin" / "python"
    cwd = tmp_path / "project"
    cwd.mkdir()
    env = fresh_env()
    code = ("import json, sortie, jsbsim; from importlib.metadata import distribution as d; "
            "print(json.dumps([sortie.__file__, sortie.__version__, jsbsim.get_default_root_dir(), "
            "[e.value for e in d('sortie-flight').entry_points if e.group == 'pytest11']]))")
    module, version, jsbsim_root, plugins = json.loads(run(python, "-c", code, cwd=cwd, env=env).stdout)
    assert Path(module).is_relative_to(fresh_venv) and version == PYPROJECT["project"]["version"]
    assert Path(jsbsim_root).is_dir() and plugins == ["sortie.runner.pytest_plugin"]
    assert (Path(module).parent / "py.typed").is_file()
    assert "f18-pulse-amplitude" in run(sortie, "examples", cwd=cwd, env=env).stdout

    run(sortie, "run", "f18-elevator-pulse", "--quiet", cwd=cwd, env=env)  # a shipped example, by name
    record = json.loads((cwd / "runs" / "f18-elevator-pulse" / "run.json").read_text())
    assert record["status"] == "completed" and Path(record["aircraft_file"]).is_relative_to(fresh_venv)

    run(sortie, "check", "--update", "f18-elevator-pulse", cwd=cwd, env=env)  # the project's references/
    assert (cwd / "references" / "f18-elevator-pulse" / "trace.parquet").is_file()
    checked = json.loads(run(sortie, "check", "f18-elevator-pulse", "--json", "--junit", "junit.xml",
                             cwd=cwd, env=env).stdout)
    assert [entry["report"]["passed"] for entry in checked] == [True] and (cwd / "junit.xml").is_file()

    modes = json.loads(run(sortie, "modes", "runs/f18-elevator-pulse", "--json", cwd=cwd, env=env).stdout)
    assert modes["linearized"] is not None and modes["estimates"]

    swept = json.loads(run(sortie, "sweep", "f18-pulse-amplitude", "--workers", "2", "--no-plot", "--json",
                           cwd=cwd, env=env, timeout=600).stdout)
    assert swept and (cwd / "runs" / "f18-pulse-amplitude" / "results.parquet").is_file()

    (cwd / "test_pulse.py").write_text("def test_pulse(scenario_regression):\n"
                                       "    assert scenario_regression.check('f18-elevator-pulse').passed\n")
    tested = run(python, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_pulse.py", cwd=cwd, env=env)
    assert "1 passed" in tested.stdout  # the fixture, from the pytest11 entry point: no -p, no import
    assert sorted(p.name for p in cwd.iterdir()) == ["junit.xml", "references", "runs", "test_pulse.py"]
