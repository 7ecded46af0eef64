"""Sweeps: expansion, key paths, the TOML writer, local and Dask execution, failures, plot, CLI."""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import tomli_w
from numpy.testing import assert_allclose

from sortie.analysis.sweep_plots import plot_sweep_summary
from sortie.bounds import WORKERS_PER_CPU, max_local_workers
from sortie.errors import SweepError
from sortie.runner.cli import sweep as sweep_cli
from sortie.runner.record.run_lock import in_use
from sortie.runner.record.run_record import read_run_record
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.sweep import run_sweep
from sortie.runner.studies.sweep_case import run_case, unreturned_case_row
from sortie.runner.studies.sweep_file import TIMING_COLUMNS, Parameter, expand_parameters, load_sweep, parse_sweep
from sortie.runner.studies.sweep_key_paths import parse_key_path, set_key_path

ROOT = Path(__file__).resolve().parents[2]
PULSE = ROOT / "scenarios" / "f18-elevator-pulse.toml"

# Four short cases (20 s each); the last cannot trim (Mach 0.6 at 10000 ft needs 3.5 x full thrust).
SMALL_SWEEP = f"""
[sweep]
name = "small"
scenario = "{PULSE.as_posix()}"
mode = "list"

[parameters]
"initial.mach" = [0.28, 0.30, 0.32, 0.6]
"initial.altitude_ft" = [5000.0, 5000.0, 5000.0, 10000.0]
"scenario.duration_s" = 20.0
"inputs[0].amplitude_deg" = 1.0

[collect]
results = ["stop_reason", "end_time_s", "trim.alpha_deg", "modes.short period.omega_n_rad_s",
           "max:aero/alpha-deg", "final:position/h-sl-ft"]
"""


def _sweep_text(parameters: str, mode: str = "grid", extra: str = "", collect: str = '["stop_reason"]') -> str:
    return (f'[sweep]\nname = "t"\nscenario = "{PULSE.as_posix()}"\nmode = "{mode}"\n{extra}\n'
            f"[parameters]\n{parameters}\n[collect]\nresults = {collect}\n")


# ---------------------------------------------------------------------------- expansion


def test_grid_is_the_cartesian_product_first_parameter_slowest():
    rows = expand_parameters("grid", [Parameter("a", values=(1, 2)), Parameter("b", values=("x", "y", "z"))])
    assert rows == [{"a": a, "b": b} for a in (1, 2) for b in ("x", "y", "z")]


def test_list_zips_and_broadcasts_fixed_values():
    rows = expand_parameters("list", [Parameter("a", values=(1, 2, 3)), Parameter("b", values=(9,), fixed=True)])
    assert rows == [{"a": 1, "b": 9}, {"a": 2, "b": 9}, {"a": 3, "b": 9}]


def test_list_of_unequal_lengths_is_an_error():
    with pytest.raises(SweepError, match="equal lengths.*initial.mach: 2.*initial.altitude_ft: 3"):
        parse_sweep(_sweep_text('"initial.mach" = [0.3, 0.31]\n"initial.altitude_ft" = [1.0, 2.0, 3.0]', "list"))


def test_random_draws_are_reproducible_from_the_seed_and_in_range():
    text = _sweep_text('"initial.mach" = { uniform = [0.25, 0.32] }\n"initial.altitude_ft" = { normal = [5000.0, 100.0] }\n'
                       '"inputs[0].shape" = { choice = ["pulse", "doublet"] }', "random", "seed = 7\ncases = 50")
    first, again = parse_sweep(text).cases(), parse_sweep(text).cases()
    assert [c.parameters for c in first] == [c.parameters for c in again]
    mach = np.array([c.parameters["initial.mach"] for c in first])
    altitude = np.array([c.parameters["initial.altitude_ft"] for c in first])
    assert len(first) == 50 and mach.min() >= 0.25 and mach.max() <= 0.32
    assert_allclose(altitude.mean(), 5000.0, atol=60.0)  # 50 draws of std 100: 4 standard errors of the mean
    assert {c.parameters["inputs[0].shape"] for c in first} == {"pulse", "doublet"}
    other = parse_sweep(text.replace("seed = 7", "seed = 8")).cases()
    assert [c.parameters for c in other] != [c.parameters for c in first]


