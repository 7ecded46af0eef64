"""Reference histories: every shipped scenario matches its reference; perturbations are caught."""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import stat
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sortie.analysis.regression import compare_traces
from sortie.errors import AnalysisError, RegressionMismatch
from sortie.project import named_files
from sortie.runner.cli import check as check_cli
from sortie.runner.record.manifest import MANIFEST_NAME, load_manifest
from sortie.runner.record.references import (
    META_NAME,
    OBTAINED_NAME,
    TRACE_NAME,
    ReferenceMeta,
    list_references,
    read_reference,
)
from sortie.runner.record.run_record import read_run_record
from sortie.runner.record.sources import is_sources_reference
from sortie.runner.scenario.parse import load_scenario, parse_scenario
from sortie.runner.studies.check import CheckResult, check_run, check_scenario_reference

ROOT = Path(__file__).resolve().parents[2]
PULSE = ROOT / "scenarios" / "f18-elevator-pulse.toml"
SHIPPED = named_files(ROOT / "scenarios")
REFERENCES_DIR = ROOT / "references"


def cli(*argv: str) -> int:
    """``sortie check ARGV`` through the module's own parser (runner/cli.py wires it in)."""
    parser = argparse.ArgumentParser(prog="sortie")
    check_cli.add_commands(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["check", *argv])
    return args.handler(args)


@pytest.fixture
def store(tmp_path) -> Path:
    """A copy of the manifest and the F-18 pulse's reference, so failures write into tmp_path."""
    folder = tmp_path / "references"
    folder.mkdir()
    shutil.copy(REFERENCES_DIR / MANIFEST_NAME, folder / MANIFEST_NAME)
    shutil.copytree(REFERENCES_DIR / "f18-elevator-pulse", folder / "f18-elevator-pulse",
                    ignore=shutil.ignore_patterns("obtained*", "*.png"))
    return folder


def perturbed(tmp_path: Path, old: str, new: str):
    """The F-18 pulse scenario with one piece of text replaced (same name, so same reference)."""
    text = PULSE.read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / "perturbed.toml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return load_scenario(path)


@pytest.mark.jsbsim
def test_shipped_scenario_matches_its_reference(shipped_scenario_name, flown_scenario):
    name = shipped_scenario_name
    if is_sources_reference(REFERENCES_DIR / name):
        pytest.skip("a multi-source reference (other tools' histories): tests/runner/test_nesc_cases.py checks it")
    assert name in list_references(REFERENCES_DIR), (
        f"{name} has no reference in {REFERENCES_DIR} (make it with: sortie check --update {SHIPPED[name]})")
    result = check_run(flown_scenario(name), REFERENCES_DIR)  # the session's flight, only read
    assert result.passed, result.report.format_table(failing_only=True)
    meta = read_reference(REFERENCES_DIR, name).meta
    assert meta.origin == "sortie" and meta.scenario_file == SHIPPED[name].relative_to(ROOT).as_posix()


@pytest.mark.jsbsim
def test_checking_a_flown_run_is_checking_the_scenario(store, tmp_path, flown_scenario):
    flown = flown_scenario("f18-elevator-pulse")
    checked = check_run(flown, store)  # reads the run, writes nothing into it
    fresh = check_scenario_reference(load_scenario(PULSE), store, tmp_path / "runs")  # flies, then check_run
    assert checked.passed and fresh.passed
    assert checked.report.to_dict() == fresh.report.to_dict()
    assert checked.run_dir == flown.run_dir and fresh.run_dir == tmp_path / "runs" / "f18-elevator-pulse"
    missing = check_run(flown, tmp_path / "empty")
    assert not missing.passed and missing.run_dir is None and "no reference" in missing.report.provenance_flags[0]


def test_shipped_references_are_small():
    """Each reference stays under 2 MB (its scenario's own log rate, zstd Parquet); all of them together under 35 MB."""
    sizes = {p.parent.name: p.stat().st_size for p in REFERENCES_DIR.glob(f"*/{TRACE_NAME}")}
    sources = sum(p.stat().st_size for p in REFERENCES_DIR.glob("*/sources/*.parquet"))
    assert {name: size for name, size in sizes.items() if size >= 2e6} == {}
    assert 0 < sum(sizes.values()) < 35e6 and sources < 5e6


