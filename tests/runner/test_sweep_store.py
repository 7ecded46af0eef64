"""Sweeps and runs into a store by URL (fsspec), rows returned by the workers, --resume by case hash,
and the sweep's processes ending with it (SIGKILL of its parent)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import fsspec
import pandas as pd
import pytest

from sortie.errors import OutputError, SweepError
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_OK
from sortie.runner.record.out_store import OutStore, shown_url
from sortie.runner.studies.sweep import run_sweep
from sortie.runner.studies.sweep_case import CASE_ROW_FILE
from sortie.runner.studies.sweep_file import TIMING_COLUMNS, parse_sweep
from sortie.trace import TIME_COLUMN
from tests.conftest import HANG_GUARD_S

ROOT = Path(__file__).resolve().parents[2]
SPHERE = ROOT / "scenarios" / "nesc-01-dropped-sphere.toml"


def drop_sweep_text(cases: int, name: str = "drop", duration_s: float = 0.2) -> str:
    """A Monte Carlo of the NESC dropped sphere: no trim, about 0.06 s a case."""
    return f"""
[sweep]
name = "{name}"
scenario = "{SPHERE.as_posix()}"
mode = "random"
seed = 7
cases = {cases}

[parameters]
"initial.altitude_ft" = {{ uniform = [29000.0, 31000.0] }}
"scenario.duration_s" = {duration_s}

