"""``sortie modes RUN_DIR --amplitude-check``: the run flown again at half its inputs, the bias b and the
small-amplitude value q0 in the output and the JSON; a one-line refusal where the inputs cannot be scaled."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from sortie.errors import AnalysisError
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_OK
from sortie.runner.flight.fdm import JSBSIM_ROOT
from sortie.runner.run import run_script
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.mode_analysis import check_run_amplitude, scaled_inputs_text
from tests.conftest import SCENARIOS_DIR


@pytest.mark.jsbsim
def test_the_check_puts_the_amplitude_bias_into_the_bars(tmp_path, capsys, flown_scenario):
    run = flown_scenario("f18-elevator-pulse", copy_to=tmp_path)
    assert main(["modes", str(run.run_dir), "--amplitude-check", "--json", "--out", str(tmp_path)]) == EXIT_OK
    result = json.loads(capsys.readouterr().out)
    check = result["amplitude_check"]
    assert check["scale"] == 0.5 and "amplitude_std" in check["bar"]
    rows = {(r["mode"], r["quantity"]): r for r in check["rows"]}
    short = rows[("short period", "omega_n_rad_s")]
    # the 2-deg pulse's short period is +1.49 % off the linearization, +1.15 % at 1 deg (tests/runner/test_error_bars.py)
    assert short["bias"] == pytest.approx(2 * (short["fitted"] - short["fitted_smaller"]))
    assert 0.004 < short["bias"] / short["fitted"] < 0.012
    compared = {(r["mode"], r["quantity"]): r for r in result["comparison"]["rows"]}
    assert compared[("short period", "omega_n_rad_s")]["fitted_std"] == short["bar_std"]
    single = {m["name"]: m for m in result["estimates"][0]["modes"]}["short period"]
    assert single["structure_std"]["omega_n_rad_s"] == short["structure_std"]  # structure_std keeps its meaning
    assert json.loads((tmp_path / "modes.json").read_text())["amplitude_check"] == check

    assert main(["modes", str(run.run_dir), "--amplitude-check", "--out", str(tmp_path)]) == EXIT_OK
    printed = capsys.readouterr().out
    assert "amplitude check (inputs x0.5)" in printed and " q0 " in printed


@pytest.mark.parametrize("option", ["--amplitude-check", "--rate-check"])
def test_a_measured_history_is_refused_in_one_line(tmp_path, capsys, option):
    csv = tmp_path / "a.csv"
    csv.write_text("Time,x\n0,1\n1,2\n")
    assert main(["modes", str(csv), "--map", "Time=time_s", "--map", "x=aero/alpha-deg", option]) == EXIT_BAD_INPUT
    error = capsys.readouterr().err
    assert option in error and "cannot be flown again" in error and len(error.strip().splitlines()) == 1, error


@pytest.mark.jsbsim
@pytest.mark.parametrize("option", ["--amplitude-check", "--rate-check"])
def test_a_jsbsim_script_run_is_refused_in_one_line(tmp_path, capsys, option):
    run_script(JSBSIM_ROOT / "scripts" / "c1722.xml", tmp_path)
    assert main(["modes", str(tmp_path / "c1722"), option]) == EXIT_BAD_INPUT
    error = capsys.readouterr().err
    assert "the run flew a JSBSim script, which sortie cannot fly again" in error, error
    assert len(error.strip().splitlines()) == 1, error


def test_every_shipped_scenarios_inputs_are_halved_and_nothing_else_changes():
    for path in sorted(SCENARIOS_DIR.glob("*.toml")):
        text = path.read_text()
        if "[[inputs]]" not in text:
            with pytest.raises(AnalysisError, match="no \\[\\[inputs\\]\\] to scale"):
                scaled_inputs_text(text, str(path), 0.5)
            continue
        scenario, halved = parse_scenario(text, str(path)), parse_scenario(scaled_inputs_text(text, str(path), 0.5), str(path))
        assert halved.name == f"{scenario.name}-amplitude-0.5"
        for mine, theirs in zip(scenario.inputs, halved.inputs, strict=True):
            assert theirs == replace(mine, amplitude=mine.amplitude / 2, values=tuple(v / 2 for v in mine.values)), path.name
        assert replace(halved, inputs=scenario.inputs, name=scenario.name, source_text="") == \
            replace(scenario, source_text=""), path.name


def test_piecewise_values_are_halved():
    path = SCENARIOS_DIR / "f18-elevator-pulse.toml"
    text = path.read_text().replace('shape = "pulse"', 'shape = "piecewise"').replace(
        "duration_s = 2.0\namplitude_deg = 2.0", "times_s = [0.0, 1.0, 2.0]\nvalues_deg = [0.0, 3.0, -1.0]")
    (entry,) = parse_scenario(scaled_inputs_text(text, str(path), 0.5), str(path)).inputs
    assert entry.shape == "piecewise" and entry.values == (0.0, 1.5, -0.5)


@pytest.mark.jsbsim
def test_what_events_set_is_not_scaled_and_the_check_says_so():
    path = SCENARIOS_DIR / "f18-elevator-pulse.toml"
    text = path.read_text().replace("duration_s = 200.0", "duration_s = 10.0") + (
        '\n[[events]]\nname = "throttle"\nat_s = 5.0\nset = { "fcs/throttle-cmd-norm" = 0.9 }\n')
    check, notes = check_run_amplitude(scaled_inputs_text(text, str(path), 0.5), str(path), ())
    assert check.rows == () and any("events set fcs/throttle-cmd-norm, which the check does not scale" in n
                                    for n in notes), notes