@pytest.mark.jsbsim
def test_larger_elevator_pulse_fails_naming_the_pitch_signals(store, tmp_path):
    scenario = perturbed(tmp_path, "amplitude_deg = 2.0", "amplitude_deg = 2.2")
    result = check_scenario_reference(scenario, store, tmp_path / "runs")
    report = result.report
    assert not report.passed
    failing = set(report.failing_signals)
    assert {"aero/alpha-deg", "velocities/q-rad_sec", "fcs/elevator-pos-deg", "fcs/elevator-cmd-norm"} <= failing
    alpha = report.row("aero/alpha-deg")
    assert 1.0 <= alpha.first_exceedance_s < 1.2  # the pulse starts at 1 s
    assert alpha.max_abs_error > 0.3  # 10 % more pulse on a ~5-deg alpha excursion
    assert report.row("aero/alpha-deg").max_abs_error > 1e3 * report.row("aero/beta-deg").max_abs_error
    # 2.2 deg takes alpha below the model's -5 deg: the run stops at about 3 s
    assert "time_s" in failing and "shorter" in report.duration_mismatch
    assert any("this run stopped" in flag for flag in report.provenance_flags)
    assert any("scenario file changed" in flag for flag in report.provenance_flags)
    folder = store / "f18-elevator-pulse"
    assert result.obtained_path == folder / OBTAINED_NAME and result.obtained_path.is_file()
    assert folder / "aero_alpha-deg.png" in result.plot_paths
    assert (folder / "velocities_q-rad_sec.png").is_file()


@pytest.mark.jsbsim
def test_smaller_elevator_pulse_fails_over_the_whole_run(store, tmp_path):
    scenario = perturbed(tmp_path, "amplitude_deg = 2.0", "amplitude_deg = 1.9")
    report = check_scenario_reference(scenario, store, tmp_path / "runs", plots=False).report
    assert report.duration_mismatch is None and "time_s" not in report.failing_signals
    assert {"aero/alpha-deg", "velocities/q-rad_sec", "attitude/theta-deg", "position/h-sl-ft"} <= set(report.failing_signals)
    assert 1.0 <= report.row("aero/alpha-deg").first_exceedance_s < 1.2  # pulse at 1 s, through the actuator
    assert "interpolated" not in report.row("aero/alpha-deg").note  # same time stamps


@pytest.mark.jsbsim
def test_thrust_perturbation_fails_on_the_throttle(store, tmp_path):
    scenario = perturbed(tmp_path, "mach = 0.3", "mach = 0.3\nthrust_scale = 1.001")
    report = check_scenario_reference(scenario, store, tmp_path / "runs", plots=False).report
    # The trim absorbs 0.1 % more thrust with 0.1 % less throttle: the same thrust, so the same
    # flight to within the tolerances; the report names the one signal that moved.
    assert report.failing_signals == ("fcs/throttle-cmd-norm",)
    assert report.row("fcs/throttle-cmd-norm").first_exceedance_s == 0.0


@pytest.mark.jsbsim
def test_cg_shift_fails_on_trim_and_pitch_signals(store, tmp_path):
    scenario = perturbed(tmp_path, "mach = 0.3", "mach = 0.3\ncg_shift_x_in = 0.5")
    failing = set(check_scenario_reference(scenario, store, tmp_path / "runs", plots=False).report.failing_signals)
    assert {"fcs/pitch-trim-cmd-norm", "aero/alpha-deg", "attitude/theta-deg", "velocities/q-rad_sec"} <= failing


@pytest.mark.jsbsim
def test_change_within_tolerance_passes(store, tmp_path):
    scenario = perturbed(tmp_path, "mach = 0.3", "mach = 0.3\nthrust_scale = 1.000000000001")
    result = check_scenario_reference(scenario, store, tmp_path / "runs")
    assert result.passed, result.report.format_table(failing_only=True)
    assert any("scenario file changed" in flag for flag in result.report.provenance_flags)
    assert result.obtained_path is None and not list((store / "f18-elevator-pulse").glob("*.png"))


