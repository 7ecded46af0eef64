"""Nothing lost when interrupted, out of disk, or given a hostile folder (issue 27).

Signals are sent once a state is reached (trace chunks on disk, a flight under way), never after
a time; full disks are a small tmpfs where the tests may mount one, and a writer that raises
ENOSPC everywhere.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import signal
import socket
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from sortie.errors import OutputError
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_OK
from sortie.runner.record.run_record import read_run_record
from sortie.runner.record.trace_writer import read_trace

SCENARIO = """\
[scenario]
name = "{name}"
description = ""
aircraft = "c172p"
duration_s = {duration_s}

[initial]
altitude_ft = 5000.0
airspeed_kts = 100.0
"""
LONG_S = 20000.0  # a flight that is still going when the signal comes (a hang guard, not a race: it is stopped)


def scenario_file(folder: Path, name: str, duration_s: float = 1.0) -> Path:
    path = folder / f"{name}.toml"
    path.write_text(SCENARIO.format(name=name, duration_s=duration_s))
    return path


def one_error_line(err: str, command: str) -> str:
    lines = err.strip().splitlines()
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith(f"sortie {command}: "), err
    return lines[0]


def _ignore_sigint() -> None:  # what a shell does for a background job (`sortie run ... &` in a script)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


SIGNALS = [pytest.param(signal.SIGINT, None, id="SIGINT"), pytest.param(signal.SIGTERM, None, id="SIGTERM"),
           pytest.param(signal.SIGINT, _ignore_sigint, id="SIGINT-inherited-ignored")]


# -- defects 1, 2, 5: Ctrl-C stops the whole command, exit 130 -------------------------------------


@pytest.mark.jsbsim
@pytest.mark.parametrize(("signum", "preexec"), SIGNALS)
def test_a_signal_stops_every_file_of_a_run(tmp_path, wait_for_trace_chunks, signum, preexec):
    files = [scenario_file(tmp_path, "a"), scenario_file(tmp_path, "b", LONG_S), scenario_file(tmp_path, "c")]
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-m", "sortie", "run", *map(str, files), "--out", str(out),
                                "--no-plot"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=preexec)
    wait_for_trace_chunks(process, out / "b" / "trace.parts", 1)
    process.send_signal(signum)
    stdout, stderr = process.communicate(timeout=600)  # a hang guard: the run stops at its next sample
    assert process.returncode == EXIT_INTERRUPTED, stderr
    line = one_error_line(stderr, "run")
    assert "1 of 3 runs finished (a); b interrupted at t = " in line and line.endswith("not flown: c")
    assert re.search(r"^a +completed +end time", stdout, re.MULTILINE)  # the table: what finished, and b
    assert re.search(r"^b +interrupted +interrupted at t =", stdout, re.MULTILINE)
    assert read_run_record(out / "a").status == "completed" and len(read_trace(out / "a")) > 0
    assert read_run_record(out / "b").status == "interrupted" and len(read_trace(out / "b")) > 0
    assert not (out / "c").exists()  # never flown
    assert not (out / "b" / "run.lock").exists()


@pytest.fixture
def check_store(tmp_path):
    """References of three one-second scenarios a, b, c; then b made long (the same name)."""
    files = [scenario_file(tmp_path, name) for name in "abc"]
    references = tmp_path / "references"
    assert main(["check", "--update", *map(str, files), "--references", str(references),
                 "--out", str(tmp_path / "update")]) == EXIT_OK
    scenario_file(tmp_path, "b", LONG_S)
    return files, references


@pytest.mark.jsbsim
def test_ctrl_c_stops_a_check_and_reports_what_was_checked(tmp_path, check_store, wait_for_trace_chunks):
    files, references = check_store
    out, junit = tmp_path / "out", tmp_path / "junit.xml"
    process = subprocess.Popen([sys.executable, "-m", "sortie", "check", *map(str, files), "--references",
                                str(references), "--out", str(out), "--junit", str(junit)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_trace_chunks(process, out / "b" / "trace.parts", 1)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=600)
    assert process.returncode == EXIT_INTERRUPTED, stderr
    line = one_error_line(stderr, "check")
    assert "1 of 3 scenarios checked (a); b interrupted at t = " in line and line.endswith("not checked: b, c")
    assert re.search(r"^a +pass", stdout, re.MULTILINE) and re.search(r"^c +interrupted", stdout, re.MULTILINE)
    assert "1 passed, 0 failed, 0 errors, 2 not checked (interrupted)" in stdout
    assert "FAIL" not in stdout  # the flight in progress is not a failed check
    cases = {case.get("name"): case for case in ET.parse(junit).getroot().iter("testcase")}
    assert list(cases["a"]) == [] and cases["b"][0].get("type") == "Interrupted"
    assert not (out / "c").exists()


def _interrupt_the_flight_of(monkeypatch, name: str) -> None:
    """SIGINT to this process as the flight of ``name`` starts (the run's handler notes it)."""
    from sortie.runner import run as run_module

    flying = run_module.fly_scenario

    def fly(fdm, scenario, *args):
        if scenario.name == name:
            os.kill(os.getpid(), signal.SIGINT)
        return flying(fdm, scenario, *args)

    monkeypatch.setattr(run_module, "fly_scenario", fly)


@pytest.mark.jsbsim
def test_ctrl_c_during_check_update_keeps_the_old_reference(tmp_path, check_store, monkeypatch, capsys):
    files, references = check_store
    before = {p.name: p.read_bytes() for p in (references / "b").iterdir()}
    _interrupt_the_flight_of(monkeypatch, "b")
    assert main(["check", "--update", *map(str, files), "--references", str(references),
                 "--out", str(tmp_path / "out")]) == EXIT_INTERRUPTED
    line = one_error_line(capsys.readouterr().err, "check")
    assert "1 of 3 references written; b interrupted at t = " in line
    assert {p.name: p.read_bytes() for p in (references / "b").iterdir()} == before  # not the truncated flight


@pytest.mark.jsbsim
def test_a_signal_after_the_last_sample_still_stops_the_command(tmp_path, monkeypatch, capsys):
    from sortie.runner.record import trace_writer

    closing = trace_writer.TraceWriter.close

    def close(self):  # Ctrl-C while the trace is merged: too late to stop that flight
        os.kill(os.getpid(), signal.SIGINT)
        return closing(self)

    monkeypatch.setattr(trace_writer.TraceWriter, "close", close)
    out = tmp_path / "out"
    assert main(["run", str(scenario_file(tmp_path, "a")), str(scenario_file(tmp_path, "c")), "--out", str(out),
                 "--no-plot"]) == EXIT_INTERRUPTED
    assert "1 of 2 runs finished (a)" in one_error_line(capsys.readouterr().err, "run")
    assert read_run_record(out / "a").status == "completed"
    assert not (out / "c").exists()


@pytest.mark.jsbsim
def test_an_interrupted_flight_flies_no_baseline(tmp_path, monkeypatch):
    from sortie.runner.pipeline import RUN_STEPS
    from sortie.runner.run import run_scenario
    from sortie.runner.scenario.parse import load_scenario

    path = scenario_file(tmp_path, "a")
    path.write_text(path.read_text().replace('aircraft = "c172p"', 'aircraft = "c172p"\nbaseline_run = true'))
    _interrupt_the_flight_of(monkeypatch, "a")
    result = run_scenario(load_scenario(path), tmp_path / "out", after=RUN_STEPS)
    assert result.record.status == "interrupted"
    assert not (result.run_dir / "baseline").exists() and not (result.run_dir / "plot.png").exists()


@pytest.mark.jsbsim
def test_ctrl_c_in_the_baseline_flight_stops_the_command(tmp_path, monkeypatch, capsys):
    first = scenario_file(tmp_path, "a")
    first.write_text(first.read_text().replace('aircraft = "c172p"', 'aircraft = "c172p"\nbaseline_run = true'))
    _interrupt_the_flight_of(monkeypatch, "baseline")
    out = tmp_path / "out"
    assert main(["run", str(first), str(scenario_file(tmp_path, "c")), "--out", str(out), "--no-plot"]) \
        == EXIT_INTERRUPTED
    line = one_error_line(capsys.readouterr().err, "run")
    assert "1 of 2 runs finished (a); a: flown, interrupted while its plots and figures were made" in line
    assert read_run_record(out / "a").status == "completed"
    assert read_run_record(out / "a" / "baseline").status == "interrupted"
    assert not (out / "c").exists()  # was: flown


def test_a_run_interrupted_once_flown_crosses_a_process_boundary_as_keyboard_interrupt():
    import pickle

    from sortie.provenance import Provenance
    from sortie.runner.record.run_record import RunRecord
    from sortie.runner.run import RunInterrupted, RunResult

    record = RunRecord("a", None, {}, "", "c172p", "c172p.xml", Provenance.capture(with_jsbsim=False),
                       status="completed")
    sent = pickle.loads(pickle.dumps(RunInterrupted(RunResult(Path("runs/a"), record))))  # a sweep worker's
    assert type(sent) is KeyboardInterrupt and "runs/a: interrupted once flown (completed)" in str(sent)


# -- defects 6, 7: a full disk ------------------------------------------------------------------------


def _no_space(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@pytest.mark.jsbsim
def test_a_full_disk_is_one_line_naming_the_file(tmp_path, monkeypatch, capsys):
    from sortie.runner.record import trace_writer

    monkeypatch.setattr(trace_writer.pq, "write_table", _no_space)
    out = tmp_path / "out"
    assert main(["run", str(scenario_file(tmp_path, "a")), "--out", str(out)]) == EXIT_BAD_INPUT
    line = one_error_line(capsys.readouterr().err, "run")
    assert f"{out / 'a' / 'trace.parts' / 'part-000001.parquet'}: no space left on device;" in line
    record = read_run_record(out / "a")
    assert record.status == "failed" and "no space left on device" in record.stop_reason
    assert not list((out / "a").rglob(".*.tmp"))  # no half-written file left


@pytest.fixture
def small_disk(tmp_path):
    """A 6 MB tmpfs (root only), unmounted after the test: room for two whole trace chunks of the
    c172p (at most 20 000 rows x 24 columns, 2.4 MB each), not for a 3000-s run (15 MB)."""
    disk = tmp_path / "disk"
    disk.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=6m", "tmpfs", str(disk)], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


@pytest.mark.jsbsim
def test_a_run_that_fills_a_real_disk_keeps_what_it_wrote(tmp_path, small_disk, capsys):
    out = small_disk / "out"
    assert main(["run", str(scenario_file(tmp_path, "big", 3000.0)), "--out", str(out)]) == EXIT_BAD_INPUT
    line = one_error_line(capsys.readouterr().err, "run")
    assert f"{out / 'big'}" in line and "no space left on device" in line
    run_dir = out / "big"
    read_run_record(run_dir)  # whole (the last one that fitted)
    trace = read_trace(run_dir)  # every chunk under its final name is whole
    assert len(trace) > 0 and trace["time_s"].is_monotonic_increasing
    assert not list(run_dir.rglob(".*.tmp")) and not (run_dir / "run.lock").exists()


@pytest.mark.jsbsim
def test_a_full_disk_while_the_lock_is_made_leaves_no_lock(tmp_path, small_disk):
    from sortie.runner.record.run_lock import own_run_directory

    run_dir = small_disk / "run"
    run_dir.mkdir()
    with contextlib.suppress(OSError):  # fill the disk
        (small_disk / "fill").write_bytes(b"\0" * (16 << 20))
    with pytest.raises(OutputError, match=r"run\.lock: no space left on device"):
        with own_run_directory(run_dir):
            pass
    assert not (run_dir / "run.lock").exists()
    (small_disk / "fill").unlink()
    with own_run_directory(run_dir):  # not wedged
        assert (run_dir / "run.lock").is_file()


def test_a_lock_not_written_whole_is_removed(tmp_path, monkeypatch):
    from sortie.runner.record import run_lock

    opened = os.fdopen

    class FullFile:
        def __init__(self, fd, *args, **kwargs):
            self.file = opened(fd, *args, **kwargs)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.file.close()

        def write(self, text):
            _no_space()

    monkeypatch.setattr(run_lock.os, "fdopen", FullFile)
    with pytest.raises(OutputError, match=r"run\.lock: no space left on device; expected room for it"):
        with run_lock.own_run_directory(tmp_path):
            pass
    assert not (tmp_path / "run.lock").exists()


@pytest.mark.parametrize("text", ["", "{", "garbage", "[]", '{"pid": "x"}'])
def test_an_unreadable_lock_is_taken_over_once_it_is_old(tmp_path, text):
    from sortie.runner.record.run_lock import UNREADABLE_LOCK_STALE_S, own_run_directory

    lock = tmp_path / "run.lock"
    lock.write_text(text)
    if text in ("", "{", "garbage", "[]"):  # a lock a writer may be writing now: refused while fresh
        with pytest.raises(OutputError, match=rf"written .* s ago.*remove the lock: rm {re.escape(str(lock))}\)"):
            with own_run_directory(tmp_path):
                pass
    old_s = os.stat(lock).st_mtime - UNREADABLE_LOCK_STALE_S - 1
    os.utime(lock, (old_s, old_s))
    with own_run_directory(tmp_path):
        assert json.loads(lock.read_text())["pid"] == os.getpid()
    assert not lock.exists()


def test_a_lock_of_another_host_is_refused_with_the_command_that_clears_it(tmp_path):
    from sortie.runner.record.run_lock import own_run_directory

    lock = tmp_path / "run.lock"
    lock.write_text(json.dumps({"pid": 1, "host": "elsewhere.invalid", "started_utc": "2026-01-01T00:00:00+00:00"}))
    with pytest.raises(OutputError, match=rf"process 1 on elsewhere\.invalid.*rm {re.escape(str(lock))}\)$"):
        with own_run_directory(tmp_path):
            pass
    assert lock.exists()  # refused: not removed


# -- defects 8, 9: never through a link -----------------------------------------------------------------


@pytest.mark.jsbsim  # the scenario is planned (its model loaded) before the run directory is made
@pytest.mark.parametrize("link", ["", "stores", "baseline", "trace.parts", "plot.png", "run.json", "run.lock"])
def test_a_link_in_the_run_directory_is_refused_before_anything_is_touched(tmp_path, capsys, link):
    target = tmp_path / "target"
    target.mkdir()
    for name in ("plot.png", "modes.json", "keep.txt"):
        (target / name).write_text(name)
    (target / "stores").mkdir()
    (target / "stores" / "x").write_text("x")
    run_dir = tmp_path / "out" / "a"
    run_dir.parent.mkdir()
    if link:
        run_dir.mkdir()
    os.symlink(target, run_dir / link if link else run_dir)
    before = sorted((p.relative_to(target).as_posix(), p.read_text() if p.is_file() else "")
                    for p in target.rglob("*"))
    assert main(["run", str(scenario_file(tmp_path, "a")), "--out", str(tmp_path / "out"), "--no-plot"]) \
        == EXIT_BAD_INPUT
    line = one_error_line(capsys.readouterr().err, "run")
    link_path = run_dir / link if link else run_dir
    assert f"{link_path}: is a symbolic link (to {target}); expected a real folder or file" in line
    assert "remove the link (rm " in line
    assert sorted((p.relative_to(target).as_posix(), p.read_text() if p.is_file() else "")
                  for p in target.rglob("*")) == before


# -- defects 12-15: readers and outputs -----------------------------------------------------------------


@pytest.fixture
def flown_a(tmp_path):
    assert main(["run", str(scenario_file(tmp_path, "a")), "--out", str(tmp_path / "runs"), "--no-plot",
                 "--quiet"]) == EXIT_OK
    return tmp_path / "runs" / "a"


@pytest.mark.jsbsim
def test_view_replays_what_a_killed_run_left(flown_a, tmp_path):
    parts = flown_a / "trace.parts"
    parts.mkdir()
    (flown_a / "trace.parquet").rename(parts / "part-000001.parquet")
    record = json.loads((flown_a / "run.json").read_text())
    record.update(status="running", end_time_s=None)
    (flown_a / "run.json").write_text(json.dumps(record))
    assert read_run_record(flown_a).status == "killed"
    rrd = tmp_path / "a.rrd"
    assert main(["view", str(flown_a), "--rrd", str(rrd)]) == EXIT_OK
    assert rrd.stat().st_size > 0


@pytest.mark.jsbsim
@pytest.mark.parametrize("value", ["soon", True, [1], {}, "nan"])
def test_view_of_a_run_json_whose_end_time_is_not_a_number_is_one_line(flown_a, tmp_path, capsys, value):
    record = json.loads((flown_a / "run.json").read_text())
    record["end_time_s"] = value
    (flown_a / "run.json").write_text(json.dumps(record))
    assert main(["view", str(flown_a), "--rrd", str(tmp_path / "a.rrd")]) == EXIT_BAD_INPUT
    assert "run.json: end_time_s: value " in one_error_line(capsys.readouterr().err, "view")


@pytest.mark.parametrize("several", [False, True], ids=["one file, --rrd a folder", "several, --rrd a file"])
def test_rrd_of_the_wrong_kind_is_refused_before_flying(tmp_path, capsys, several):
    files = [scenario_file(tmp_path, "a")] + ([scenario_file(tmp_path, "c")] if several else [])
    rrd = tmp_path / "x.rrd"
    if several:
        rrd.write_text("")
    else:
        rrd.mkdir()
    assert main(["run", *map(str, files), "--rrd", str(rrd), "--out", str(tmp_path / "out")]) == EXIT_BAD_INPUT
    line = one_error_line(capsys.readouterr().err, "run")
    assert f"--rrd: value {rrd}: is a {'file' if several else 'folder'}; expected" in line
    assert not (tmp_path / "out").exists()


def test_a_display_that_does_not_answer_means_serving(monkeypatch):
    from sortie.runner.viz import rerun_sink

    assert rerun_sink.rerun_executable() is not None  # else display_available() is False for that reason
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    for garbage in ("garbage:99", ":65000", "nonsense", "localhost:99999999999"):
        monkeypatch.setenv("DISPLAY", garbage)
        assert not rerun_sink.display_available(), garbage
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as server:  # an X server's abstract socket
        number = 60000 + os.getpid() % 5000
        server.bind(f"\0/tmp/.X11-unix/X{number}")
        server.listen()
        monkeypatch.setenv("DISPLAY", f":{number}.0")
        assert rerun_sink.display_available()


def test_a_viewer_that_went_away_is_said_not_raised(tmp_path):
    from sortie.runner.viz.rerun_sink import RerunSink

    said = []
    sink = RerunSink("a", rrd_path=tmp_path / "a.rrd", log=said.append)

    def severed(*args, **kwargs):
        raise RuntimeError("gRPC connection severed: Failed to send messages")

    sink.rec.flush = severed
    sink.stop_serving()
    assert said and "went away (gRPC connection severed" in said[0]


# -- found by the fuzz families (tests/test_fuzz_inputs.py): links, locks, disk ---------------------------


def test_a_lock_naming_a_pid_no_process_can_have_is_stale(tmp_path):
    from sortie.runner.record.run_lock import own_run_directory

    (tmp_path / "run.lock").write_text(json.dumps({"pid": 2**40, "host": socket.gethostname()}))
    with own_run_directory(tmp_path):  # was: OverflowError from os.kill
        assert json.loads((tmp_path / "run.lock").read_text())["pid"] == os.getpid()


@pytest.mark.parametrize(("name", "kind"), [("trace.parquet", "folder"), ("run.json", "folder"),
                                            ("trace.parts", "file"), ("stores", "file"), ("run.lock", "folder")])
def test_a_run_path_of_the_wrong_kind_is_one_line(tmp_path, name, kind):
    from sortie.runner.record.run_directory import clear_run_directory, make_run_dir

    path = tmp_path / name
    path.mkdir() if kind == "folder" else path.write_text("mine")
    for call in (make_run_dir, clear_run_directory):  # was: IsADirectoryError, or a file trace.parts silently kept
        with pytest.raises(OutputError, match=rf"{re.escape(str(path))}: is a {kind}, not what a run leaves there"):
            call(tmp_path)
    assert path.exists()


SIGTERM_WHILE_READING = """
import os, signal, sys
import sortie.project
from sortie.runner.cli import main
def terminated(path):  # SIGTERM while the files are read, before any flight
    os.kill(os.getpid(), signal.SIGTERM)
    return path
sortie.project.resolve_file = terminated
sys.exit(main(sys.argv[1:]))
"""


def test_sigterm_before_anything_flies_is_one_line_naming_it(tmp_path):
    done = subprocess.run([sys.executable, "-c", SIGTERM_WHILE_READING, "run", str(scenario_file(tmp_path, "a")),
                           "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=600)
    assert done.returncode == EXIT_INTERRUPTED, done.stderr  # was: killed by SIGTERM, nothing said
    assert one_error_line(done.stderr, "run") == "sortie run: interrupted: SIGTERM; what was written so far is kept"
    assert not (tmp_path / "out").exists()


def test_a_stale_lock_replaced_by_a_run_meanwhile_is_not_removed(tmp_path, monkeypatch):
    from sortie.runner.record import run_lock

    lock = tmp_path / "run.lock"
    lock.write_text(json.dumps({"pid": 2**40, "host": socket.gethostname()}))  # stale
    judge = run_lock._lock_holder
    fresh = json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "started_utc": "now"})

    def judged_then_replaced(run_dir):  # another run takes the stale lock over between the verdict and the unlink
        verdict = judge(run_dir)
        if verdict is None and "now" not in lock.read_text():
            replacement = tmp_path / "other.lock"
            replacement.write_text(fresh)
            replacement.replace(lock)
        return verdict

    monkeypatch.setattr(run_lock, "_lock_holder", judged_then_replaced)
    with pytest.raises(OutputError, match="in use by another run"):
        with run_lock.own_run_directory(tmp_path):
            pass
    assert lock.read_text() == fresh  # the other run's lock is kept


def _ignore_sighup() -> None:  # what nohup does
    signal.signal(signal.SIGHUP, signal.SIG_IGN)


def _default_sighup() -> None:  # a terminal's child, even when this suite itself runs under nohup
    signal.signal(signal.SIGHUP, signal.SIG_DFL)


@pytest.mark.jsbsim
@pytest.mark.parametrize("nohup", [False, True], ids=["terminal closed", "under nohup"])
def test_a_closed_terminal_ends_the_run_cleanly_unless_nohup(tmp_path, wait_for_trace_chunks, nohup):
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-m", "sortie", "run", str(scenario_file(tmp_path, "b", LONG_S)),
                                "--out", str(out), "--no-plot", "--quiet"], stderr=subprocess.PIPE, text=True,
                               preexec_fn=_ignore_sighup if nohup else _default_sighup)
    wait_for_trace_chunks(process, out / "b" / "trace.parts", 1)
    process.send_signal(signal.SIGHUP)
    if nohup:  # ignored, as nohup asks: the run goes on (more chunks come), and SIGINT still stops it
        wait_for_trace_chunks(process, out / "b" / "trace.parts", 3)
        process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=600)
    assert process.returncode == EXIT_INTERRUPTED, stderr  # was: killed by SIGHUP, run.json left "running"
    assert read_run_record(out / "b").status == "interrupted" and not (out / "b" / "run.lock").exists()
