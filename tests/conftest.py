"""Shared fixtures and checks.

- ``make_fdm``: JSBSim instances of the project's aircraft.
- ``flown_scenario``: each shipped scenario (``scenarios/*.toml``) flown once per test session.
- ``shipped_scenario_name``: a test argument that parametrizes the test over the shipped scenarios.
- The ``jsbsim`` marker is checked: a test without it that creates a ``jsbsim.FGFDMExec`` (in
  its own body or in a fixture it sets up) fails, so ``-m "not jsbsim"`` runs no JSBSim model.
"""

from __future__ import annotations

import copy
import fcntl
import os
import shutil
import tempfile
import time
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
HANG_GUARD_S = 600.0  # a wait for a process's state fails after this: not a race, a guard against a hang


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
# pytest-xdist: tests that share a module's state run on one worker


@pytest.hookimpl(tryfirst=True)  # before pytest-xdist reads the groups (``--dist loadgroup``)
def pytest_collection_modifyitems(items):
    """A test that uses a module-scoped fixture runs on the worker of the other tests of its module,
    so the fixture (often several flights) is made once per session, not once per worker; a module
    marked ``xdist_group`` keeps its mark. Every other test goes to whichever worker is free."""
    for item in items:
        fixtures = getattr(item, "_fixtureinfo", None)
        if item.get_closest_marker("xdist_group") is None and fixtures is not None and any(
                definition.scope == "module"
                for definitions in fixtures.name2fixturedefs.values() for definition in definitions):
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))


# ----------------------------------------------------------------------------------------------
# Fixtures


@pytest.fixture
def make_fdm():
    """Factory for JSBSim instances (by aircraft name and integration rate [Hz])."""
    return create_fdm


@pytest.fixture
def wait_for_trace_chunks():
    """``wait_for_trace_chunks(process, parts, count) -> rows``: wait until a run flying in ``process``
    has ``count`` trace chunks in ``parts`` (``trace.parts/``) and return the rows they hold.

    It waits for a state, never for a time, so a loaded machine only makes it wait longer; it fails
    if the run ends first, or after ``HANG_GUARD_S`` (a run that writes no chunk for that long hangs:
    the first chunk is on disk within about a second of wall time). A chunk is renamed into place
    whole, so it can be read as soon as it is seen.
    """
    import pyarrow.parquet as pq

    def wait(process, parts: Path, count: int) -> int:
        hung_after = time.monotonic() + HANG_GUARD_S
        while True:
            chunks = sorted(parts.glob("part-*.parquet")) if parts.is_dir() else []
            if len(chunks) >= count:
                return sum(pq.ParquetFile(chunk).metadata.num_rows for chunk in chunks)
            assert process.poll() is None, "the run ended before it could be stopped"
            assert time.monotonic() < hung_after, f"no {count} trace chunks in {HANG_GUARD_S:g} s: the run hangs"
            time.sleep(0.05)

    return wait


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
    """The shipped scenarios, each flown on first request as ``sortie run --no-plot`` flies it.

    ``flown_scenario(name)`` returns the run's ``RunResult`` with a copy of its record (and of its
    trace, read afresh when asked for);
    its ``run_dir`` is shared by the whole session and must not be written to (checked after every
    test that uses it). ``flown_scenario(name, copy_to=folder)`` copies the run directory to
    ``folder/<name>`` first, for a test that writes into it (``modes.json``, ``plot.png``, ...).

    A session's pytest-xdist workers share one folder: the first worker to ask for a scenario flies
    it (holding the scenario's lock file), the others wait on the lock and read the run back, so each
    shipped scenario is flown once per session however many workers ask for it.
    """

    def __init__(self, out_dir: Path):
        self.out_dir = out_dir
        self._results = {}
        self._snapshots = {}

    def __call__(self, name: str, copy_to: Path | str | None = None):
        if name not in self._results:
            self._results[name] = self._flown_once(name)
            self._snapshots[name] = _snapshot(self._results[name].run_dir)
        result = self._results[name]
        run_dir = result.run_dir
        if copy_to is not None:
            run_dir = Path(copy_to) / name
            shutil.copytree(result.run_dir, run_dir)
        # the trace is read from run_dir when asked for: each copy reads its own
        return replace(result, run_dir=run_dir, record=copy.deepcopy(result.record))

    def _flown_once(self, name: str):
        """The run of ``name``: flown here unless another worker of this session has flown it."""
        self.out_dir.mkdir(parents=True, exist_ok=True)
        done = self.out_dir / f"{name}.flown"
        with open(self.out_dir / f"{name}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes, however the block ends
            if not done.exists():
                self._fly(name)
                done.touch()
        return read_run_result(self.out_dir / name)

    def _fly(self, name: str):
        from sortie.runner.run import run_scenario
        from sortie.runner.scenario.parse import load_scenario
        from sortie.runner.studies.after_flight import STUDY_STEPS

        path = SCENARIOS_DIR / f"{name}.toml"
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no shipped scenario {name!r} (have: {', '.join(shipped_scenario_names())})")
        run_scenario(load_scenario(path), self.out_dir, after=STUDY_STEPS)  # what sortie run --no-plot does

    def changed_run_dirs(self) -> list[str]:
        """What was written into or removed from the shared run directories since the last call."""
        changes = []
        for name, before in self._snapshots.items():
            after = self._snapshots[name] = _snapshot(self._results[name].run_dir)
            changes += [f"{name}/{path}" for path in sorted(set(before) | set(after)) if before.get(path) != after.get(path)]
        return changes


def read_run_result(run_dir: Path):
    """The ``RunResult`` of a finished run read back from its folder (with its baseline companion)."""
    from sortie.runner.record.run_directory import BASELINE_RUN_NAME
    from sortie.runner.record.run_record import read_run_record
    from sortie.runner.run import RunResult

    baseline = run_dir / BASELINE_RUN_NAME
    return RunResult(run_dir, read_run_record(run_dir), baseline=read_run_result(baseline) if baseline.is_dir() else None)


@pytest.fixture(scope="session")
def flown_scenario(request, tmp_path_factory) -> FlownScenarios:
    """``flown_scenario(name, copy_to=None) -> RunResult``: a shipped scenario, flown once per session."""
    base = tmp_path_factory.getbasetemp()
    if hasattr(request.config, "workerinput"):  # a pytest-xdist worker: its base's parent is the session's
        base = base.parent
    return FlownScenarios(base / "shipped-runs")