@pytest.mark.jsbsim
@pytest.mark.parametrize("umask", [0o022, 0o002], ids=["umask-022", "umask-002"])
def test_update_makes_a_reference_folder_that_follows_the_umask(tmp_path, umask):
    """``check --update`` fills the folder under a temporary name (mkdtemp: 0700), then gives it mkdir's mode."""
    text = (ROOT / "scenarios" / "nesc-01-dropped-sphere.toml").read_text(encoding="utf-8")
    scenario = tmp_path / "drop.toml"  # case 1 shortened to 1 s at 100 Hz: the flight is not what is tested
    shortened = text.replace("duration_s = 30.0", "duration_s = 1.0").replace("rate_hz = 1000.0", "rate_hz = 100.0")
    scenario.write_text(shortened, encoding="utf-8")
    previous = os.umask(umask)
    try:
        status = cli(str(scenario), "--update", "--references", str(tmp_path / "refs"), "--out", str(tmp_path / "runs"))
    finally:
        os.umask(previous)
    assert status == 0
    folder = tmp_path / "refs" / "nesc-01-dropped-sphere"
    modes = {path.name: stat.S_IMODE(path.stat().st_mode) for path in (folder, *folder.iterdir())}
    assert modes == {folder.name: 0o777 & ~umask, TRACE_NAME: 0o666 & ~umask, META_NAME: 0o666 & ~umask}


@pytest.mark.jsbsim
def test_update_writes_trace_and_complete_metadata(tmp_path):
    refs = tmp_path / "refs"
    assert cli(str(ROOT / "scenarios" / "pss-aileron-roll.toml"), "--update", "--references", str(refs),
               "--out", str(tmp_path / "runs")) == 0
    data = json.loads((refs / "pss-aileron-roll" / META_NAME).read_text())
    assert set(data) == set(ReferenceMeta.__dataclass_fields__)
    import jsbsim

    from sortie import __version__
    from sortie.runner.flight.fdm import resolve_aircraft

    made = data["provenance"]
    assert made["jsbsim_version"] == jsbsim.__version__ and made["sortie_version"] == __version__
    assert made["model_hash"] == resolve_aircraft("pss").file_hash()
    assert made["scenario_hash"] == load_scenario(ROOT / "scenarios" / "pss-aileron-roll.toml").scenario_hash()
    assert made["created_utc"] and data["run_status"] == "completed" and data["origin"] == "sortie"
    trace = pd.read_parquet(refs / "pss-aileron-roll" / TRACE_NAME)
    assert list(trace.columns[1:]) == data["signals"] and len(trace) == data["samples"]
    # and with no FILE, check finds it by name and passes
    assert cli("--references", str(refs), "--out", str(tmp_path / "runs")) == 0


@pytest.mark.jsbsim
def test_reference_from_another_jsbsim_version_and_model_is_flagged(store, tmp_path):
    meta_path = store / "f18-elevator-pulse" / META_NAME
    data = json.loads(meta_path.read_text())
    data["provenance"].update(jsbsim_version="1.2.0", model_hash="0" * 64)
    meta_path.write_text(json.dumps(data))
    report = check_scenario_reference(load_scenario(PULSE), store, tmp_path / "runs").report
    assert report.passed  # the histories still agree: flagged, not failed
    import jsbsim

    assert f"reference made with jsbsim 1.2.0, this run {jsbsim.__version__}" in report.provenance_flags
    assert any(flag.startswith("aircraft model f18 changed") for flag in report.provenance_flags)


@pytest.mark.jsbsim
def test_junit_and_exit_status(store, tmp_path, capsys):
    junit = tmp_path / "junit.xml"
    path = perturbed(tmp_path, "amplitude_deg = 2.0", "amplitude_deg = 2.2").source_path
    assert cli(str(path), "--references", str(store), "--out", str(tmp_path / "runs"), "--junit", str(junit),
               "--no-plots") == 1
    out = capsys.readouterr().out
    assert "FAIL" in out and "aero/alpha-deg" in out
    case = ET.parse(junit).getroot().find("testsuite/testcase")
    assert case.get("name") == "f18-elevator-pulse"
    assert "aero/alpha-deg" in case.find("failure").get("message")
    assert cli("f18-elevator-pulse", "--references", str(store), "--out", str(tmp_path / "runs"),
               "--junit", str(junit)) == 0
    assert ET.parse(junit).getroot().find("testsuite/testcase/failure") is None


def test_junit_lists_failing_signals_of_each_scenario(tmp_path):
    reference = read_reference(REFERENCES_DIR, "f18-elevator-pulse").trace
    bumped = reference.assign(**{"aero/alpha-deg": reference["aero/alpha-deg"] + 0.1})
    reports = [compare_traces(bumped, reference, scenario="bumped"), compare_traces(reference, reference, scenario="fine")]
    results = [CheckResult(r.scenario, r, tmp_path, None, None, (), 1.5) for r in reports]
    root = ET.parse(check_cli.write_junit(results, tmp_path / "junit.xml")).getroot()
    cases = {case.get("name"): case for case in root.iter("testcase")}
    assert set(cases) == {"bumped", "fine"} and root.get("failures") == "1"
    assert cases["bumped"].find("failure").get("message") == "failing signals: aero/alpha-deg"
    assert cases["fine"].find("failure") is None