def test_each_case_is_a_valid_scenario_with_its_values_and_its_own_name():
    sweep = parse_sweep(_sweep_text('"inputs[0].amplitude_deg" = [0.5, 1.5]\n"initial.cg_shift_x_in" = [-2.0, 2.0]'))
    cases = sweep.cases()
    assert [c.name for c in cases] == ["t-0000", "t-0001", "t-0002", "t-0003"]
    scenario = parse_scenario(cases[3].scenario_text)
    assert scenario.name == "t-0003"
    assert scenario.inputs[0].amplitude == 1.5 and scenario.initial.cg_shift_x_in == 2.0
    assert scenario.duration_s == 200.0  # untouched keys keep the base scenario's values


def test_shipped_sweep_files_load():
    counts = {path.stem: load_sweep(path).case_count for path in sorted((ROOT / "sweeps").glob("*.toml"))}
    assert counts["f18-static-margin"] == 6 and counts["f18-pulse-amplitude"] == 9
    assert counts["f18-mach-altitude-dispersion"] >= 20


def test_a_sweep_table_inside_a_scenario_file(tmp_path):
    text = PULSE.read_text() + '\n[sweep]\nname = "inline"\n[parameters]\n"initial.mach" = [0.29, 0.31]\n'
    path = tmp_path / "inline.toml"
    path.write_text(text)
    sweep = load_sweep(path)
    assert [parse_scenario(c.scenario_text).initial.mach for c in sweep.cases()] == [0.29, 0.31]


# ---------------------------------------------------------------------------- key paths and errors


@pytest.mark.parametrize("path, steps", [
    ("initial.mach", ["initial", "mach"]),
    ("inputs[0].amplitude_deg", ["inputs", 0, "amplitude_deg"]),
    ('initial.properties."ic/gamma-deg"', ["initial", "properties", "ic/gamma-deg"]),
    ("log.add[2]", ["log", "add", 2]),
], ids=["table-key", "array-index", "quoted", "trailing-index"])
def test_parse_key_path(path, steps):
    assert parse_key_path(path) == steps


def test_set_key_path_edits_nested_data():
    data = {"inputs": [{"amplitude_deg": 1.0}], "initial": {}}
    set_key_path(data, "inputs[0].amplitude_deg", 3.0)
    set_key_path(data, "initial.cg_shift_x_in", -2.0)
    assert data == {"inputs": [{"amplitude_deg": 3.0}], "initial": {"cg_shift_x_in": -2.0}}


@pytest.mark.parametrize("parameter, message", [
    ('"initial.no_such_key" = [1.0]', r"parameters\.initial\.no_such_key: key path 'initial.no_such_key' is not a key"),
    ('"inputs[3].amplitude_deg" = [1.0]', r"inputs\[3\]\.amplitude_deg.*inputs has 1 element"),
    ('"nowhere.mach" = [1.0]', r"no 'nowhere' in the scenario.*keys there"),
    ('"initial..mach" = [1.0]', r"not a key path"),
    ('"initial.mach" = { uniform = [0.3, 0.2] }', r"value .* is not a non-empty list"),
    # each key path is one column of the table: a list mixing kinds is a typo, refused before flying
    # (it used to fly, then fail writing the table: "ArrowInvalid: Could not convert '2'")
    ('"initial.mach" = [0.3, "0.4"]', r"parameters\.initial\.mach: value \[0\.3, '0\.4'\] mixes numbers and strings"),
    ('"initial.mach" = [0.3, 1]', None),  # integers and floats are both numbers
], ids=["unknown-key", "index-out-of-range", "unknown-table", "malformed", "distribution-outside-random",
        "mixed-kinds", "integers-and-floats"])
def test_bad_key_paths_are_sweep_errors_naming_them(parameter, message):
    if message is None:
        assert len(parse_sweep(_sweep_text(parameter)).cases()) == 2
        return
    with pytest.raises(SweepError, match=message):
        parse_sweep(_sweep_text(parameter))


def test_a_choice_mixing_kinds_is_refused():
    with pytest.raises(SweepError, match=r"initial\.mach\.choice: value \[0\.3, True\] mixes numbers and booleans"):
        parse_sweep(_sweep_text('"initial.mach" = { choice = [0.3, true] }', mode="random", extra="cases = 2\nseed = 1"))


