"""The runner: outputs of a run, determinism, and nothing lost when a run is interrupted."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sortie.errors import ScenarioError
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_OK
from sortie.runner.pipeline import RUN_STEPS
from sortie.runner.record.trace_writer import read_trace
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import load_scenario, parse_scenario

pytestmark = pytest.mark.jsbsim  # every test here loads or flies a JSBSim model

PULSE = Path(__file__).resolve().parents[2] / "scenarios" / "f18-elevator-pulse.toml"


def test_run_directory_holds_trace_record_and_plot(tmp_path):
    result = run_scenario(load_scenario(PULSE), tmp_path, after=RUN_STEPS)
    run_dir = tmp_path / "f18-elevator-pulse"
    assert {p.name for p in run_dir.iterdir()} == {"trace.parquet", "run.json", "plot.png"}
    trace = pd.read_parquet(run_dir / "trace.parquet")
    assert trace.columns[0] == "time_s" and "aero/alpha-deg" in trace.columns
    assert trace["time_s"].iloc[-1] == pytest.approx(200.0)
    assert len(trace) == 200 * 40 + 1  # 40 Hz default log rate at 120 Hz integration
    record = json.loads((run_dir / "run.json").read_text())
    assert record["status"] == "completed" and record["stop_reason"] == "end time"
    assert record["provenance"]["scenario_hash"] == load_scenario(PULSE).scenario_hash()
    assert record["scenario_text"] == PULSE.read_text(encoding="utf-8")
    assert len(record["provenance"]["model_hash"]) == 64 and record["provenance"]["jsbsim_version"].startswith("1.3")
    assert record["trim"]["state"]["mach"] == pytest.approx(0.3)
    assert result.trace.equals(trace)


def test_input_is_applied_on_top_of_the_trimmed_command(flown_scenario):
    trace = flown_scenario("f18-elevator-pulse").trace
    elevator = trace["fcs/elevator-pos-deg"]
    trimmed = elevator.iloc[0]
    during = elevator[(trace["time_s"] > 1.5) & (trace["time_s"] < 2.9)]
    assert during.to_numpy() == pytest.approx(trimmed + 2.0, abs=1e-9)  # 2 deg of surface, exactly
    assert elevator.iloc[-1] == pytest.approx(trimmed, abs=1e-12)


def test_same_scenario_gives_bit_identical_traces(tmp_path):
    first = run_scenario(load_scenario(PULSE), tmp_path / "a").trace
    second = run_scenario(load_scenario(PULSE), tmp_path / "b").trace
    pd.testing.assert_frame_equal(first, second, check_exact=True)


def test_condition_event_and_stop(tmp_path):
    scenario = parse_scenario(PULSE.read_text().replace("[[inputs]]", '''[[events]]
name = "dive"
when = "aero/alpha-deg < 0"
end_run = true

[[inputs]]'''), "pulse-with-event")
    result = run_scenario(scenario, tmp_path)
    assert result.record.status == "stopped" and result.record.stop_reason == "event: dive"
    fired = [e for e in result.record.events if e.name == "dive"]
    assert len(fired) == 1 and 1.0 < fired[0].time_s < 3.0
    assert result.trace["time_s"].iloc[-1] == pytest.approx(fired[0].time_s)


def test_unknown_property_is_rejected_before_running(tmp_path):
    scenario = parse_scenario(PULSE.read_text().replace('[log]\nrate_hz = 40.0', '[log]\nrate_hz = 40.0\nadd = ["aero/alpha-degs"]'))
    with pytest.raises(ScenarioError, match="aero/alpha-deg"):
        run_scenario(scenario, tmp_path)
    assert not (tmp_path / "f18-elevator-pulse").exists()


def test_sigterm_leaves_trace_and_record(tmp_path, wait_for_trace_chunks):
    slow = tmp_path / "long.toml"
    slow.write_text(PULSE.read_text().replace("duration_s = 200.0", "duration_s = 20000.0"))
    process = subprocess.Popen([sys.executable, "-m", "sortie.runner.cli", "run", str(slow), "--out", str(tmp_path), "--quiet"])
    parts = tmp_path / "f18-elevator-pulse" / "trace.parts"
    rows_written = wait_for_trace_chunks(process, parts, 1)
    process.send_signal(signal.SIGTERM)
    assert process.wait(timeout=600) == EXIT_INTERRUPTED  # a hang guard, not a race: the run stops at its next sample
    run_dir = tmp_path / "f18-elevator-pulse"
    record = json.loads((run_dir / "run.json").read_text())
    assert record["status"] == "interrupted" and record["stop_reason"].startswith("interrupted at t =")
    trace = read_trace(run_dir)
    assert len(trace) >= rows_written and trace["time_s"].iloc[-1] == pytest.approx(record["end_time_s"], abs=0.05)


def test_a_killed_run_leaves_every_file_it_wrote_readable(tmp_path, wait_for_trace_chunks):
    # SIGKILL: no handler, no finaliser. What the kernel was given survives without fsync.
    slow = tmp_path / "long.toml"
    slow.write_text(PULSE.read_text().replace("duration_s = 200.0", "duration_s = 20000.0"))
    process = subprocess.Popen([sys.executable, "-m", "sortie.runner.cli", "run", str(slow), "--out", str(tmp_path),
                                "--quiet", "--no-plot"])
    run_dir = tmp_path / "f18-elevator-pulse"
    rows_written = wait_for_trace_chunks(process, run_dir / "trace.parts", 2)
    process.kill()
    process.wait(timeout=600)
    record = json.loads((run_dir / "run.json").read_text())
    assert record["status"] == "running" and record["events"][0]["name"] == "trim"  # the last record written
    trace = read_trace(run_dir)  # every chunk under its final name is whole
    assert len(trace) >= rows_written and np.all(np.diff(trace["time_s"]) > 0)
    assert trace["time_s"].iloc[0] == 0.0


def test_cli_run_and_validate(tmp_path, capsys):
    assert main(["validate", str(PULSE)]) == EXIT_OK
    assert main(["run", str(PULSE), "--out", str(tmp_path), "--quiet"]) == EXIT_OK
    assert (tmp_path / "f18-elevator-pulse" / "trace.parquet").is_file()
    bad = tmp_path / "bad.toml"
    bad.write_text(PULSE.read_text().replace('trim = "level"', 'trim = "levle"'))
    assert main(["validate", str(bad)]) == EXIT_BAD_INPUT
    assert "levle" in capsys.readouterr().err


@pytest.mark.parametrize(("key", "value"), [("mass_scale", 1.2), ("thrust_scale", 1.5)])
def test_mass_and_thrust_overrides(tmp_path, flown_scenario, key, value):
    text = PULSE.read_text().replace("mach = 0.3", f"mach = 0.3\n{key} = {value}")
    result = run_scenario(parse_scenario(text), tmp_path)
    baseline = flown_scenario("f18-elevator-pulse")
    trim, base = result.record.trim, baseline.record.trim
    if key == "mass_scale":  # 20 % heavier: about 20 % more lift at the same speed, so higher alpha
        assert trim["state"]["alpha_deg"] > base["state"]["alpha_deg"] + 1.0
    else:  # 50 % more thrust: the same drag needs 1/1.5 of the throttle
        assert trim["commands"]["fcs/throttle-cmd-norm"] == pytest.approx(
            base["commands"]["fcs/throttle-cmd-norm"] / 1.5, rel=1e-3)


@pytest.mark.parametrize("key", ["mass_scale", "thrust_scale"])
def test_overrides_on_stock_aircraft_are_rejected_up_front(tmp_path, key):
    text = PULSE.read_text().replace('aircraft = "f18"', 'aircraft = "c172p"').replace(
        "mach = 0.3", f"mach = 0.15\n{key} = 1.1").replace("amplitude_deg = 2.0", "amplitude_norm = 0.05")
    with pytest.raises(ScenarioError, match=f"initial.{key}.*sortie-built"):
        run_scenario(parse_scenario(text), tmp_path)
    assert not any(tmp_path.iterdir())


def test_ballast_sets_the_weight(tmp_path):
    text = PULSE.read_text().replace("mach = 0.3", "mach = 0.3\nmass_scale = 0.9\nproperties = {}").replace(
        "[log]\nrate_hz = 40.0", '[log]\nrate_hz = 40.0\nadd = ["inertia/weight-lbs"]')
    trace = run_scenario(parse_scenario(text), tmp_path).trace
    assert trace["inertia/weight-lbs"].iloc[0] == pytest.approx(0.9 * 15118.35 / 0.45359237, rel=1e-12)


def _with_stop(extra_toml: str, replace=()) -> str:
    text = PULSE.read_text()
    for old, new in replace:
        assert old in text
        text = text.replace(old, new)
    return text + "\n" + extra_toml


@pytest.mark.parametrize(("stop_toml", "replace", "reason"), [
    ("[stop]\nalpha_range_deg = [0.0, 4.0]\n", (), "alpha out of range: "),
    ("[stop]\nmax_rate_rad_s = 0.05\n", (), "divergence: body rate "),
    ("[stop]\nalpha_range_deg = [-90.0, 90.0]\n", (("altitude_ft = 5000.0", "altitude_ft = 300.0"),
                                                  ("duration_s = 2.0", "duration_s = 60.0")), "ground contact"),
], ids=["alpha-range", "divergence", "ground-contact"])
def test_stop_conditions_end_the_run_with_their_reason(tmp_path, stop_toml, replace, reason):
    result = run_scenario(parse_scenario(_with_stop(stop_toml, replace)), tmp_path)
    assert result.record.status == "stopped"
    assert result.record.stop_reason.startswith(reason)
    assert result.trace["time_s"].iloc[-1] < 60.0
    record = json.loads((tmp_path / "f18-elevator-pulse" / "run.json").read_text())
    assert record["stop_reason"] == result.record.stop_reason


@pytest.mark.parametrize(("stop_toml", "reason"), [
    ("[stop]\nalpha_range_deg = [0.0, 4.0]\n", "alpha out of range: "),
    ("[stop]\nmax_rate_rad_s = 0.05\n", "divergence: body rate "),
], ids=["alpha-range", "divergence"])
def test_stop_conditions_hold_when_their_state_is_not_logged(tmp_path, stop_toml, reason):
    # the stop checks read alpha, p, q, r from JSBSim when the trace does not carry them
    only_altitude = ("[log]\nrate_hz = 40.0", '[log]\nrate_hz = 40.0\nsignals = ["position/h-sl-ft"]')
    result = run_scenario(parse_scenario(_with_stop(stop_toml, (only_altitude,))), tmp_path)
    assert list(result.trace.columns) == ["time_s", "position/h-sl-ft"]
    assert result.record.stop_reason.startswith(reason)


def test_the_model_alpha_range_is_the_default_stop(tmp_path):
    # full nose-up stick at low speed takes the F-18 past the 40 deg edge of its data
    text = _with_stop("", (("mach = 0.3", "mach = 0.2"), ("amplitude_deg = 2.0", "amplitude_deg = -25.0"),
                           ("duration_s = 2.0", "duration_s = 30.0")))
    result = run_scenario(parse_scenario(text), tmp_path)
    assert result.record.stop_reason.startswith("alpha out of range:")
    assert "-5..40 deg" in result.record.stop_reason


def test_an_event_can_start_an_input(tmp_path):
    text = PULSE.read_text().replace("start_s = 1.0\n", 'start_on = "slow"\n') + '''
[[events]]
name = "slow"
when = "velocities/mach < 0.2999"
'''
    # the trimmed aircraft holds Mach 0.3: a throttle chop makes it slow down and fire the event
    text = text.replace("[[inputs]]", '''[[inputs]]
name = "chop"
channel = "throttle"
shape = "step"
start_s = 0.5
amplitude_norm = -0.3

[[inputs]]''', 1)
    result = run_scenario(parse_scenario(text), tmp_path)
    fired = {e.name: e.time_s for e in result.record.events}
    assert "slow" in fired and fired["slow"] > 0.5
    elevator = result.trace["fcs/elevator-pos-deg"]
    before = elevator[result.trace["time_s"] < fired["slow"]]
    assert np.ptp(before.to_numpy()) == 0.0  # the pulse waited for the event
    assert elevator.max() == pytest.approx(elevator.iloc[0] + 2.0, abs=1e-9)


def test_a_hard_touchdown_on_the_wheels_is_ground_contact(tmp_path):
    # the F-18's gear springs never let the CG reach the runway: a 10 deg dive at 180 kt
    # (about 52 ft/s down) is stopped when the wheels touch, not bounced back into the air
    text = """
