"""What sortie writes is self-describing and pure: Parquet metadata, run.json's format, umask,
reruns, --json on stdout only, plain tables off a terminal, JUnit errors and times."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from sortie.provenance import Provenance
from sortie.runner.cli import main
from sortie.runner.pipeline import RUN_STEPS
from sortie.runner.record.run_record import RUN_RECORD_FORMAT, RunRecord, read_run_record
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import load_scenario, parse_scenario
from sortie.trace import UNIT_SYMBOLS

ROOT = Path(__file__).resolve().parents[2]
PULSE = ROOT / "scenarios" / "f18-elevator-pulse.toml"
STEP = ROOT / "scenarios" / "f18-elevator-step.toml"

pytestmark = pytest.mark.jsbsim  # most fly the pulse (the module's run is shared)


@pytest.fixture(scope="module")
def pulse_run(tmp_path_factory):
    """The F-18 pulse flown once under umask 027 (a run takes about a second)."""
    out = tmp_path_factory.mktemp("runs")
    previous = os.umask(0o027)
    try:
        result = run_scenario(load_scenario(PULSE), out, after=RUN_STEPS)
    finally:
        os.umask(previous)
    return result


def test_run_files_honour_the_umask(pulse_run):
    modes = {path.name: path.stat().st_mode & 0o777 for path in pulse_run.run_dir.iterdir() if path.is_file()}
    assert set(modes) >= {"trace.parquet", "run.json", "plot.png"}
    assert set(modes.values()) == {0o640}, modes  # not mkstemp's 0600, not a fixed 0644


def test_the_trace_carries_units_descriptions_and_provenance(pulse_run):
    schema = pq.read_schema(pulse_run.run_dir / "trace.parquet")
    record = json.loads((pulse_run.run_dir / "run.json").read_text())
    metadata = {k.decode(): v.decode() for k, v in schema.metadata.items()}
    provenance = record["provenance"]
    assert metadata["scenario_hash"] == provenance["scenario_hash"] and len(metadata["scenario_hash"]) == 64
    assert metadata["model_hash"] == provenance["model_hash"] and len(metadata["model_hash"]) == 64
    assert metadata["jsbsim_version"] == provenance["jsbsim_version"] and metadata["sortie_version"]
    assert metadata["scenario"] == "f18-elevator-pulse" and metadata["aircraft"] == "f18"
    fields = {field.name: {k.decode(): v.decode() for k, v in field.metadata.items()} for field in schema}
    assert fields["time_s"] == {"unit": "s", "description": "simulation time"}
    assert fields["aero/alpha-deg"]["unit"] == "deg" and "angle" in fields["aero/alpha-deg"]["description"]
    assert fields["velocities/q-rad_sec"]["unit"] == "rad/s"
    assert fields["velocities/vt-fps"]["unit"] == "ft/s"
    assert fields["velocities/mach"]["unit"] == "1"
    allowed = {"s", "1", *UNIT_SYMBOLS.values()}
    assert all(meta["unit"] in allowed and meta["description"] for meta in fields.values()), fields


def _types(value, path="", found=None):
    """Key path -> the JSON types seen there (null apart)."""
    found = {} if found is None else found
    if isinstance(value, dict):
        for key, item in value.items():
            _types(item, f"{path}.{key}", found)
    elif isinstance(value, list):
        for item in value:
            _types(item, f"{path}[]", found)
    elif value is not None:
        kind = "number" if isinstance(value, (int, float)) and not isinstance(value, bool) else type(value).__name__
        found.setdefault(path, set()).add(kind)
    return found


def test_run_json_has_a_format_version_and_one_type_per_field(pulse_run, tmp_path):
    step = run_scenario(parse_scenario(STEP.read_text().replace("duration_s = 500.0", "duration_s = 20.0"),
                                       str(STEP)), tmp_path)
    records = [json.loads((r.run_dir / "run.json").read_text()) for r in (pulse_run, step)]
    assert [r["format_version"] for r in records] == [RUN_RECORD_FORMAT, RUN_RECORD_FORMAT] == [1, 1]
    assert records[1]["scenario"]["inputs"][0]["duration_s"] is None  # a step without an end: null, not "inf"
    assert records[0]["scenario"]["inputs"][0]["duration_s"] == 2.0
    seen: dict[str, set] = {}
    for record in records:
        for path, kinds in _types(record).items():
            seen.setdefault(path, set()).update(kinds)
    assert {path: kinds for path, kinds in seen.items() if len(kinds) > 1} == {}


def test_a_run_record_of_a_newer_format_is_refused(tmp_path):
    (tmp_path / "run.json").write_text(json.dumps({"format_version": RUN_RECORD_FORMAT + 1}))
    with pytest.raises(ValueError, match=r"run\.json: format_version: value 2 is not a run record format"):
        read_run_record(tmp_path)
    record = RunRecord("s", None, {}, "", "c172p", "c172p.xml", Provenance.capture(with_jsbsim=False),
                       status="completed")
    before_versions = {key: value for key, value in record.to_dict().items() if key != "format_version"}
    (tmp_path / "run.json").write_text(json.dumps(before_versions))  # before versions: read as it is
    assert read_run_record(tmp_path) == record


def test_a_rerun_clears_the_previous_runs_modes(pulse_run, tmp_path):
    run_dir = tmp_path / pulse_run.run_dir.name
    shutil.copytree(pulse_run.run_dir, run_dir)
    assert main(["modes", str(run_dir), "--no-linearize", "--json"]) == 0
    assert (run_dir / "modes.json").is_file()
    run_scenario(load_scenario(PULSE), tmp_path)
    assert not (run_dir / "modes.json").exists() and not (run_dir / "plot.png").exists()


def test_modes_works_from_any_directory_and_says_when_it_cannot_linearize(pulse_run, tmp_path, monkeypatch, capsys):
    run_dir = tmp_path / "copied-run"
    shutil.copytree(pulse_run.run_dir, run_dir)
    monkeypatch.chdir(tmp_path)  # no scenarios/ nor aircraft/ here
    assert main(["modes", str(run_dir), "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["linearized"] is not None and "warning" not in err
    record = json.loads((run_dir / "run.json").read_text())
    record["scenario_text"] = record["scenario_text"].replace('aircraft = "f18"', 'aircraft = "no-such-aircraft"')
    (run_dir / "run.json").write_text(json.dumps(record))
    assert main(["modes", str(run_dir)]) == 0
    out, err = capsys.readouterr()
    assert "sortie modes: warning: no linearization: " in err and "no-such-aircraft" in err
    assert "fitted modes only" in err


def sortie_command(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sortie", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_json_is_all_stdout_holds_on_success_and_on_failure(tmp_path):
    failed = sortie_command("trim", "f18", "--mach", "2.5", "--altitude-ft", "100", "--json", cwd=tmp_path)
    assert failed.returncode == 1
    document = json.loads(failed.stdout)
    assert document["ok"] is False and document["command"] == "trim" and document["error_type"] == "TrimError"
    assert "no full trim at Mach 2.5" in document["error"] and document["exit_status"] == 1
    done = sortie_command("check", "f18-elevator-pulse", "--references", str(ROOT / "references"), "--out",
                          str(tmp_path / "runs"), "--json", "--no-plots", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    (entry,) = json.loads(done.stdout)
    assert entry["scenario"] == "f18-elevator-pulse" and entry["report"]["passed"] and entry["error"] is None
    assert "f18-elevator-pulse" in done.stderr and " pass " in done.stderr  # the progress line went there
    usage = sortie_command("trim", "f18", "--json", cwd=tmp_path)  # a usage error is a JSON failure too
    assert usage.returncode == 2 and json.loads(usage.stdout) == {
        "command": "trim", "ok": False, "error_type": "UsageError", "exit_status": 2,
        "error": "sortie trim: the following arguments are required: --mach, --altitude-ft"}
    bad = sortie_command("check", "no-such-scenario", "--json", cwd=tmp_path)
    assert bad.returncode == 2 and json.loads(bad.stdout)[0]["error"].startswith("no-such-scenario: neither a file")


def test_the_summary_table_is_plain_when_stdout_is_not_a_terminal(tmp_path, capsys):
    out = tmp_path / ("a-rather-long-folder-name-for-the-runs-so-that-a-path-is-wider-than-any-terminal" * 2)
    assert main(["run", str(PULSE), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert not any(ch in printed for ch in "┏━│└┃╇"), printed
    lines = printed.splitlines()
    assert lines[0] == "sortie run" and lines[1].split() == ["scenario", "status", "stop", "reason", "sim", "time",
                                                              "[s]", "wall", "time", "[s]", "run", "directory"]
    assert lines[2].startswith("f18-elevator-pulse  completed  end time") and lines[2].endswith(
        str(out / "f18-elevator-pulse"))


@pytest.fixture
def store(tmp_path) -> Path:
    folder = tmp_path / "references"
    folder.mkdir()
    shutil.copy(ROOT / "references" / "manifest.toml", folder / "manifest.toml")
    shutil.copytree(ROOT / "references" / "f18-elevator-pulse", folder / "f18-elevator-pulse",
                    ignore=shutil.ignore_patterns("obtained*", "*.png"))
    return folder


def test_junit_times_every_case_and_counts_errors_apart_from_failures(store, tmp_path, capsys):
    text = PULSE.read_text()
    untrimmable = tmp_path / "untrimmable.toml"  # same name, so the reference exists: the trim fails in flight
    untrimmable.write_text(text.replace("mach = 0.3", "mach = 2.5").replace("altitude_ft = 5000.0", "altitude_ft = 100.0"))
    invalid = tmp_path / "invalid.toml"
    invalid.write_text(text.replace("duration_s = 200.0", "duration_s = -1.0"))
    changed = tmp_path / "changed.toml"
    changed.write_text(text.replace("amplitude_deg = 2.0", "amplitude_deg = 2.2"))
    junit = tmp_path / "junit.xml"
    status = main(["check", str(PULSE), str(untrimmable), str(invalid), str(changed), "--references", str(store),
                   "--out", str(tmp_path / "runs"), "--no-plots", "--junit", str(junit)])
    assert status == 2  # an invalid scenario is bad input; the others were still checked and reported
    err = capsys.readouterr().err
    assert f"sortie check: error: {invalid}: scenario.duration_s" in err
    root = ET.parse(junit).getroot()
    suite = root.find("testsuite")
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("4", "1", "2")
    assert (root.get("tests"), root.get("failures"), root.get("errors")) == ("4", "1", "2")
    cases = list(suite.iter("testcase"))
    assert all(float(case.get("time")) >= 0 for case in cases) and float(cases[1].get("time")) > 0  # a flown one
    assert abs(float(suite.get("time")) - sum(float(c.get("time")) for c in cases)) < 0.01
    by_kind = [(case.find("failure") is not None, case.find("error") is not None) for case in cases]
    # the results come invalid first, then the flown ones in the order given
    assert [case.get("name") for case in cases] == [str(invalid), "f18-elevator-pulse", "f18-elevator-pulse",
                                                     "f18-elevator-pulse"]
    assert by_kind == [(False, True), (False, False), (False, True), (True, False)]
    assert "TrimError" in cases[2].find("error").get("message")