@pytest.mark.parametrize("extra, collect, message", [
    ("colour = 'red'", '["stop_reason"]', r"sweep\.colour: unknown key 'colour'.*valid keys in \[sweep\]: name, scenario"),
    ("seed = 1", '["stop_reason"]', r"sweep\.seed: .*applies only to mode = 'random'"),
    ("", '["modes.long period.zeta"]', r"collect\.results\[0\]: .*unknown mode 'long period'; valid modes: 'short period'"),
    ("", '["median:aero/alpha-deg"]', r"not a result specification; valid: 'status'"),
], ids=["unknown-sweep-key", "seed-in-grid", "unknown-mode", "unknown-statistic"])
def test_strict_sweep_keys(extra, collect, message):
    with pytest.raises(SweepError, match=message):
        parse_sweep(_sweep_text('"initial.mach" = [0.3]', extra=extra, collect=collect))


def test_unknown_mode_is_an_error_with_choices():
    with pytest.raises(SweepError, match=r"sweep\.mode: value 'latin' is not a valid choice; expected one of 'grid', 'list', 'random'"):
        parse_sweep(_sweep_text('"initial.mach" = [0.3]', mode="latin"))


# ---------------------------------------------------------------------------- TOML writer


# Each case's scenario.toml is written by tomli-w: every shipped scenario, and the values the
# hand-written writer it replaced had to escape, read back equal.


@pytest.mark.parametrize("path", sorted((ROOT / "scenarios").glob("*.toml")), ids=lambda p: p.stem)
def test_toml_writer_reads_back_equal(path):
    data = tomllib.loads(path.read_text())
    assert tomllib.loads(tomli_w.dumps(data)) == data


def test_toml_writer_special_values():
    data = {"t": {"s": 'quote " back \\ tab \t nl \n del \x7f é', "inf": float("inf"), "tiny": 1e-300,
                  "nested": {"a/b": [1, 2.5, True]}, "empty": [], "arr": [{"x": 1}, {"y": "z"}]}}
    out = tomllib.loads(tomli_w.dumps(data))
    assert out == data
    assert np.isnan(tomllib.loads(tomli_w.dumps({"nan": float("nan")}))["nan"])


# ---------------------------------------------------------------------------- running


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    progress = []
    result = run_sweep(parse_sweep(SMALL_SWEEP), out, workers=2, progress=lambda d, n, row: progress.append((d, n)))
    return result, progress


@pytest.mark.jsbsim
def test_local_sweep_rows_and_results(local_run):
    result, progress = local_run
    table = result.table
    assert progress == [(1, 4), (2, 4), (3, 4), (4, 4)]
    assert list(table["case"]) == [0, 1, 2, 3]
    assert list(table.columns[:7]) == ["case", "name", "initial.mach", "initial.altitude_ft", "scenario.duration_s",
                                       "inputs[0].amplitude_deg", "status"]
    assert list(table["status"][:3]) == ["completed"] * 3 and list(table["stop_reason"][:3]) == ["end time"] * 3
    assert_allclose(table["end_time_s"][:3], 20.0)
    # Trim alpha falls as Mach rises (level flight, same weight); Mach 0.3 matches the scenario's own trim.
    alpha = table["trim.alpha_deg"].to_numpy()
    assert alpha[0] > alpha[1] > alpha[2]
    assert_allclose(alpha[1], 2.089, atol=0.01)
    # The F-18's short period near 1 rad/s at Mach 0.3 (scenarios/f18-elevator-pulse.toml's description).
    assert_allclose(table["modes.short period.omega_n_rad_s"][1], 1.06, rtol=0.05)
    for run_dir in table["run_dir"][:3]:
        assert (result.out_dir / run_dir / "trace.parquet").is_file()
        assert (result.out_dir / run_dir / "scenario.toml").is_file()
    on_disk = pd.read_parquet(result.results_path)
    pd.testing.assert_frame_equal(on_disk, table)


@pytest.mark.jsbsim
def test_a_case_that_cannot_trim_is_recorded_and_the_others_complete(local_run):
    result, _ = local_run
    row = result.table.iloc[3]
    assert row["status"] == "failed"
    assert "TrimError" in row["error"] and "small-0003" in row["error"]
    assert np.isnan(row["trim.alpha_deg"]) and np.isnan(row["max:aero/alpha-deg"])
    assert list(result.failed["case"]) == [3]
    assert result.record.status_counts == {"completed": 3, "failed": 1}


