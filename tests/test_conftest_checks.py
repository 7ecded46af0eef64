"""The conftest's checks can fail: a test not marked jsbsim that loads a JSBSim model (itself, in a
child process, through a fixture, or behind an ``except Exception``), and a test that writes into
a run directory ``flown_scenario`` shares. Run in a copy of the test set-up by pytest's pytester."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

pytest_plugins = ["pytester"]

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent

PROBES = '''
import subprocess
import sys

import pytest

from sortie.runner.flight.fdm import create_fdm


def test_unmarked_loads_a_model():
    create_fdm("f18", 120.0)


def test_unmarked_swallows_the_failure():
    try:
        create_fdm("f18", 120.0)
    except Exception:
        pass


def test_unmarked_child_loads_a_model():
    subprocess.run([sys.executable, "-c", "import jsbsim; jsbsim.FGFDMExec(None)"], check=True, capture_output=True)


def test_unmarked_asks_for_a_flight(flown_scenario):
    pass


def test_unmarked_without_jsbsim():
    assert 1 + 1 == 2


@pytest.mark.jsbsim
def test_marked_loads_a_model_and_a_child_does_too():
    create_fdm("f18", 120.0)
    subprocess.run([sys.executable, "-c", "import jsbsim; jsbsim.FGFDMExec(None)"], check=True, capture_output=True)


@pytest.mark.jsbsim
def test_marked_writes_into_the_shared_run(flown_scenario):
    (flown_scenario("pss-rapid-roll-1deg").run_dir / "modes.json").write_text("{}")


@pytest.mark.jsbsim
def test_marked_writes_into_its_copy(flown_scenario, tmp_path):
    run = flown_scenario("pss-rapid-roll-1deg", copy_to=tmp_path)
    (run.run_dir / "modes.json").write_text("{}")
    assert run.trace["time_s"].iloc[-1] > 0.0
'''


@pytest.mark.jsbsim  # the probes load JSBSim models in a child pytest
def test_the_checks_fail_what_they_must_and_pass_the_rest(pytester):
    shutil.copy(ROOT / "pyproject.toml", pytester.path / "pyproject.toml")
    tests = pytester.mkdir("tests")
    shutil.copy(TESTS / "conftest.py", tests / "conftest.py")
    shutil.copytree(TESTS / "fdm_guard", tests / "fdm_guard")
    shutil.copytree(ROOT / "scenarios", pytester.path / "scenarios")
    (tests / "test_probes.py").write_text(PROBES, encoding="utf-8")
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", "-rA", "tests")
    outcomes = {}
    for line in result.outlines:
        word, _, rest = line.partition(" ")
        if word in ("PASSED", "FAILED", "ERROR") and "::" in rest:
            outcomes.setdefault(rest.split(" - ")[0].split("::")[1], set()).add(word)
    assert outcomes == {
        "test_unmarked_loads_a_model": {"FAILED"},
        "test_unmarked_swallows_the_failure": {"FAILED"},
        "test_unmarked_child_loads_a_model": {"ERROR", "PASSED"},  # its body passes; the check fails its teardown
        "test_unmarked_asks_for_a_flight": {"ERROR"},
        "test_unmarked_without_jsbsim": {"PASSED"},
        "test_marked_loads_a_model_and_a_child_does_too": {"PASSED"},
        "test_marked_writes_into_the_shared_run": {"ERROR", "PASSED"},
        "test_marked_writes_into_its_copy": {"PASSED"},
    }, result.stdout.str()
    for message in ("*test_unmarked_loads_a_model creates a jsbsim.FGFDMExec but is not marked @pytest.mark.jsbsim*",
                    "*test_unmarked_swallows_the_failure creates a jsbsim.FGFDMExec but is not marked*",
                    "*test_unmarked_child_loads_a_model created 1 jsbsim.FGFDMExec in child processes*",
                    "*test_unmarked_asks_for_a_flight uses flown_scenario but is not marked*",
                    "*test_marked_writes_into_the_shared_run modified the shared run directories*rapid-roll-1deg/modes.json*"):
        result.stdout.fnmatch_lines([message])
