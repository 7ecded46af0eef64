"""Safe with any input: names stay inside --out, bad input is one line on stderr with exit 2 (docs/errors.md)."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sortie.errors import AnalysisError, OutputError, ScenarioError, SweepError
from sortie.io import child_path, write_json
from sortie.provenance import Provenance
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_OK
from sortie.runner.record import references
from sortie.runner.record.references import META_NAME, TRACE_NAME, ReferenceMeta, read_reference, write_reference
from sortie.runner.record.run_record import RunRecord
from sortie.runner.scenario.parse import parse_scenario
from sortie.schema import FOLDER_NAME_MAX_CHARS

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = """\
[scenario]
name = {name}
description = ""
aircraft = "{aircraft}"
duration_s = 1.0

[initial]
altitude_ft = 5000.0
airspeed_kts = 100.0
"""
UNSAFE_NAMES = ["../..", "..", ".", "/abs/dir", "a/b", "a\\\\b", "a\nb", "x" * 100_000, "a\0b", "x[/bold]y",
                "-rf", " lead", "", "é"]


def scenario_text(name: str, aircraft: str = "c172p") -> str:
    return SCENARIO.format(name=json.dumps(name), aircraft=aircraft)


def one_error_line(err: str, command: str) -> str:
    """The stderr of a failed command: exactly one line ``sortie COMMAND: error: ...``, no traceback."""
    lines = err.strip().splitlines()
    assert "Traceback" not in err
    assert len(lines) == 1, err
    assert lines[0].startswith(f"sortie {command}: error: "), err
    return lines[0]


# -- defect 1: names are single folder names --------------------------------------------------


@pytest.mark.parametrize("name", UNSAFE_NAMES, ids=lambda n: repr(n[:12]))
def test_a_scenario_name_that_is_not_one_folder_name_is_rejected(name):
    with pytest.raises(ScenarioError, match=r"^<string>: scenario\.name: value .* (is not a folder name|is too long|is empty)"):
        parse_scenario(scenario_text(name))


def test_a_folder_name_of_the_longest_length_is_accepted():
    assert parse_scenario(scenario_text("a" * FOLDER_NAME_MAX_CHARS)).name == "a" * FOLDER_NAME_MAX_CHARS


@pytest.mark.parametrize("name", ["../escaped", "/tmp/x", ".", "a/b", "a\0b", "x" * 300])
def test_child_path_never_leaves_its_parent(tmp_path, name):
    with pytest.raises(OutputError, match="scenario name"):
        child_path(tmp_path, name, "scenario name")
    assert child_path(tmp_path, "ok-1.2_x", "scenario name") == tmp_path / "ok-1.2_x"


def _meta(name: str) -> ReferenceMeta:
    return ReferenceMeta(scenario=name, origin="imported", provenance=Provenance.capture(with_jsbsim=False),
                         signals=("a",), samples=3, start_s=0.0, end_s=2.0)


TRACE = pd.DataFrame({"time_s": [0.0, 1.0, 2.0], "a": [1.0, 2.0, 3.0]})


def test_a_reference_is_never_written_outside_the_store(tmp_path):
    store = tmp_path / "refs"
    for name in ("../escaped-ref", "/abs", ".."):
        with pytest.raises(OutputError):
            write_reference(store, TRACE, _meta(name))
    assert not any(tmp_path.rglob("*.parquet"))
    with pytest.raises(OutputError):
        read_reference(store, "../refs")


def test_a_reference_is_replaced_whole(tmp_path):
    folder = write_reference(tmp_path, TRACE, _meta("r"))
    (folder / "obtained.parquet").write_bytes(b"stale")
    write_reference(tmp_path, TRACE.assign(a=[4.0, 5.0, 6.0]), _meta("r"))
    assert sorted(p.name for p in folder.iterdir()) == [META_NAME, TRACE_NAME]
    assert read_reference(tmp_path, "r").trace["a"].tolist() == [4.0, 5.0, 6.0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]  # no staging folder left


def test_an_update_that_fails_leaves_the_old_reference(tmp_path, monkeypatch):
    write_reference(tmp_path, TRACE, _meta("r"))

    def broken(path, value):
        raise KeyboardInterrupt

    monkeypatch.setattr(references, "write_json", broken)
    with pytest.raises(KeyboardInterrupt):
        write_reference(tmp_path, TRACE.assign(a=[7.0, 8.0, 9.0]), _meta("r"))
    monkeypatch.setattr(references, "write_json", write_json)
    assert read_reference(tmp_path, "r").trace["a"].tolist() == [1.0, 2.0, 3.0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]



def test_a_reference_that_is_a_link_is_refused_not_swapped_for_a_local_copy(tmp_path):
    """A reference shared by a link (references/r -> elsewhere): an update would have put a local folder
    in its place, left the shared one stale and the link behind as .r.old."""
    shared = write_reference(tmp_path / "shared", TRACE, _meta("r"))
    store = tmp_path / "refs"
    store.mkdir()
    (store / "r").symlink_to(shared, target_is_directory=True)
    with pytest.raises(OutputError, match=r"refs/r: is a symbolic link \(to .*shared/r\).*update the reference where the link points"):
        write_reference(store, TRACE.assign(a=[4.0, 5.0, 6.0]), _meta("r"))
    assert sorted(p.name for p in store.iterdir()) == ["r"] and (store / "r").is_symlink()
    assert read_reference(tmp_path / "shared", "r").trace["a"].tolist() == [1.0, 2.0, 3.0]

@pytest.mark.jsbsim
def test_the_run_table_keeps_brackets_as_text(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(scenario_text("short"))
    assert main(["run", str(path), "--out", str(tmp_path / "runs")]) == EXIT_OK
    out = capsys.readouterr().out
    assert out.count("[s]") == 2  # sim time [s], wall time [s] (folded across lines in 80 columns)


def test_markup_in_a_check_summary_is_escaped(capsys):
    from sortie.analysis.regression import RegressionReport
    from sortie.runner.cli.check import _print_summary
    from sortie.runner.studies.check import CheckResult

    report = RegressionReport(scenario="x[/bold]y", passed=True, rows=(), missing_signals=(), extra_signals=(),
                              duration_mismatch=None, provenance_flags=("[red]flag[/red]",))
    _print_summary([CheckResult("x[/bold]y", report, None, None, None, (), 0.0)], verbose=False)
    out = capsys.readouterr().out
    assert "x[/bold]y" in out and "[red]flag[/red]" in out


# -- defect 2: one line and exit 2, never a traceback -----------------------------------------


def _run_dir(tmp_path: Path, trace_bytes: bytes | None = None, trace: pd.DataFrame | None = None) -> Path:
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    RunRecord("s", None, {}, "", "c172p", "c172p.xml", Provenance.capture(with_jsbsim=False),
              status="completed").write(run_dir)
    if trace is not None:
        trace.to_parquet(run_dir / TRACE_NAME, index=False)
    else:
        (run_dir / TRACE_NAME).write_bytes(trace_bytes)
    return run_dir


GOOD = pd.DataFrame({"time_s": np.arange(0.0, 10.0, 0.1), "aero/alpha-deg": np.ones(100)})
BAD_TRACES = {
    "empty": b"",
    "garbage": b"not parquet at all",
    "truncated": GOOD.to_parquet(index=False)[:-40],
}


@pytest.mark.parametrize("kind", list(BAD_TRACES))
@pytest.mark.parametrize("command", ["modes", "view"])
def test_a_corrupt_trace_is_one_line(tmp_path, capsys, kind, command):
    run_dir = _run_dir(tmp_path, BAD_TRACES[kind])
    argv = [command, str(run_dir)] + (["--rrd", str(tmp_path / "x.rrd")] if command == "view" else ["--no-linearize"])
    assert main(argv) == EXIT_BAD_INPUT
    line = one_error_line(capsys.readouterr().err, command)
    assert "trace.parquet: not a readable Parquet trace" in line


@pytest.mark.parametrize("trace, message", [
    (GOOD.iloc[:0], "trace has 0 samples"),
    (GOOD.assign(extra="text"), "column 'extra': values of type "),
    (GOOD[["aero/alpha-deg", "time_s"]], "first column 'aero/alpha-deg' is not the time"),
], ids=["zero-rows", "string-column", "no-time-first"])
def test_a_trace_that_is_not_one_is_one_line_in_modes(tmp_path, capsys, trace, message):
    assert main(["modes", str(_run_dir(tmp_path, trace=trace)), "--no-linearize"]) == EXIT_BAD_INPUT
    assert message in one_error_line(capsys.readouterr().err, "modes")


def test_a_corrupt_or_textual_reference_is_an_analysis_error(tmp_path):
    folder = write_reference(tmp_path, TRACE, _meta("r"))
    (folder / TRACE_NAME).write_bytes(b"PAR1 broken")
    with pytest.raises(AnalysisError, match=r"r/trace\.parquet: not a readable Parquet reference trace"):
        read_reference(tmp_path, "r")
    TRACE.assign(a=["x", "y", "z"]).to_parquet(folder / TRACE_NAME, index=False)
    with pytest.raises(AnalysisError, match=r"column 'a': values of type \w+ are not numbers"):
        read_reference(tmp_path, "r")


@pytest.mark.parametrize("edit, match", [
    (dict(scenario=5), r"scenario: value 5 is not a string"),
    (dict(aircraft=["f18"]), r"aircraft: value \['f18'\] is not a string"),
    (dict(stop_reason=3.5), r"stop_reason: value 3.5 is not a string"),
    (dict(import_mapping="cols"), r"import_mapping: value 'cols' is not a table"),
    (dict(samples="3"), r"samples: value '3' is not an integer"),
], ids=["scenario", "aircraft", "stop_reason", "import_mapping", "samples"])
def test_meta_json_of_the_wrong_types_is_an_analysis_error(tmp_path, edit, match):
    folder = write_reference(tmp_path, TRACE, _meta("r"))
    data = json.loads((folder / META_NAME).read_text())
    (folder / META_NAME).write_text(json.dumps({**data, **edit}))
    with pytest.raises(AnalysisError, match=match):
        read_reference(tmp_path, "r")


@pytest.mark.parametrize("tail", [
    "\n[" + ".".join(["a"] * 5000) + "]\nb = 1\n",
    "\n" + ".".join(["a"] * 5000) + " = 1\n",
    "\nz = " + "[" * 5000 + "]" * 5000 + "\n",
], ids=["dotted-table", "dotted-key", "nested-array"])
def test_deeply_nested_toml_is_a_scenario_error(tail):
    with pytest.raises(ScenarioError, match="^<string>: "):
        parse_scenario(scenario_text("deep") + tail)


@pytest.mark.parametrize("argv, option", [
    (["static-margin", "--margins", "-0.5"], "--margins"),
    (["static-margin", "--margins", "5"], "--margins"),
    (["steady-roll", "pss", "--p-max", "-1"], "--p-max"),
    (["bifurcation-example", "--c1", "nan"], "--c1"),
    (["run", "x.toml", "--port", "70000"], "--port"),
    (["run", "x.toml", "--port", "-1"], "--port"),
    (["view", "x", "--port", "0"], "--port"),
    (["trim", "f18", "--mach", "nan", "--altitude-ft", "0"], "--mach"),
    (["trim", "f18", "--mach", "0.5", "--altitude-ft", "inf"], "--altitude-ft"),
    (["quartic", "1", "2", "3"], "C"),
], ids=lambda v: " ".join(v) if isinstance(v, list) else v)
def test_a_bad_option_value_is_an_argparse_error(capsys, argv, option):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "Traceback" not in err and option in err.splitlines()[-1]


def test_quartic_help_prints(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["quartic", "--help"])
    assert exit_info.value.code == 0
    assert "C4 C3 C2 C1 C0" in capsys.readouterr().out


@pytest.mark.parametrize("option", ["--out", "--rrd"])
def test_an_output_under_a_file_is_refused_before_flying(tmp_path, capsys, option):
    blocker = tmp_path / "afile"
    blocker.write_text("")
    target = blocker if option == "--out" else blocker / "x.rrd"
    with pytest.raises(SystemExit) as exit_info:
        main(["run", str(ROOT / "scenarios" / "c172p-elevator-pulse.toml"), option, str(target)])
    assert exit_info.value.code == EXIT_BAD_INPUT
    assert f"argument {option}: value" in capsys.readouterr().err
    assert blocker.read_text() == ""


@pytest.mark.parametrize("argv", [
    ["check", "x", "--junit", "{blocker}/j.xml"],
    ["view", "x", "--rrd", "{blocker}/x.rrd"],
    ["sweep", "x", "--out", "{blocker}"],
    ["smd", "--out", "{blocker}"],
    ["static-margin", "--out", "{blocker}/sub"],
], ids=lambda v: v[0])
def test_every_output_option_is_checked(tmp_path, capsys, argv):
    blocker = tmp_path / "afile"
    blocker.write_text("")
    with pytest.raises(SystemExit) as exit_info:
        main([a.format(blocker=blocker) for a in argv])
    assert exit_info.value.code == EXIT_BAD_INPUT
    assert "is a file, not a folder" in capsys.readouterr().err


def test_an_unreachable_dask_scheduler_fails_fast():
    from sortie.runner.studies.sweep_executors import connect_dask

    timeout_s = 240.0  # the refused port must end the wait, not the timeout (it waited 32 s for a 10-s one)
    started = time.perf_counter()
    with pytest.raises(SweepError, match=r"^--dask: value 'tcp://127.0.0.1:1': no Dask scheduler answered"):
        connect_dask("tcp://127.0.0.1:1", timeout_s=timeout_s)
    assert time.perf_counter() - started < timeout_s / 2  # far from the bound even on a loaded machine


# -- the rule, enforced in main -----------------------------------------------------------------


def _handler_raising(exc: BaseException):
    def handler(args):
        raise exc
    return handler


@pytest.mark.parametrize("exc, status, text", [
    (KeyboardInterrupt(), EXIT_INTERRUPTED, "sortie validate: interrupted"),
    (NotADirectoryError(20, "Not a directory", "runs/x"), EXIT_BAD_INPUT,
     "sortie validate: error: NotADirectoryError: runs/x: Not a directory"),
    (ValueError("embedded null byte"), EXIT_BAD_INPUT, "sortie validate: error: ValueError: embedded null byte"),
    (ScenarioError("f.toml: a: value 1 is bad;\nexpected 2"), EXIT_BAD_INPUT, "sortie validate: error: f.toml: a: value 1 is bad; expected 2"),
], ids=["ctrl-c", "os-error", "value-error", "multi-line"])
def test_main_turns_what_reaches_it_into_one_line(monkeypatch, capsys, exc, status, text):
    from sortie.runner.cli import validate

    monkeypatch.setattr(validate, "_validate", _handler_raising(exc))
    assert main(["validate", "x.toml"]) == status
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [err.strip()] and err.startswith(text), err


def test_debug_shows_the_traceback(monkeypatch):
    from sortie.runner.cli import validate

    monkeypatch.setattr(validate, "_validate", _handler_raising(ValueError("boom")))
    with pytest.raises(ValueError, match="boom"):
        main(["validate", "x.toml", "--debug"])


# -- defect 7 -------------------------------------------------------------------------------------


def test_validate_names_the_file_once_and_the_aircraft_key(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(scenario_text("s", aircraft="f81"))
    assert main(["validate", str(path)]) == EXIT_BAD_INPUT
    line = one_error_line(capsys.readouterr().err, "validate")
    assert line.count(str(path)) == 1
    assert line.startswith(f"sortie validate: error: {path}: scenario.aircraft: aircraft 'f81' not found")


def test_nothing_is_written_outside_out_by_a_bad_name(tmp_path):
    out = tmp_path / "out"
    path = tmp_path / "s.toml"
    path.write_text(scenario_text("../.."))
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["run", str(path), "--out", str(out)]) == EXIT_BAD_INPUT
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert not out.exists()


# -- defect 3: upper bounds ---------------------------------------------------------------------


@pytest.mark.parametrize("extra, where", [
    ("duration_s = 1e12", "scenario.duration_s"),
    ("duration_s = 1.0\nrate_hz = 1e12", "scenario.rate_hz"),
    ("duration_s = 1.0\nrate_hz = 1e-300", "scenario.rate_hz"),
], ids=["duration", "rate", "tiny-rate"])
def test_a_run_that_would_never_end_is_rejected(extra, where):
    text = scenario_text("long").replace("duration_s = 1.0", extra)
    with pytest.raises(ScenarioError, match=rf"^<string>: {re.escape(where)}: value "):
        parse_scenario(text)


def test_the_step_limit_names_its_variable_and_can_be_raised(monkeypatch):
    text = scenario_text("long").replace("duration_s = 1.0", "duration_s = 1e5")
    with pytest.raises(ScenarioError, match=r"1\.2e\+07 integration steps .* over the limit of 1e\+07 \(set SORTIE_MAX_STEPS"):
        parse_scenario(text)
    monkeypatch.setenv("SORTIE_MAX_STEPS", "1e8")
    monkeypatch.setenv("SORTIE_MAX_LOG_SAMPLES", "1e8")
    assert parse_scenario(text).duration_s == 1e5


def test_a_long_log_is_rejected_at_the_log_rate():
    text = scenario_text("long").replace("duration_s = 1.0", "duration_s = 60000.0\nrate_hz = 100.0") + "\n[log]\nrate_hz = 100.0\n"
    with pytest.raises(ScenarioError, match=r"log\.rate_hz: value 100\.0 makes 6e\+06 logged samples"):
        parse_scenario(text)


def test_a_sweep_with_too_many_cases_is_rejected_before_allocating(tmp_path):
    from sortie.runner.studies.sweep_file import parse_sweep

    base = tmp_path / "s.toml"
    base.write_text(scenario_text("s"))
    random = f'[sweep]\nname = "r"\nscenario = "{base}"\nmode = "random"\nseed = 1\ncases = 1000000000000\n\n' \
             '[parameters]\n"initial.altitude_ft" = {uniform = [1000.0, 2000.0]}\n'
    with pytest.raises(SweepError, match=r"sweep\.cases: value 1000000000000 makes 1e\+12 sweep cases.*SORTIE_MAX_SWEEP_CASES"):
        parse_sweep(random, "<r>", tmp_path / "r.toml")
    values = ", ".join(str(float(v)) for v in range(1000))
    grid = f'[sweep]\nname = "g"\nscenario = "{base}"\n\n[parameters]\n"initial.altitude_ft" = [{values}]\n' \
           f'"initial.airspeed_kts" = [{values}]\n'
    with pytest.raises(SweepError, match=r"parameters: value 'grid of 1000000 cases' makes 1e\+06 sweep cases"):
        parse_sweep(grid, "<g>", tmp_path / "g.toml")


def test_a_script_that_would_never_end_is_rejected(tmp_path):
    from sortie.runner.flight.runscript import load_script_info

    script = tmp_path / "long.xml"
    script.write_text('<runscript><use aircraft="c172p" initialize="reset00"/><run start="0" end="1e12" dt="0.01"/>'
                      '</runscript>')
    with pytest.raises(ScenarioError, match=r"<run> end: value '1e12' .* over the limit of 1e\+07 \(set SORTIE_MAX_STEPS"):
        load_script_info(script)


# -- defects 4 and 5: one run per run directory; a killed run is reported as killed -----------


def _dead_pid() -> int:
    process = subprocess.Popen([sys.executable, "-c", "pass"])
    process.wait()
    return process.pid


@pytest.mark.jsbsim
def test_a_second_run_into_a_busy_run_directory_is_refused(tmp_path):
    from sortie.runner.record.run_lock import own_run_directory
    from sortie.runner.run import run_scenario

    scenario = parse_scenario(scenario_text("busy"))
    run_dir = tmp_path / "busy"
    run_dir.mkdir()
    (run_dir / "trace.parquet").write_bytes(b"the first run's")
    with own_run_directory(run_dir):
        with pytest.raises(OutputError, match=rf"busy: in use by another run \(process {os.getpid()} on "):
            run_scenario(scenario, tmp_path)
        assert (run_dir / "trace.parquet").read_bytes() == b"the first run's"  # nothing of the first run touched
    assert not (run_dir / "run.lock").exists()


@pytest.mark.jsbsim
def test_a_stale_lock_is_taken_over(tmp_path):
    from sortie.runner.run import run_scenario

    run_dir = tmp_path / "stale"
    run_dir.mkdir()
    (run_dir / "run.lock").write_text(json.dumps({"pid": _dead_pid(), "host": socket.gethostname(),
                                                  "started_utc": "2026-01-01T00:00:00+00:00"}))
    result = run_scenario(parse_scenario(scenario_text("stale")), tmp_path)
    assert result.record.status == "completed"
    assert not (run_dir / "run.lock").exists()


def test_a_record_left_running_by_a_dead_process_reads_as_killed(tmp_path):
    from sortie.runner.record.run_record import read_run_record

    RunRecord("s", None, {}, "", "c172p", "c172p.xml", Provenance.capture(with_jsbsim=False),
              status="running").write(tmp_path)
    assert read_run_record(tmp_path).status == "killed"
    (tmp_path / "run.lock").write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname()}))
    assert read_run_record(tmp_path).status == "running"  # its owner is alive: still flying
    (tmp_path / "run.lock").write_text(json.dumps({"pid": _dead_pid(), "host": socket.gethostname()}))
    record = read_run_record(tmp_path)
    assert record.status == "killed" and "SIGKILL" in record.stop_reason


@pytest.mark.jsbsim
def test_a_sigkilled_run_is_read_as_killed_with_its_trace(tmp_path, wait_for_trace_chunks):
    from sortie.runner.record.run_record import read_run_record
    from sortie.runner.record.trace_writer import read_trace

    path = tmp_path / "long.toml"
    path.write_text(scenario_text("long").replace("duration_s = 1.0", "duration_s = 5000.0"))
    process = subprocess.Popen([sys.executable, "-m", "sortie", "run", str(path), "--out", str(tmp_path), "--quiet"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_for_trace_chunks(process, tmp_path / "long" / "trace.parts", 1)
    process.send_signal(signal.SIGKILL)
    process.wait()
    record = read_run_record(tmp_path / "long")
    assert record.status == "killed"
    trace = read_trace(tmp_path / "long")
    assert len(trace) > 0 and trace["time_s"].iloc[-1] > 0


# -- defect 6: --live with the port taken -----------------------------------------------------------


def test_live_with_a_taken_port_fails_before_flying(tmp_path, capsys, monkeypatch):
    from sortie.runner.viz import rerun_sink

    monkeypatch.setattr(rerun_sink, "display_available", lambda: False)
    path = tmp_path / "s.toml"
    path.write_text(scenario_text("s"))
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["run", str(path), "--live", "--port", str(port), "--out", str(tmp_path / "out")]) == EXIT_BAD_INPUT
    line = one_error_line(capsys.readouterr().err, "run")
    assert f"--port: value {port}: 127.0.0.1:{port} is taken" in line and "expected a free port, e.g. --port" in line
    assert not (tmp_path / "out").exists()


# -- defect 7 (the rest) ----------------------------------------------------------------------------


def test_a_fifo_given_as_a_scenario_file_is_refused_at_once(tmp_path, capsys):
    fifo = tmp_path / "s.toml"
    os.mkfifo(fifo)
    started = time.perf_counter()
    assert main(["validate", str(fifo)]) == EXIT_BAD_INPUT
    assert time.perf_counter() - started < 60  # a guard against the hang (a FIFO without a writer blocks for ever)
    assert "cannot read the scenario file: it is not a regular file (a FIFO, socket or device); expected a scenario file" in capsys.readouterr().err


def test_a_byte_order_mark_gets_a_hint(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("\ufeff" + scenario_text("s"), encoding="utf-8")
    from sortie.runner.scenario.parse import load_scenario

    with pytest.raises(ScenarioError, match="byte-order mark .* save it as UTF-8 without BOM"):
        load_scenario(path)


@pytest.mark.jsbsim
def test_quiet_still_says_why_a_run_failed(tmp_path, capsys, monkeypatch):
    from sortie.runner import run as run_module

    def broken(*args, **kwargs):
        raise RuntimeError("the step loop broke")

    monkeypatch.setattr(run_module, "fly_scenario", broken)
    path = tmp_path / "s.toml"
    path.write_text(scenario_text("s"))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == EXIT_FAILURE
    assert "sortie run: s: failed: error: RuntimeError: the step loop broke" in capsys.readouterr().err


@pytest.mark.jsbsim
def test_validate_rejects_a_script_setting_an_unknown_property(tmp_path, capsys):
    from sortie.runner.flight.fdm import JSBSIM_ROOT

    text = (JSBSIM_ROOT / "scripts" / "c1722.xml").read_text()
    assert 'name="fcs/throttle-cmd-norm"' in text
    bad = tmp_path / "c1722bad.xml"
    bad.write_text(text.replace('name="fcs/throttle-cmd-norm"', 'name="fcs/throttle-cmd-nrom"', 1))
    assert main(["validate", str(bad)]) == EXIT_BAD_INPUT
    assert "<set name='fcs/throttle-cmd-nrom'>: no such property" in one_error_line(capsys.readouterr().err, "validate")


@pytest.mark.jsbsim
def test_ctrl_c_while_the_plot_is_drawn_is_one_line_and_keeps_the_run(tmp_path, capsys, monkeypatch):
    from sortie.runner.record.run_record import read_run_record
    from sortie.runner.viz import plots

    def interrupted_plot(path, title, png_path, events):
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "plot_trace_file", interrupted_plot)
    path = tmp_path / "s.toml"
    path.write_text(scenario_text("s"))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == EXIT_INTERRUPTED
    out, err = capsys.readouterr()
    assert err.strip() == ("sortie run: interrupted: 1 of 1 runs finished (s); "
                           "s: flown, interrupted while its plots and figures were made")
    assert re.search(r"^s +completed +end time", out, re.MULTILINE)  # the table says it finished
    assert read_run_record(tmp_path / "out" / "s").status == "completed"
    assert not (tmp_path / "out" / "s" / "run.lock").exists()  # the lock is released on the way out


def test_a_sweep_name_leaves_room_for_its_case_numbers(tmp_path):
    from sortie.runner.studies.sweep_file import parse_sweep

    base = tmp_path / "s.toml"
    base.write_text(scenario_text("s"))
    for length, ok in ((92, True), (93, False)):
        text = f'[sweep]\nname = "{"s" * length}"\nscenario = "{base}"\n\n[parameters]\n"initial.altitude_ft" = [1000.0]\n'
        if ok:
            (case,) = parse_sweep(text, "<s>", tmp_path / "w.toml").cases()
            assert child_path(tmp_path, case.name, "case name").name == "s" * 92 + "-0000"
        else:
            with pytest.raises(SweepError, match=r"sweep\.name: value 's+\.\.\. is too long \(93 characters\); expected at most 92"):
                parse_sweep(text, "<s>", tmp_path / "w.toml")
