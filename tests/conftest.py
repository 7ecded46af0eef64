"""Shared fixtures and checks.

- ``make_fdm``: JSBSim instances of the project's aircraft.
- ``flown_scenario``: each shipped scenario (``scenarios/*.toml``) flown once per test session.
- ``shipped_scenario_name``: a test argument that parametrizes the test over the shipped scenarios.
- The ``jsbsim`` marker is checked: a test without it that creates a ``jsbsim.FGFDMExec`` (in
  its own body or in a fixture it sets up) fails, so ``-m "not jsbsim"`` runs no JSBSim model.
"""

from __future__ import annotations

import copy
import os
import shutil
import tempfile
from dataclasses import replace
from pathlib import Path

import jsbsim
import pytest

from sortie.runner.flight.fdm import create_fdm

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS_DIR = ROOT / "scenarios"
FDM_GUARD_DIR = Path(__file__).resolve().parent / "fdm_guard"
JSBSIM_MARKER = "jsbsim"
JSBSIM_FIXTURES = ("make_fdm", "flown_scenario")  # fixtures that load JSBSim models


# ----------------------------------------------------------------------------------------------
# The jsbsim marker, checked: in this process by wrapping jsbsim.FGFDMExec, in the Python processes
# the tests start (CLI subprocesses, sweep and dask workers) by fdm_guard/sitecustomize.py


class _Running:
    """The test pytest is setting up, running or tearing down (None between tests)."""

    item: pytest.Item | None = None
    child_log: Path | None = None  # where child processes record theirs (one file each)
    child_fdms_before: frozenset[str] = frozenset()


def _marked_jsbsim(item: pytest.Item) -> bool:
    return item.get_closest_marker(JSBSIM_MARKER) is not None


def _not_marked(item: pytest.Item, what: str) -> str:
    return f"{item.nodeid} {what} but is not marked @pytest.mark.{JSBSIM_MARKER}"


class _CheckedFGFDMExec(jsbsim.FGFDMExec):
    """jsbsim.FGFDMExec that refuses to load in a test not marked ``jsbsim``."""

    def __new__(cls, *args, **kwargs):
        item = _Running.item
        if item is not None and not _marked_jsbsim(item):  # pytest's Failed is no Exception: not caught
            pytest.fail(_not_marked(item, "creates a jsbsim.FGFDMExec"))
        return super().__new__(cls, *args, **kwargs)


jsbsim.FGFDMExec = _CheckedFGFDMExec  # the library looks it up as jsbsim.FGFDMExec at each call


def _child_fdms() -> frozenset[str]:
    return frozenset(os.listdir(_Running.child_log))


def pytest_configure(config):
    _Running.child_log = Path(tempfile.mkdtemp(prefix="sortie-fdm-log-"))
    os.environ["SORTIE_TEST_FDM_LOG"] = str(_Running.child_log)
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, (str(FDM_GUARD_DIR), os.environ.get("PYTHONPATH"))))


def pytest_unconfigure(config):
    shutil.rmtree(_Running.child_log, ignore_errors=True)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    # module- and session-scoped fixtures are set up inside the protocol of their first user
    _Running.item, _Running.child_fdms_before = item, _child_fdms()
    try:
        return (yield)
    finally:
        _Running.item = None


@pytest.fixture(autouse=True)
def _jsbsim_marker_is_honest(request):
    """Fail an unmarked test that asks for a JSBSim fixture or whose child processes created an FGFDMExec."""
    node = request.node
    if _marked_jsbsim(node):
        yield
        return
    needs = [name for name in JSBSIM_FIXTURES if name in request.fixturenames]
    if needs:
        pytest.fail(_not_marked(node, f"uses {', '.join(needs)}"))
    yield
    in_children = len(_child_fdms() - _Running.child_fdms_before)
    if in_children:
        pytest.fail(_not_marked(node, f"created {in_children} jsbsim.FGFDMExec in child processes"))


@pytest.fixture(autouse=True)
def _shared_runs_stay_unchanged(request):
    """Fail a test that wrote into (or removed from) the run directories ``flown_scenario`` shares."""
    yield
    if "flown_scenario" in request.fixturenames:
        changed = request.getfixturevalue("flown_scenario").changed_run_dirs()
        if changed:
            pytest.fail(f"{request.node.nodeid} modified the shared run directories of flown_scenario "
                        f"(use flown_scenario(name, copy_to=tmp_path) to write): {changed}")


# ----------------------------------------------------------------------------------------------
# Fixtures


@pytest.fixture
def make_fdm():
    """Factory for JSBSim instances (by aircraft name and integration rate [Hz])."""
    return create_fdm


def shipped_scenario_names() -> list[str]:
    """Names of the shipped scenarios (``scenarios/*.toml`` file stems), sorted."""
    return sorted(path.stem for path in SCENARIOS_DIR.glob("*.toml"))


def pytest_generate_tests(metafunc):
    """A test with a ``shipped_scenario_name`` argument runs once per shipped scenario, named by it."""
    if "shipped_scenario_name" in metafunc.fixturenames:
        names = shipped_scenario_names()
        metafunc.parametrize("shipped_scenario_name", names, ids=names)


def _snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    return {p.relative_to(folder).as_posix(): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*"))}


class FlownScenarios:
    """The shipped scenarios, each flown on first request as ``sortie run`` flies it (with plots).

    ``flown_scenario(name)`` returns the run's ``RunResult`` with a copy of its record (and of its
    trace, read afresh when asked for);
    its ``run_dir`` is shared by the whole session and must not be written to (checked after every
    test that uses it). ``flown_scenario(name, copy_to=folder)`` copies the run directory to
    ``folder/<name>`` first, for a test that writes into it (``modes.json``, for instance).
    """

    def __init__(self, out_dir: Path):
        self.out_dir = out_dir
        self._results = {}
        self._snapshots = {}

    def __call__(self, name: str, copy_to: Path | str | None = None):
        if name not in self._results:
            self._results[name] = self._fly(name)
            self._snapshots[name] = _snapshot(self._results[name].run_dir)
        result = self._results[name]
        run_dir = result.run_dir
        if copy_to is not None:
            run_dir = Path(copy_to) / name
            shutil.copytree(result.run_dir, run_dir)
        # the trace is read from run_dir when asked for: each copy reads its own
        return replace(result, run_dir=run_dir, record=copy.deepcopy(result.record))

    def _fly(self, name: str):
        from sortie.runner.pipeline import RUN_STEPS
        from sortie.runner.run import run_scenario
        from sortie.runner.scenario.parse import load_scenario

        path = SCENARIOS_DIR / f"{name}.toml"
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no shipped scenario {name!r} (have: {', '.join(shipped_scenario_names())})")
        return run_scenario(load_scenario(path), self.out_dir, after=RUN_STEPS)

    def changed_run_dirs(self) -> list[str]:
        """What was written into or removed from the shared run directories since the last call."""
        changes = []
        for name, before in self._snapshots.items():
            after = self._snapshots[name] = _snapshot(self._results[name].run_dir)
            changes += [f"{name}/{path}" for path in sorted(set(before) | set(after)) if before.get(path) != after.get(path)]
        return changes


@pytest.fixture(scope="session")
def flown_scenario(tmp_path_factory) -> FlownScenarios:
    """``flown_scenario(name, copy_to=None) -> RunResult``: a shipped scenario, flown once per session."""
    return FlownScenarios(tmp_path_factory.mktemp("shipped-runs"))
