"""Traces from outside sortie: JSBSim's own script runner's CSV (an output directive) read through a
column mapping gives the modes of sortie's own run of the script; ``sortie compare`` and ``sortie freq``
take the same files."""

from __future__ import annotations

import json
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest
import tomli_w

from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK
from sortie.runner.flight.fdm import JSBSIM_ROOT
from sortie.runner.flight.runscript import load_script_info
from sortie.runner.run import run_script

SCRIPT = JSBSIM_ROOT / "scripts" / "rudder_kick.xml"  # the 737: trim, rudder and aileron ramps, 20 s


def jsbsim_runner_csv(signals, rate_hz, out_dir):
    """``SCRIPT`` flown by the jsbsim package's ``JSBSim`` command, its output directive logging ``signals``."""
    import subprocess
    from pathlib import Path

    directive = ET.Element("output", name=str(out_dir / "jsbsim.csv"), type="CSV", rate=repr(rate_hz))
    for name in signals:
        ET.SubElement(directive, "property").text = name
    ET.ElementTree(directive).write(out_dir / "directive.xml")
    command = Path(sys.executable).with_name("jsbsim")  # the wheel's script runner (jsbsim.script)
    subprocess.run([str(command), f"--root={JSBSIM_ROOT}", f"--script={SCRIPT}",
                    f"--logdirectivefile={out_dir / 'directive.xml'}", "--nohighlight",
                    f"--simulation-rate={load_script_info(SCRIPT).dt_s!r}"],
                   check=True, cwd=out_dir, capture_output=True)
    return out_dir / "jsbsim.csv"


@pytest.fixture(scope="module")
def two_flights(tmp_path_factory):
    """sortie's run of the script, JSBSim's own CSV of it, and a mapping file of that CSV's columns."""
    folder = tmp_path_factory.mktemp("outside")
    dt_s = load_script_info(SCRIPT).dt_s
    rate_hz = 1.0 / (3 * dt_s)  # sortie's 40 Hz log rate as a whole number of steps
    run = run_script(SCRIPT, folder / "sortie", log_rate_hz=rate_hz)
    signals = [c for c in run.trace.columns if c != "time_s"]
    csv = jsbsim_runner_csv(signals, rate_hz, folder)
    columns = {f"/fdm/jsbsim/{s}": s for s in signals}
    # one column through a conversion, as flight-test data comes: beta in radians, converted back to degrees
    table = pd.read_csv(csv)
    table["beta_rad"] = np.radians(table.pop("/fdm/jsbsim/aero/beta-deg"))
    table.to_csv(csv, index=False)
    del columns["/fdm/jsbsim/aero/beta-deg"]
    columns["beta_rad"] = {"signal": "aero/beta-deg", "convert": "rad->deg"}
    mapping = folder / "mapping.toml"
    mapping.write_text(tomli_w.dumps({"time_column": "Time", "columns": columns}))
    return run.run_dir, csv, mapping


def modes_json(capsys, *arguments):
    assert main(["modes", *map(str, arguments), "--json"]) == EXIT_OK
    return json.loads(capsys.readouterr().out)


@pytest.mark.jsbsim
def test_jsbsims_own_csv_gives_the_modes_of_sorties_run(two_flights, capsys):
    run_dir, csv, mapping = two_flights
    ours = modes_json(capsys, run_dir, "--no-linearize")
    # the run's estimator: its residual weighting and structure bars (the measured default weights by
    # the signals, another estimand where the model is not exact: 2e-7 apart on the spiral here)
    theirs = modes_json(capsys, csv, "--mapping", mapping, "--error-bars", "with-structure", "--weighting", "residual")
    assert [e["axis"] for e in theirs["estimates"]] == [e["axis"] for e in ours["estimates"]] == ["lateral"]
    mine, other = ours["estimates"][0], theirs["estimates"][0]
    assert [m["name"] for m in mine["modes"]] == [m["name"] for m in other["modes"]]
    for a, b in zip(mine["modes"], other["modes"]):
        # the same samples: JSBSim prints values in full and time to 1e-6 s, and beta went through
        # radians and back; the poles agree to 1e-6 (measured: 4.4e-7 on the spiral, whose pole the fit
        # holds to its tolerance only: 2e-10 when the roll slot started on the Dutch roll's lower pole)
        np.testing.assert_allclose([b["eigenvalue_real"], b["eigenvalue_imag"]],
                                   [a["eigenvalue_real"], a["eigenvalue_imag"]], rtol=1e-6, atol=1e-9, err_msg=a["name"])
        assert bool(a["flags"]) == bool(b["flags"]) and a["excited"] == b["excited"], a["name"]
    dutch_roll = next(m for m in other["modes"] if m["name"] == "dutch roll")
    assert not dutch_roll["flags"] and 1.0 < dutch_roll["omega_n_rad_s"] < 2.5
    assert any("no scenario to linearize" in n for n in theirs["notes"])


