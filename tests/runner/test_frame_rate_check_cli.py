"""``sortie modes RUN_DIR --rate-check``: the run flown again at twice its frame rate; a control system
that reads the state one frame old (the stock A320's yaw damper, pure gains on r and beta) moves the
Dutch roll's damping by O(dt), which the continuous linearization does not have and the check measures."""

from __future__ import annotations

import json

import pytest

from sortie.errors import AnalysisError
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_OK
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.mode_analysis import finer_rate_text
from tests.conftest import SCENARIOS_DIR

A320_RUDDER_PULSE = """[scenario]
name = "a320-rudder-pulse"
description = "the stock A320, a rudder pulse, its yaw damper in the loop"
aircraft = "A320"
duration_s = 40.0
rate_hz = 240.0
integrators = { rotational = "adams-bashforth-4", translational = "adams-bashforth-4", rotational_position = "adams-bashforth-4", translational_position = "adams-bashforth-4" }

[initial]
altitude_ft = 18000.0
mach = 0.58

[[inputs]]
channel = "rudder"
shape = "pulse"
start_s = 1.0
duration_s = 2.0
amplitude_norm = 0.05

[log]
rate_hz = 60.0
"""


@pytest.mark.jsbsim
def test_the_frame_delay_of_a_yaw_damper_is_measured_and_put_into_the_comparisons_bar(tmp_path, capsys):
    scenario = tmp_path / "a320.toml"
    scenario.write_text(A320_RUDDER_PULSE)
    assert main(["run", str(scenario), "--out", str(tmp_path), "--no-plot", "--quiet"]) == EXIT_OK
    capsys.readouterr()
    run_dir = tmp_path / "a320-rudder-pulse"
    assert main(["modes", str(run_dir), "--json"]) == EXIT_OK
    plain = {(r["mode"], r["quantity"]): r for r in json.loads(capsys.readouterr().out)["comparison"]["rows"]}
    zeta = plain[("dutch roll", "zeta")]
    # at 240 Hz the yaw-damped Dutch roll is about 1 % underdamped against the continuous linearization,
    # many times the fit's bar: the difference is the simulation's, not the fit's
    assert -1.5 < zeta["difference_percent"] < -0.5 and zeta["difference_in_std"] > 3, zeta

    assert main(["modes", str(run_dir), "--rate-check", "--json"]) == EXIT_OK
    result = json.loads(capsys.readouterr().out)
    check = result["frame_rate_check"]
    assert (check["rate_hz"], check["finer_rate_hz"]) == (240.0, 480.0)
    biased = {(r["mode"], r["quantity"]): r for r in check["rows"]}[("dutch roll", "zeta")]
    assert biased["bias"] == pytest.approx(2 * (biased["fitted"] - biased["fitted_finer"]))
    # first order in dt: the zero-step value lands on the linearization, which the fit at 240 Hz does not
    assert abs(biased["continuous_value"] / zeta["linearized"] - 1) < 0.25 * abs(zeta["difference_percent"]) / 100
    checked = {(r["mode"], r["quantity"]): r for r in result["comparison"]["rows"]}[("dutch roll", "zeta")]
    assert checked["fitted_std"] == zeta["fitted_std"]
    assert checked["comparison_std"] == pytest.approx(
        (zeta["comparison_std"] ** 2 + biased["bias"] ** 2) ** 0.5)
    assert checked["difference_in_std"] < 3, checked
    assert json.loads((run_dir / "modes.json").read_text())["frame_rate_check"] == check

    assert main(["modes", str(run_dir), "--rate-check"]) == EXIT_OK
    assert "frame-rate check (240 and 480 Hz)" in capsys.readouterr().out


def test_the_finer_scenario_changes_only_the_rate_and_keeps_the_log_rate():
    for path in sorted(SCENARIOS_DIR.glob("*.toml")):
        text = path.read_text()
        scenario = parse_scenario(text, str(path))
        finer = parse_scenario(finer_rate_text(text, str(path), 2.0), str(path))
        assert finer.rate_hz == 2 * scenario.rate_hz and finer.log.rate_hz == scenario.log.rate_hz, path.name
        assert finer.name == f"{scenario.name}-rate-x2"
        assert finer.inputs == scenario.inputs and finer.initial == scenario.initial, path.name


def test_a_finer_rate_beyond_the_step_limit_is_refused_in_one_line():
    text = A320_RUDDER_PULSE.replace("duration_s = 40.0", "duration_s = 30000.0")
    with pytest.raises(AnalysisError, match=r"no frame-rate check at 480 Hz: .*duration_s") as raised:
        finer_rate_text(text, "a320.toml", 2.0)
    assert len(str(raised.value).splitlines()) == 1