def test_nothing_to_check_is_bad_input(tmp_path, capsys):
    from sortie.runner.cli import main

    assert main(["check", "--references", str(tmp_path / "empty")]) == 2
    assert "sortie check: error: no references in" in capsys.readouterr().err


@pytest.mark.jsbsim
def test_csv_history_from_another_tool(store, tmp_path):
    """A 10-Hz CSV in metres and radians, as another tool writes it, imported and compared."""
    reference = read_reference(store, "f18-elevator-pulse").trace
    every_4th = reference.iloc[::4]
    csv = tmp_path / "flight-test.csv"
    frame = pd.DataFrame({"t": every_4th["time_s"], "alt_m": every_4th["position/h-sl-ft"] * 0.3048,
                          "alpha_rad": np.deg2rad(every_4th["aero/alpha-deg"]),
                          "/fdm/jsbsim/velocities/q-rad_sec": every_4th["velocities/q-rad_sec"]})
    frame.to_csv(csv, index=False)
    mapping = tmp_path / "map.toml"
    mapping.write_text('time_column = "t"\n[columns]\n'
                       '"alt_m" = { signal = "position/h-sl-ft", convert = "m->ft" }\n'
                       '"/fdm/jsbsim/velocities/q-rad_sec" = "velocities/q-rad_sec"\n')
    common = ("--references", str(store), "--out", str(tmp_path / "runs"))
    # mapping file plus one --map; the obtained trace (40 Hz) is interpolated onto the CSV's 10 Hz
    assert cli(str(PULSE), "--against", str(csv), "--mapping", str(mapping),
               "--map", "alpha_rad=aero/alpha-deg:rad->deg", *common) == 0
    frame["alpha_rad"] += np.deg2rad(0.01) * (frame["t"] > 50)
    frame.to_csv(tmp_path / "perturbed.csv", index=False)
    assert cli(str(PULSE), "--against", str(tmp_path / "perturbed.csv"), "--mapping", str(mapping),
               "--map", "alpha_rad=aero/alpha-deg:rad->deg", *common) == 1
    # stored as the scenario's reference, then checked like any other (extra signals allowed)
    assert cli(str(PULSE), "--against", str(csv), "--map", "t=time_s", "--map", "alpha_rad=aero/alpha-deg:rad->deg",
               "--update", *common) == 0
    imported = read_reference(store, "f18-elevator-pulse")
    assert imported.meta.origin == "imported" and list(imported.trace.columns) == ["time_s", "aero/alpha-deg"]
    result = check_scenario_reference(load_scenario(PULSE), store, tmp_path / "runs")
    assert result.passed and "imported" in result.report.provenance_flags[0]


@pytest.mark.jsbsim
def test_manifest_overrides_and_unknown_keys(store, tmp_path):
    manifest = store / MANIFEST_NAME
    manifest.write_text(manifest.read_text() + '\n[scenarios."f18-elevator-pulse".tolerances]\n'
                        '"aero/alpha-deg" = { abs = 0.5 }\n')
    table = load_manifest(manifest).tolerances_for("f18-elevator-pulse")
    assert (table.for_signal("aero/alpha-deg").abs, table.for_signal("aero/alpha-deg").rel) == (0.5, 0.0)
    assert table.for_signal("aero/beta-deg").abs == 1e-6
    scenario = perturbed(tmp_path, "amplitude_deg = 2.0", "amplitude_deg = 1.9")
    failing = check_scenario_reference(scenario, store, tmp_path / "runs", plots=False).report.failing_signals
    assert "aero/alpha-deg" not in failing and "velocities/q-rad_sec" in failing
    for bad, match in (("[tolerances.defualt]\nabs = 1.0\n",
                        r"tolerances\.defualt: unknown key 'defualt' \(value \{'abs': 1\.0\}\); did you mean 'default'\?"),
                       ('[tolerances.kinds]\n"-deg" = { abs = 1.0, rell = 1.0 }\n',
                        r"tolerances\.kinds\.-deg\.rell: unknown key 'rell' \(value 1\.0\); did you mean 'rel'\?"),
                       ('[tolerances.default]\nabs = -1.0\n',
                        r"tolerances\.default\.abs: value -1\.0 is out of range; expected a finite number >= 0"),
                       ('[scenarios.f18-elevator-pulse]\nwrap_angles = "attitude/psi-deg"\n',
                        r"scenarios\.f18-elevator-pulse\.wrap_angles: value 'attitude/psi-deg' is not an array")):
        manifest.write_text(bad)
        with pytest.raises(AnalysisError, match=f"^{re.escape(str(manifest))}: {match}"):
            load_manifest(manifest)