[collect]
results = ["end_time_s", "initial:position/h-sl-ft", "final:position/h-sl-ft"]
"""


def without_timing(table: pd.DataFrame) -> pd.DataFrame:
    return table.drop(columns=list(TIMING_COLUMNS))


@pytest.fixture(scope="module")
def local_drop(tmp_path_factory):
    """Six cases flown on two local processes into a plain folder: the table every other way must give."""
    return run_sweep(parse_sweep(drop_sweep_text(6)), tmp_path_factory.mktemp("local"), workers=2, plot=False)


@pytest.mark.jsbsim
def test_a_sweep_into_a_memory_store_on_dask_threads_gives_the_local_table(local_drop):
    distributed = pytest.importorskip("distributed")
    url = "memory://sortie-test-sweeps/run-1"
    # threads of this process (memory:// is per process); one thread: JSBSim is not meant to share a process between threads
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            distributed.Client(cluster, set_as_default=False) as client:
        stored = run_sweep(parse_sweep(drop_sweep_text(6)), url, dask_address=client, plot=False)
    assert stored.out_dir == f"{url}/drop" and stored.results_path == f"{url}/drop/results.parquet"
    pd.testing.assert_frame_equal(without_timing(stored.table), without_timing(local_drop.table))
    pd.testing.assert_frame_equal(pd.read_parquet(stored.results_path), stored.table)
    fs = fsspec.filesystem("memory")
    for name in stored.table["name"]:  # each worker stored its whole run folder, with its row
        files = {Path(p).name for p in fs.find(f"/sortie-test-sweeps/run-1/drop/cases/{name}")}
        assert {"run.json", "trace.parquet", "scenario.toml", CASE_ROW_FILE} <= files
    record = json.loads(fs.cat("/sortie-test-sweeps/run-1/drop/sweep.json"))
    assert record["cases"] == 6 and record["status_counts"] == {"completed": 6}


@pytest.mark.jsbsim
def test_a_sweep_to_a_file_url_is_the_sweep_to_its_folder(local_drop, tmp_path):
    result = run_sweep(parse_sweep(drop_sweep_text(6)), f"file://{tmp_path}", workers=2, plot=False)
    assert result.out_dir == tmp_path / "drop"
    pd.testing.assert_frame_equal(without_timing(result.table), without_timing(local_drop.table))


@pytest.mark.jsbsim
def test_sortie_run_to_a_store_uploads_the_finished_run_folder(tmp_path, capsys):
    scenario = tmp_path / "drop.toml"
    scenario.write_text(SPHERE.read_text(encoding="utf-8").replace("duration_s = 30.0", "duration_s = 0.2"),
                        encoding="utf-8")
    url = "memory://sortie-test-runs/flights"
    assert main(["run", str(scenario), "--out", url, "--no-plot"]) == EXIT_OK
    fs = fsspec.filesystem("memory")
    files = {Path(p).name for p in fs.find("/sortie-test-runs/flights/nesc-01-dropped-sphere")}
    assert {"run.json", "trace.parquet"} <= files
    record = json.loads(fs.cat("/sortie-test-runs/flights/nesc-01-dropped-sphere/run.json"))
    assert record["status"] == "completed"
    trace = pd.read_parquet(f"{url}/nesc-01-dropped-sphere/trace.parquet")
    assert trace[TIME_COLUMN].iloc[-1] == pytest.approx(0.2, abs=1e-3)
    assert f"{url}/nesc-01-dropped-sphere" in capsys.readouterr().out


def test_an_unknown_protocol_is_a_one_line_error(tmp_path, capsys):
    with pytest.raises(OutputError, match=r"--out: value 'nosuchproto://b/x': .*expected a plain path or a URL"):
        OutStore("nosuchproto://b/x")
    with pytest.raises(SystemExit) as exited:
        main(["sweep", str(tmp_path / "x.toml"), "--out", "s3://"])
    assert exited.value.code == EXIT_BAD_INPUT
    assert "names no bucket" in capsys.readouterr().err


def test_credentials_in_a_url_are_never_shown():
    assert shown_url("s3://AKIAKEY:s3cr3t@bucket/prefix") == "s3://bucket/prefix"
    assert shown_url("s3://bucket/prefix") == "s3://bucket/prefix"


@pytest.mark.parametrize("distribution, arguments", [("uniform", "[-1e308, 1e308]"), ("normal", "[0.0, 1e309]")])
def test_a_distribution_too_wide_to_draw_is_a_one_line_error(distribution, arguments):
    text = drop_sweep_text(3).replace("{ uniform = [29000.0, 31000.0] }", f"{{ {distribution} = {arguments} }}")
    with pytest.raises(SweepError) as caught:
        parse_sweep(text)
    assert f"parameters.initial.altitude_ft.{distribution}" in str(caught.value) and "\n" not in str(caught.value)


# ---------------------------------------------------------------------------- resume and SIGKILL


def _processes_of(pid: int):
    import psutil

    return psutil.Process(pid).children(recursive=True)


@pytest.mark.slow  # 400 short cases: 24 s measured at a lighter load, 114 s at load average 19
@pytest.mark.jsbsim
def test_a_killed_sweep_resumes_to_the_identical_table_and_leaves_no_process(tmp_path):
    """200 cases on two workers; SIGKILL of the sweep's process once 40 have their rows on disk: its
    forkserver, resource tracker and workers end with it, and --resume flies only the rest."""
    import psutil

    sweep_path = tmp_path / "drop.toml"
    sweep_path.write_text(drop_sweep_text(200, duration_s=0.1), encoding="utf-8")
    killed_out, whole_out = tmp_path / "killed", tmp_path / "whole"
    process = subprocess.Popen([sys.executable, "-m", "sortie", "sweep", str(sweep_path), "--out", str(killed_out),
                                "--workers", "2", "--quiet", "--no-plot"], stderr=subprocess.PIPE,
                               start_new_session=True)
    cases = killed_out / "drop" / "cases"
    try:
        hung_after = time.monotonic() + HANG_GUARD_S
        while len(list(cases.glob(f"*/{CASE_ROW_FILE}"))) < 40:
            assert process.poll() is None, process.communicate()[1]
            assert time.monotonic() < hung_after, "no 40 cases finished: the sweep hangs"
            time.sleep(0.05)
        helpers = _processes_of(process.pid)  # the forkserver, the resource tracker, the workers
        assert len(helpers) >= 3
        process.kill()
        process.wait()
        # Each worker sees its sweep gone at once and exits within about a second (a flight under
        # way first closes its files); a worker that waits on its queue for ever fails here.
        _, alive = psutil.wait_procs(helpers, timeout=15.0)
        assert not alive, [p.cmdline() for p in alive]
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    finished_before = len(list(cases.glob(f"*/{CASE_ROW_FILE}")))
    assert 40 <= finished_before < 200
    assert not (killed_out / "drop" / "results.parquet").exists()

    resumed_rows = []
    resumed = run_sweep(parse_sweep(sweep_path.read_text(encoding="utf-8"), str(sweep_path), sweep_path),
                        killed_out, workers=2, plot=False, resume=True,
                        progress=lambda done, total, row: resumed_rows.append(row["case"]))
    assert resumed.record.resumed_cases == finished_before
    assert sorted(resumed_rows) == list(range(200))
    whole = run_sweep(parse_sweep(sweep_path.read_text(encoding="utf-8"), str(sweep_path), sweep_path),
                      whole_out, workers=2, plot=False)
    pd.testing.assert_frame_equal(without_timing(resumed.table), without_timing(whole.table))
    assert list(resumed.table["status"].unique()) == ["completed"]
    again = run_sweep(parse_sweep(sweep_path.read_text(encoding="utf-8"), str(sweep_path), sweep_path),
                      killed_out, workers=2, plot=False, resume=True)
    assert again.record.resumed_cases == 200  # nothing left to fly
    pd.testing.assert_frame_equal(again.table, resumed.table)


@pytest.mark.jsbsim
def test_resume_flies_again_a_case_whose_parameters_changed(local_drop, tmp_path):
    out = local_drop.out_dir.parent
    changed = drop_sweep_text(6).replace('"scenario.duration_s" = 0.2', '"scenario.duration_s" = 0.3')
    result = run_sweep(parse_sweep(changed), out, workers=2, plot=False, resume=True)
    assert result.record.resumed_cases == 0
    assert list(result.table["end_time_s"]) == pytest.approx([0.3] * 6, abs=1e-3)


@pytest.mark.jsbsim
def test_monte_carlo_statistics_of_a_sweep_in_its_record_summary_and_plot(tmp_path, capsys):
    """The drop's initial altitude is its uniform draw on [29000, 31000] ft: mean 30000 ft, sd 577 ft,
    P(above 30500 ft) = 0.25; each interval must hold the true value."""
    text = drop_sweep_text(40, name="mc") + """