[scenario]
name = "dive"
description = "into the runway"
aircraft = "f18"
duration_s = 60.0

[initial]
altitude_ft = 300.0
airspeed_kts = 180.0
gamma_deg = -10.0
properties = { "ic/terrain-elevation-ft" = 0.0 }
"""
    result = run_scenario(parse_scenario(text), tmp_path)
    assert result.record.status == "stopped"
    reason = result.record.stop_reason
    assert reason.startswith("ground contact: touched down at a sink rate of ") and reason.endswith("(limit 10 ft/s)")
    sink_fps = float(reason.split("sink rate of ")[1].split(" ft/s")[0])
    assert sink_fps == pytest.approx(180.0 * 1.6878 * math.sin(math.radians(10.0)), rel=0.1)
    assert result.trace["time_s"].iloc[-1] < 7.0  # at the first contact, 5.6 s
    # with a limit above that sink rate the touchdown is no stop reason (the bounce then takes
    # alpha off the model's table)
    lenient = run_scenario(parse_scenario(text + "\n[stop]\nmax_touchdown_sink_fps = 80.0\n"), tmp_path)
    assert lenient.record.stop_reason.startswith("alpha out of range")


def short_pulse(tmp_path) -> Path:
    path = tmp_path / "short.toml"
    path.write_text(PULSE.read_text().replace("duration_s = 200.0", "duration_s = 4.0"))
    return path


def test_no_plot_skips_the_plot_and_keeps_the_rest(tmp_path, monkeypatch):
    monkeypatch.setenv("SORTIE_PROJECT", str(tmp_path))  # no sortie.toml: plots by default
    scenario = short_pulse(tmp_path)
    assert main(["run", str(scenario), "--out", str(tmp_path / "plain"), "--quiet", "--no-plot"]) == EXIT_OK
    run_dir = tmp_path / "plain" / "f18-elevator-pulse"
    assert sorted(p.name for p in run_dir.iterdir()) == ["run.json", "trace.parquet"]
    assert main(["run", str(scenario), "--out", str(tmp_path / "plotted"), "--quiet"]) == EXIT_OK
    assert (tmp_path / "plotted" / "f18-elevator-pulse" / "plot.png").is_file()
    pd.testing.assert_frame_equal(read_trace(run_dir), read_trace(tmp_path / "plotted" / "f18-elevator-pulse"))


def test_the_project_settings_file_sets_the_plot_default_and_the_option_wins(tmp_path, monkeypatch):
    monkeypatch.setenv("SORTIE_PROJECT", str(tmp_path))
    (tmp_path / "sortie.toml").write_text("[run]\nplot = false\n")
    scenario = short_pulse(tmp_path)
    assert main(["run", str(scenario), "--out", str(tmp_path / "default"), "--quiet"]) == EXIT_OK
    assert not (tmp_path / "default" / "f18-elevator-pulse" / "plot.png").exists()
    assert (tmp_path / "default" / "f18-elevator-pulse" / "trace.parquet").is_file()
    assert main(["run", str(scenario), "--out", str(tmp_path / "asked"), "--quiet", "--plot"]) == EXIT_OK
    assert (tmp_path / "asked" / "f18-elevator-pulse" / "plot.png").is_file()


def test_a_jsbsim_script_run_honours_no_plot(tmp_path, monkeypatch):
    import jsbsim

    monkeypatch.setenv("SORTIE_PROJECT", str(tmp_path))
    (tmp_path / "sortie.toml").write_text("[run]\nplot = false\n")
    script = Path(jsbsim.__file__).parent / "scripts" / "c1722.xml"
    assert main(["run", str(script), "--out", str(tmp_path), "--quiet"]) == EXIT_OK
    assert sorted(p.name for p in (tmp_path / "c1722").iterdir()) == ["run.json", "trace.parquet"]


def test_a_run_without_plot_loads_neither_pandas_nor_matplotlib(tmp_path):
    # what keeps `sortie run --no-plot` and `sortie validate` quick: the trace is read back only
    # when asked for, the plot and field figures are imported only when drawn
    script = (f"import sys; from sortie.runner.cli import main; "
              f"codes = [main(['validate', {str(PULSE)!r}]), main(['run', {str(short_pulse(tmp_path))!r}, '--out', "
              f"{str(tmp_path)!r}, '--quiet', '--no-plot'])]; "
              f"print(codes, sorted(m for m in ('pandas', 'matplotlib', 'scipy') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True)
    assert done.stdout.strip().splitlines()[-1] == "[0, 0] []"
    assert (tmp_path / "f18-elevator-pulse" / "trace.parquet").is_file()