@pytest.mark.jsbsim
def test_dask_local_cluster_gives_the_same_table(local_run, tmp_path):
    distributed = pytest.importorskip("distributed")
    local, _ = local_run
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        result = run_sweep(parse_sweep(SMALL_SWEEP), tmp_path, dask_address=cluster.scheduler_address, plot=False)
    assert result.record.executor.startswith("dask tcp://127.0.0.1:")
    pd.testing.assert_frame_equal(result.table.drop(columns=list(TIMING_COLUMNS)),
                                  local.table.drop(columns=list(TIMING_COLUMNS)))
    assert (tmp_path / "small" / "cases" / "small-0000" / "trace.parquet").is_file()


@pytest.mark.jsbsim
def test_summary_plot_of_the_sweep(local_run):
    result, _ = local_run
    plot = result.out_dir / "summary.png"  # Mach and altitude vary (not on a grid): a scatter per result
    assert result.record.summary_plot == plot
    assert plot.stat().st_size > 10_000


@pytest.mark.jsbsim
def test_cli_handler_runs_and_writes_the_table(tmp_path, capsys):
    path = tmp_path / "one.toml"
    path.write_text(_sweep_text('"inputs[0].amplitude_deg" = [0.5, 1.0]\n"scenario.duration_s" = 5.0',
                                collect='["stop_reason", "min:aero/alpha-deg"]'))
    parser = argparse.ArgumentParser()
    sweep_cli.add_commands(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["sweep", str(path), "--out", str(tmp_path / "runs"), "--workers", "2", "--quiet"])
    assert args.handler(args) == 0
    table = pd.read_parquet(tmp_path / "runs" / "t" / "results.parquet")
    assert list(table["status"]) == ["completed", "completed"]
    # Trailing-edge-down elevator pitches the nose down: the bigger pulse takes alpha lower.
    assert table["min:aero/alpha-deg"][1] < table["min:aero/alpha-deg"][0] < 2.08
    assert (tmp_path / "runs" / "t" / "summary.png").stat().st_size > 10_000


@pytest.mark.parametrize("workers", ["0", str(max_local_workers() + 1), "2000"])
def test_cli_rejects_a_bad_worker_count(workers, capsys):
    parser = argparse.ArgumentParser()
    sweep_cli.add_commands(parser.add_subparsers(dest="command"))
    with pytest.raises(SystemExit) as exited:
        parser.parse_args(["sweep", "x.toml", "--workers", workers])
    assert exited.value.code == 2
    assert f"expected an integer in [1, {max_local_workers()}] ({WORKERS_PER_CPU} per CPU" in capsys.readouterr().err


def test_the_api_refuses_more_workers_than_the_bound(tmp_path):
    sweep = parse_sweep(_sweep_text('"initial.mach" = [0.3]'))
    with pytest.raises(SweepError, match=rf"workers: value {max_local_workers() + 1} is not an integer in \[1, "):
        run_sweep(sweep, tmp_path, workers=max_local_workers() + 1)
    assert not any(tmp_path.iterdir())  # refused before anything was made


# ---------------------------------------------------------------------------- plot


def test_plot_one_and_two_parameters(tmp_path):
    grid = pd.DataFrame({"a": [1.0, 1.0, 2.0, 2.0], "b": [10.0, 20.0, 10.0, 20.0], "r": [1.0, 2.0, np.nan, 4.0],
                         "status": ["completed", "completed", "failed", "completed"]})
    assert plot_sweep_summary(grid, ["a"], ["r"], "one", tmp_path / "one.png").stat().st_size > 5_000
    assert plot_sweep_summary(grid, ["a", "b"], ["r"], "two", tmp_path / "two.png").stat().st_size > 5_000
    scattered = grid.assign(b=[10.0, 13.0, 17.0, 20.0])
    assert plot_sweep_summary(scattered, ["a", "b"], ["r"], "scatter", tmp_path / "s.png").is_file()
    assert plot_sweep_summary(grid, ["a", "b", "r"], ["r"], "three", tmp_path / "3.png") is None
    assert plot_sweep_summary(grid, ["a"], ["status"], "text only", tmp_path / "t.png") is None


def finished_on_disk(run_dir: Path) -> bool:
    """Whether a case's run folder finished: its run ended and no process owns the folder."""
    try:
        record = read_run_record(run_dir)
    except (OSError, ValueError):
        return False
    return record.status not in ("running", "killed") and not in_use(run_dir)