[statistics]
confidence = 0.95
percentiles = [50]
limits = { "initial:position/h-sl-ft" = { above = 30500.0 } }
"""
    path = tmp_path / "mc.toml"
    path.write_text(text, encoding="utf-8")
    assert main(["sweep", str(path), "--out", str(tmp_path), "--workers", "2"]) == EXIT_OK
    record = json.loads((tmp_path / "mc" / "sweep.json").read_text())
    stats = {s["result"]: s for s in record["statistics"]}
    initial = stats["initial:position/h-sl-ft"]
    assert initial["cases"] == 40 and initial["missing"] == 0
    for key, truth in (("mean", 30000.0), ("std", 2000.0 / 12 ** 0.5)):
        assert initial[key]["low"] <= truth <= initial[key]["high"], key
    assert initial["percentiles"]["50"]["low"] <= 30000.0 <= initial["percentiles"]["50"]["high"]
    exceed = initial["exceedance"]
    assert exceed["side"] == "above" and exceed["probability"]["low"] <= 0.25 <= exceed["probability"]["high"]
    table = pd.read_parquet(tmp_path / "mc" / "results.parquet")
    assert exceed["count"] == int((table["initial:position/h-sl-ft"] > 30500.0).sum())
    # Dropped from rest, 0.2 s of fall: h0 - g t^2 / 2 = h0 - 0.64 ft, the same for every case.
    final = stats["final:position/h-sl-ft"]
    assert abs(final["mean"]["value"] - initial["mean"]["value"] + 0.64) < 0.05
    assert (tmp_path / "mc" / "convergence.png").stat().st_size > 10_000
    assert record["convergence_plot"] == str(tmp_path / "mc" / "convergence.png")
    out = capsys.readouterr().out
    assert "initial:position/h-sl-ft: 40 cases (0 without a value), 95% intervals: mean " in out
    assert "; P(> 30500) " in out and f"({exceed['count']} of 40, Clopper-Pearson)" in out


def test_statistics_only_for_random_sweeps_and_limits_on_collected_results():
    grid = drop_sweep_text(3).replace('mode = "random"\nseed = 7\ncases = 3\n', 'mode = "grid"\n').replace(
        '{ uniform = [29000.0, 31000.0] }', '[29000.0, 30000.0]')
    with pytest.raises(SweepError, match=r"statistics: \[statistics\] applies only to mode = 'random'"):
        parse_sweep(grid + "[statistics]\nconfidence = 0.9\n")
    with pytest.raises(SweepError, match=r"statistics.limits.\"max:x\": value 'max:x' is not a collected result"):
        parse_sweep(drop_sweep_text(3) + '[statistics]\nlimits = { "max:x" = { above = 1.0 } }\n')
    with pytest.raises(SweepError, match=r"give exactly one of above, below"):
        parse_sweep(drop_sweep_text(3) + '[statistics]\nlimits = { end_time_s = { above = 1.0, below = 0.0 } }\n')
    with pytest.raises(SweepError, match=r"statistics.confidence: value 1.5 is out of range"):
        parse_sweep(drop_sweep_text(3) + '[statistics]\nconfidence = 1.5\n')
    assert parse_sweep(drop_sweep_text(3)).statistics.confidence == 0.95  # a random sweep always has them


@pytest.fixture
def sigint_ignored():
    """SIGINT ignored, as a background job inherits it (Python then installs no Ctrl-C handler)."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.mark.jsbsim