@pytest.mark.jsbsim
def test_known_outside_is_ignored_for_a_single_trace_reference_and_flagged(store, tmp_path):
    manifest = store / MANIFEST_NAME
    manifest.write_text(manifest.read_text() + '\n[scenarios."f18-elevator-pulse".known_outside]\n'
                        '"aero/alpha-deg" = { by = 1.0, cause = "a cause" }\n')
    scenario = perturbed(tmp_path, "amplitude_deg = 2.0", "amplitude_deg = 1.9")
    report = check_scenario_reference(scenario, store, tmp_path / "runs", plots=False).report
    assert "aero/alpha-deg" in report.failing_signals  # not passed by the declaration: a regression is a regression
    assert any("known_outside/known_early_end of 'f18-elevator-pulse' ignored" in flag for flag in report.provenance_flags)


def test_meta_json_errors_name_the_key(store):
    meta_path = store / "f18-elevator-pulse" / META_NAME
    data = json.loads(meta_path.read_text())
    for edit, match in ((dict(origin="flown"), r"origin: value 'flown' is not a valid choice; expected one of 'sortie'"),
                        (dict(sampels=3), r"sampels: unknown key 'sampels' \(value 3\); did you mean 'samples'\?"),
                        (dict(provenance={**data["provenance"], "sortie_version": 1}),
                         r"provenance\.sortie_version: value 1 is not a string")):
        meta_path.write_text(json.dumps({**data, **edit}))
        with pytest.raises(AnalysisError, match=f"^{re.escape(str(meta_path))}: {match}"):
            read_reference(store, "f18-elevator-pulse")


@pytest.mark.jsbsim
def test_a_checked_run_holds_what_sortie_run_gives_without_its_plots(store, tmp_path):
    shutil.copytree(REFERENCES_DIR / "f18-takeoff", store / "f18-takeoff",
                    ignore=shutil.ignore_patterns("obtained*", "*.png"))
    result = check_scenario_reference(load_scenario(ROOT / "scenarios" / "f18-takeoff.toml"), store, tmp_path / "runs")
    assert result.passed, result.report.format_table(failing_only=True)
    assert read_run_record(result.run_dir).field_performance.kind == "takeoff"  # the study steps ran
    assert not (result.run_dir / "plot.png").exists()


def test_a_broken_reference_fails_before_anything_is_flown(store, tmp_path, monkeypatch):
    import sortie.runner.studies.check as check

    meta_path = store / "f18-elevator-pulse" / META_NAME
    meta_path.write_text("{not json")
    monkeypatch.setattr(check, "run_scenario", lambda *args, **kwargs: pytest.fail("flown before its reference"))
    with pytest.raises(AnalysisError, match=f"^{re.escape(str(meta_path))}: not valid JSON"):
        check_scenario_reference(load_scenario(PULSE), store, tmp_path / "runs")


@pytest.mark.jsbsim
def test_fixture_passes_and_raises_with_the_report(scenario_regression, store, tmp_path):
    report = scenario_regression.check("f18-elevator-pulse")
    assert report.passed
    scenario = perturbed(tmp_path, "amplitude_deg = 2.0", "amplitude_deg = 2.2")
    with pytest.raises(RegressionMismatch, match=r"(?s)f18-elevator-pulse: FAIL.*aero/alpha-deg.*obtained history"):
        scenario_regression.check(scenario, references_dir=store, plots=False)
    assert isinstance(RegressionMismatch("x"), AssertionError)


@pytest.mark.jsbsim
def test_parse_scenario_in_memory_is_checkable(store, tmp_path):
    """A Scenario built from text (no file) checks too; its hash differs so it is flagged."""
    scenario = parse_scenario(PULSE.read_text().replace("duration_s = 200.0", "duration_s = 100.0"))
    report = check_scenario_reference(scenario, store, tmp_path / "runs", plots=False).report
    assert report.failing_signals == ("time_s",) and "shorter" in report.duration_mismatch