# How the sweep is stopped: the signal, sent to the sweep's process or to its whole process group
# (Ctrl-C in a terminal: the workers get it too), and whether the sweep starts with SIGINT ignored
# (a background job, `nohup ... &`, as CI runners start the suite: Python then has no handler).
STOPS = [
    pytest.param(signal.SIGINT, "process", False, id="SIGINT"),
    pytest.param(signal.SIGTERM, "process", False, id="SIGTERM"),
    pytest.param(signal.SIGINT, "group", False, id="Ctrl-C-to-the-process-group"),
    pytest.param(signal.SIGTERM, "group", False, id="SIGTERM-to-the-process-group"),
    pytest.param(signal.SIGINT, "process", True, id="SIGINT-inherited-ignored"),
]


@pytest.mark.jsbsim
@pytest.mark.parametrize("signum, to, sigint_ignored", STOPS)
def test_an_interrupted_sweep_writes_the_cases_it_has(tmp_path, signum, to, sigint_ignored):
    """Nothing lost: the cases flown before Ctrl-C (or SIGTERM) are in results.parquet, the rest marked."""
    text = (ROOT / "sweeps" / "f18-pulse-amplitude.toml").read_text(encoding="utf-8")
    sweep_path = tmp_path / "pulses.toml"
    sweep_path.write_text(text.replace("../scenarios/", f"{(ROOT / 'scenarios').as_posix()}/"), encoding="utf-8")
    out = tmp_path / "runs"
    # The child's SIGINT is set either way, as exec passes it on (ignored stays ignored, a handler
    # becomes the default): pytest may itself run with SIGINT ignored.
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN if sigint_ignored else signal.default_int_handler)
    try:
        process = subprocess.Popen([sys.executable, "-m", "sortie", "sweep", str(sweep_path), "--out", str(out),
                                    "--workers", "1", "--quiet", "--no-plot"], stderr=subprocess.PIPE, text=True,
                                   start_new_session=True)
    finally:
        signal.signal(signal.SIGINT, previous)
    cases = out / "f18-pulse-amplitude" / "cases"
    try:
        hung_after = time.monotonic() + 600.0  # a guard against a hang, not a race: a case takes about a second
        while not finished_on_disk(cases / "f18-pulse-amplitude-0000"):  # one worker: case 1 is next
            assert process.poll() is None, process.communicate()[1]
            assert time.monotonic() < hung_after, "the sweep's first case did not finish in 600 s"
            time.sleep(0.05)
        if to == "group":
            os.killpg(process.pid, signum)
        else:
            process.send_signal(signum)
        _, stderr = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert process.returncode == 130, stderr
    table = pd.read_parquet(out / "f18-pulse-amplitude" / "results.parquet")
    assert len(table) == 9 and table.loc[0, "status"] == "completed"
    assert (table["status"] == "interrupted").any()  # nine 200-s pulses take longer than one
    # A case whose run folder finished is a finished case, and the message counts it.
    for row in table.itertuples():
        if finished_on_disk(cases / row.name) and read_run_record(cases / row.name).status == "completed":
            assert row.status == "completed", row.name
    finished = int((table["status"] != "interrupted").sum())
    assert f"interrupted after {finished} of 9 cases" in stderr and "results.parquet holds every case" in stderr
    record = json.loads((out / "f18-pulse-amplitude" / "sweep.json").read_text())
    assert record["cases"] == 9


@pytest.mark.jsbsim
def test_a_case_whose_run_folder_finished_is_collected_from_it(tmp_path):
    """A finished case the sweep has no row of (its worker died, or Ctrl-C came first) gets the row
    run_case gave, from the folder's files; an unstarted one is "interrupted"."""
    first, second = parse_sweep(_sweep_text('"scenario.duration_s" = [5.0, 6.0]', mode="list",
                                            collect='["stop_reason", "end_time_s", "trim.alpha_deg", '
                                                    '"max:aero/alpha-deg"]')).cases()
    flown = run_case(first.to_dict(), str(tmp_path))
    assert flown["status"] == "completed" and flown["error"] is None
    again = unreturned_case_row(first.to_dict(), tmp_path, KeyboardInterrupt("the sweep was interrupted"))
    assert {k: v for k, v in again.items() if k not in TIMING_COLUMNS} == \
        {k: v for k, v in flown.items() if k not in TIMING_COLUMNS}
    unstarted = unreturned_case_row(second.to_dict(), tmp_path, KeyboardInterrupt("the sweep was interrupted"))
    assert unstarted["status"] == "interrupted" and np.isnan(unstarted["end_time_s"])
