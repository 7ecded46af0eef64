"""The command line: exit status and output of each subcommand."""

from __future__ import annotations

import json

import pytest

from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK


@pytest.mark.jsbsim
def test_trim_json(capsys):
    assert main(["trim", "f18", "--mach", "0.3", "--altitude-ft", "5000", "--json"]) == EXIT_OK
    result = json.loads(capsys.readouterr().out)  # nothing but JSON on stdout (JSBSim's chatter captured)
    assert result["aircraft"] == "f18"
    assert 1.5 < result["state"]["alpha_deg"] < 2.5
    assert 0.5 < result["commands"]["fcs/throttle-cmd-norm"] < 0.8


@pytest.mark.jsbsim
def test_trim_text_lists_state_and_residuals(capsys):
    assert main(["trim", "pss", "--mach", "0.6", "--altitude-ft", "25000"]) == EXIT_OK
    out = capsys.readouterr().out
    assert "alpha_deg" in out and "udot_ft_s2" in out and "fcs/throttle-cmd-norm" in out


@pytest.mark.jsbsim
def test_trim_outside_envelope_is_a_clear_failure(capsys):
    assert main(["trim", "f18", "--mach", "0.6", "--altitude-ft", "10000"]) == EXIT_FAILURE
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    assert "more thrust than the engine gives" in captured.err


def test_unknown_aircraft_is_bad_input(capsys):
    assert main(["trim", "f81", "--mach", "0.3", "--altitude-ft", "5000"]) == EXIT_BAD_INPUT
    assert "nearest: f18" in capsys.readouterr().err


def test_build_aircraft_check_passes_on_committed_files(capsys):
    assert main(["build-aircraft", "--check"]) == EXIT_OK
    assert "out of date" not in capsys.readouterr().out