@pytest.mark.jsbsim
def test_compare_a_run_with_jsbsims_csv_passes_and_a_changed_copy_fails(two_flights, tmp_path, capsys):
    run_dir, csv, mapping = two_flights
    out = tmp_path / "compare"
    assert main(["compare", str(run_dir), str(csv), "--mapping", str(mapping), "--out", str(out)]) == EXIT_OK
    assert "1 passed, 0 failed" in capsys.readouterr().out
    changed = pd.read_csv(csv)
    changed.loc[changed["Time"] > 10.0, "/fdm/jsbsim/attitude/phi-deg"] += 0.5
    parquet = tmp_path / "changed.parquet"
    changed.to_parquet(parquet)
    assert main(["compare", str(run_dir), str(parquet), "--mapping", str(mapping), "--out", str(out),
                 "--json"]) == EXIT_FAILURE
    (result,) = json.loads(capsys.readouterr().out)
    assert result["report"]["passed"] is False
    failing = [r for r in result["report"]["rows"] if not r["passed"]]
    assert [r["signal"] for r in failing] == ["attitude/phi-deg"]
    np.testing.assert_allclose(failing[0]["max_abs_error"], 0.5, rtol=1e-6)
    assert failing[0]["first_exceedance_s"] == pytest.approx(10.0, abs=0.03)
    assert [p.rsplit("/", 1)[-1] for p in result["plot_paths"]] == ["attitude_phi-deg.png"]
    assert all((out / "rudder_kick" / p.rsplit("/", 1)[-1]).is_file() for p in result["plot_paths"])


@pytest.mark.jsbsim
def test_compare_two_run_folders_takes_the_runs_scenario_and_finds_them_identical(two_flights, tmp_path, capsys):
    run_dir, _, _ = two_flights
    assert main(["compare", str(run_dir), str(run_dir), "--out", str(tmp_path), "--json"]) == EXIT_OK
    (result,) = json.loads(capsys.readouterr().out)
    assert result["scenario"] == "rudder_kick" and result["report"]["passed"]
    assert result["report"]["extra_signals"] == [] and all(r["max_abs_error"] == 0 for r in result["report"]["rows"])


@pytest.mark.jsbsim
def test_freq_takes_a_mapped_file(two_flights, tmp_path, capsys):
    _, csv, mapping = two_flights
    assert main(["freq", str(csv), "--mapping", str(mapping), "--out", str(tmp_path), "--json"]) == EXIT_OK
    result = json.loads(capsys.readouterr().out)
    assert {r["input"] for r in result["responses"]} == {"aileron", "rudder"}
    assert (tmp_path / "frequency.json").is_file() and (tmp_path / "freq-rudder.png").is_file()


@pytest.mark.parametrize("arguments, message", [
    (["modes", "{csv}"], "needs a column mapping"),
    (["modes", "{run}", "--map", "a=b"], "a run directory needs no column mapping"),
    (["compare", "{csv}", "{csv}"], "needs a column mapping"),
    (["modes", "{csv}", "--map", "Time=time_s", "--map", "nosuch=aero/alpha-deg"], "no column 'nosuch'"),
    (["modes", "{txt}", "--map", "a=b"], "suffix '.txt'; expected a run directory, or a .csv or .parquet file"),
    (["compare", "{csv}", "{run}/none.csv", "--map", "x=y"], "none.csv: no such run directory or file"),
], ids=["file-without-mapping", "run-with-mapping", "compare-without-mapping", "missing-column", "suffix", "no-such-file"])
def test_bad_inputs_are_one_line_errors(tmp_path, capsys, arguments, message):
    csv, run, txt = tmp_path / "a.csv", tmp_path / "run", tmp_path / "a.txt"
    csv.write_text("Time,x\n0,1\n1,2\n")
    txt.write_text("Time,x\n0,1\n")
    run.mkdir()
    filled = [a.format(csv=csv, run=run, txt=txt) for a in arguments]
    assert main(filled) == EXIT_BAD_INPUT
    error = capsys.readouterr().err
    assert message in error and len(error.strip().splitlines()) == 1, error