@pytest.mark.parametrize("when", ["a case ends", "plotting"])
def test_a_sweep_started_with_sigint_ignored_still_stops_on_ctrl_c(tmp_path, sigint_ignored, monkeypatch, when):
    """Ctrl-C (here SIGINT sent to the sweep's own process at a known step: no race) is
    KeyboardInterrupt whether it comes while cases fly or while the plots are drawn."""
    from sortie.runner.studies import sweep_outputs

    pressed = []

    def ctrl_c(*args):  # once: Ctrl-C pressed at this step
        if not pressed:
            pressed.append(True)
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(HANG_GUARD_S)  # the handler raises before this ends; a sweep that ignores SIGINT hangs here

    if when == "plotting":
        monkeypatch.setattr(sweep_outputs, "_plot_summary", ctrl_c)
    with pytest.raises(KeyboardInterrupt) as stopped:
        run_sweep(parse_sweep(drop_sweep_text(4)), tmp_path, workers=1, progress=ctrl_c if when == "a case ends" else None)
    table = pd.read_parquet(tmp_path / "drop" / "results.parquet")  # nothing lost: every case has its row
    assert len(table) == 4
    if when == "a case ends":
        assert "interrupted after" in str(stopped.value) and table.loc[0, "status"] == "completed"
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN  # the inherited disposition is given back
    else:
        assert list(table["status"]) == ["completed"] * 4


@pytest.mark.jsbsim
def test_a_worker_killed_mid_case_loses_no_case_and_the_sweep_goes_on(tmp_path):
    """SIGKILL of the pool worker flying case 0 (seen mid-flight: its run folder is locked) breaks the pool:
    the cases it held are flown again, each alone, the rest in a new pool; every case completes."""
    import psutil

    text = drop_sweep_text(4).replace('mode = "random"\nseed = 7\ncases = 4\n', 'mode = "list"\n').replace(
        '"initial.altitude_ft" = { uniform = [29000.0, 31000.0] }',
        '"initial.altitude_ft" = [30000.0, 30100.0, 30200.0, 30300.0]').replace(
        '"scenario.duration_s" = 0.2', '"scenario.duration_s" = [60.0, 0.2, 0.2, 0.2]')
    sweep_path = tmp_path / "drop.toml"
    sweep_path.write_text(text, encoding="utf-8")
    process = subprocess.Popen([sys.executable, "-m", "sortie", "sweep", str(sweep_path), "--out", str(tmp_path),
                                "--workers", "1", "--quiet", "--no-plot"], stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    try:
        from sortie.runner.record.run_lock import in_use

        hung_after = time.monotonic() + HANG_GUARD_S
        while not in_use(tmp_path / "drop" / "cases" / "drop-0000"):
            assert process.poll() is None, process.communicate()[1]
            assert time.monotonic() < hung_after, "case 0 did not start: the sweep hangs"
            time.sleep(0.01)
        workers = [p for p in psutil.Process(process.pid).children(recursive=True)
                   if "forkserver" in " ".join(p.parent().cmdline()) or "spawn_main" in " ".join(p.cmdline())]
        assert len(workers) == 1, [p.cmdline() for p in workers]
        workers[0].kill()
        _, stderr = process.communicate(timeout=HANG_GUARD_S)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert process.returncode == EXIT_OK, stderr
    table = pd.read_parquet(tmp_path / "drop" / "results.parquet")
    assert list(table["status"]) == ["completed"] * 4, table["error"].tolist()
    assert list(table["end_time_s"]) == pytest.approx([60.0, 0.2, 0.2, 0.2], abs=1e-3)


def test_a_run_the_store_does_not_take_is_kept_locally_and_said_where(monkeypatch):
    import shutil

    from sortie.runner.record.out_store import RunOutput

    def refuse(self, local_dir, relative):
        raise ConnectionError("the store went away")

    output = RunOutput("memory://sortie-test-refused/runs")
    monkeypatch.setattr(OutStore, "put_dir", refuse)
    run_dir = output.folder / "a-run"
    run_dir.mkdir()
    (run_dir / "run.json").write_text("{}", encoding="utf-8")
    with pytest.raises(OutputError, match=r"could not be stored \(ConnectionError: the store went away\); "
                                          r"it is kept in .*a-run"):
        output.keep(run_dir)
    output._remove_staging()  # as at exit: the unstored run stays
    assert (run_dir / "run.json").is_file()
    shutil.rmtree(output.folder)


@pytest.mark.jsbsim
@pytest.mark.parametrize("link", ["cases", "cases/drop-0001"])
def test_a_sweep_never_writes_through_a_link_it_did_not_make(tmp_path, link):
    target = tmp_path / "elsewhere"
    target.mkdir()
    (target / "keep.txt").write_text("keep")
    out = tmp_path / "out"
    (out / "drop" / link).parent.mkdir(parents=True)
    os.symlink(target, out / "drop" / link)
    try:
        result = run_sweep(parse_sweep(drop_sweep_text(2)), out, workers=1, plot=False)
    except OutputError as error:  # refused as a whole: fine too, as long as nothing went through the link
        assert "symbolic link" in str(error)
    else:
        linked = result.table[result.table["status"] == "error"]
        assert len(linked) >= 1 and linked["error"].str.contains("is a symbolic link").all()
    assert sorted(p.name for p in target.iterdir()) == ["keep.txt"]
