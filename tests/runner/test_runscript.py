"""JSBSim <runscript> files run through sortie with the same outputs as scenarios, and the same
numbers as JSBSim's own script runner."""

from __future__ import annotations

import json
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from sortie.errors import SortieError
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_OK
from sortie.runner.flight.fdm import JSBSIM_ROOT
from sortie.runner.flight.runscript import load_script_info
from sortie.runner.pipeline import run_steps
from sortie.runner.run import run_script

SCRIPTS = JSBSIM_ROOT / "scripts"
SHORT_SCRIPTS = ["c1722.xml", "rudder_kick.xml", "c172_elevator_doublet.xml", "f16_runway_test.xml"]


def jsbsim_own_trace(script, signals, rate_hz, out_dir):
    """Run the script with JSBSim's own runner (the jsbsim package's command) logging ``signals``."""
    directive = ET.Element("output", name="reference.csv", type="CSV", rate=repr(rate_hz))
    for name in signals:
        ET.SubElement(directive, "property").text = name
    directive_path = out_dir / "directive.xml"
    ET.ElementTree(directive).write(directive_path)
    info = load_script_info(script)
    subprocess.run(
        [sys.executable, "-c", "import sys; from jsbsim.script import main; sys.exit(main())",
         f"--root={JSBSIM_ROOT}", f"--script={script}", f"--logdirectivefile={directive_path}",
         f"--outputpath={out_dir}", "--nohighlight", f"--simulation-rate={info.dt_s!r}"],
        check=True, cwd=out_dir, capture_output=True,
    )
    return pd.read_csv(out_dir / "reference.csv")


# Every <runscript> in the jsbsim package's scripts/ is compared with JSBSim's own runner, except:
NOT_SCRIPTS = {"kml_output.xml", "plotfile.xml", "unitconversions.xml"}  # output directives and a plot set
TOO_LONG = {"Short_S23_4.xml": "over 90 s here (the others run in under 30 s)"}
DIFFERENT = {  # what differs, and why (each is checked to still differ: strict xfail)
    "c172_cruise_8K.xml": "the script resets the simulation to fly again; JSBSim's runner starts a new output file "
                          "at each reset (reference_0.csv, ...), sortie keeps one trace across the resets",
    "c172_elevation_test.xml": "the script resets the simulation; JSBSim's runner starts a new output file at each "
                               "reset, sortie keeps one trace across the resets",
    "737_cruise_steady_turn_linearize.xml": "JSBSim's runner also writes output rows while the script's "
                                            "linearization perturbs the model (1152 rows at held times); sortie "
                                            "logs the flown frames only",
    "737_cruise_steady_turn_simplex.xml": "needs simulation/do_simplex_trim, which this JSBSim build lacks: "
                                          "both runners stop at once",
}
# Scripts whose initialization file requests a trim: JSBSim's runner writes its first row during run_ic,
# before that trim; sortie's first row is the trimmed state that is flown. Every later row is compared.
TRIMMED_AT_START = {"B737_Runway.xml", "b737_runway_new.xml"}
FAST_EQUALITY = ("c1722.xml", "rudder_kick.xml", "B737_Runway.xml")
# The longest scripts (25-155 s each here at full length) are compared over the first part of the same
# script, its <run end> moved earlier: each span still holds the script's first events (listed).
SHORTER_SPAN_S = {
    "Short_S23_1.xml": 20.0,  # of 200 s: the events at 0, 1 and 10 s and the engine start
    "Short_S23_2.xml": 30.0,  # of 300 s: the events at 0 and 1 s and the first notifications
    "Short_S23_3.xml": 30.0,  # of 300 s: likewise
    "ball.xml": 2000.0,  # of 10 800 s: three notifications
    "ball_orbit.xml": 1300.0,  # of 10 800 s: two notifications (every 600 s)
    "ball_orbit_g_torque.xml": 1300.0,  # of 10 800 s: gravitational torque on at the start, two notifications
    "ball_orbit_phase.xml": 1300.0,  # of 11 000 s: the events at 10 and 12 s, two notifications
    "ah1s_flight_test.xml": 320.0,  # of 2 800 s: the events up to 300 s
    "ZLT-NT-moored-1.xml": 40.0,  # of 240 s: every timed event (up to 30 s)
    "Submarine_Scout_1.xml": 40.0,  # of 480 s: the events up to 30 s
}


def script_cases():
    for path in sorted(SCRIPTS.glob("*.xml")):
        name = path.name
        if name in NOT_SCRIPTS:
            continue
        marks = [] if name in FAST_EQUALITY else [pytest.mark.slow]
        if name in TOO_LONG:
            marks.append(pytest.mark.skip(reason=TOO_LONG[name]))
        if name in DIFFERENT:
            marks.append(pytest.mark.xfail(reason=DIFFERENT[name], strict=True))
        yield pytest.param(name, marks=marks, id=name)


def script_to_compare(name, out_dir):
    """The script ``name``, or for the longest scripts a copy in ``out_dir`` that ends after its shorter span."""
    if name not in SHORTER_SPAN_S:
        return SCRIPTS / name
    tree = ET.parse(SCRIPTS / name)
    run = tree.getroot().find("run")
    assert float(run.get("end")) > SHORTER_SPAN_S[name], name
    run.set("end", repr(SHORTER_SPAN_S[name]))
    path = out_dir / name
    tree.write(path, encoding="utf-8", xml_declaration=True)
    return path


def test_every_listed_script_exists_and_is_or_is_not_a_runscript():
    names = {p.name for p in SCRIPTS.glob("*.xml")}
    listed = NOT_SCRIPTS | set(TOO_LONG) | set(DIFFERENT) | TRIMMED_AT_START | set(FAST_EQUALITY) | set(SHORTER_SPAN_S)
    assert listed <= names
    for name in names:
        assert (ET.parse(SCRIPTS / name).getroot().tag == "runscript") == (name not in NOT_SCRIPTS), name


@pytest.mark.jsbsim
@pytest.mark.parametrize("name", list(script_cases()))
def test_trace_equals_jsbsim_script_runner(tmp_path, name, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a script's linearization writes its file (737_lin.sce) where JSBSim runs
    # weather-balloon.xml declares <run end="600000"> (72 M steps) and stops by its own events: sortie's
    # step and sample limits refuse that unless raised, which this comparison does on purpose
    monkeypatch.setenv("SORTIE_MAX_STEPS", "1e8")
    monkeypatch.setenv("SORTIE_MAX_LOG_SAMPLES", "1e8")
    script = script_to_compare(name, tmp_path)
    dt_s = load_script_info(script).dt_s
    rate_hz = 1.0 / (max(1, round(1.0 / (40.0 * dt_s))) * dt_s)  # a whole number of steps: no rounding to differ
    result = run_script(script, tmp_path / "sortie", log_rate_hz=rate_hz)
    signals = [c for c in result.trace.columns if c != "time_s"]
    reference = jsbsim_own_trace(script, signals, rate_hz, tmp_path)
    assert len(reference) == len(result.trace)
    first = 1 if name in TRIMMED_AT_START else 0
    if first:
        assert [e["name"] for e in json.loads((result.run_dir / "run.json").read_text())["events"]] == ["trim"]
    # JSBSim's CSV prints time with fewer digits than the values; the values are printed in full
    np.testing.assert_allclose(result.trace["time_s"], reference["Time"], atol=1e-6)
    for signal in signals:
        np.testing.assert_array_equal(result.trace[signal].to_numpy()[first:],
                                      reference[f"/fdm/jsbsim/{signal}"].to_numpy()[first:], err_msg=signal)


@pytest.mark.jsbsim
@pytest.mark.parametrize("name", SHORT_SCRIPTS)
def test_shipped_scripts_leave_a_run_directory(tmp_path, name):
    in_root = {path: path.stat().st_mtime_ns for path in JSBSIM_ROOT.iterdir()}
    result = run_script(SCRIPTS / name, tmp_path, after=run_steps(name == "c1722.xml"))
    # loading the script opened the model's own output files: not in JSBSim's root (the package folder)
    assert {path: path.stat().st_mtime_ns for path in JSBSIM_ROOT.iterdir()} == in_root
    run_dir = tmp_path / name.removesuffix(".xml")
    record = json.loads((run_dir / "run.json").read_text())
    assert record["status"] == "completed" and record["stop_reason"] == "end of script"
    assert record["aircraft"] == load_script_info(SCRIPTS / name).aircraft
    assert result.trace["time_s"].iloc[-1] == pytest.approx(load_script_info(SCRIPTS / name).end_s, abs=0.05)
    assert not list(tmp_path.glob("*.csv"))  # the script's own output files are switched off


@pytest.mark.jsbsim
def test_cli_runs_and_validates_scripts(tmp_path, capsys):
    assert main(["validate", str(SCRIPTS / "c1722.xml")]) == EXIT_OK
    assert main(["run", str(SCRIPTS / "rudder_kick.xml"), "--out", str(tmp_path), "--quiet"]) == EXIT_OK
    assert (tmp_path / "rudder_kick" / "trace.parquet").is_file()
    bad = tmp_path / "bad.xml"
    bad.write_text('<runscript name="x"><use aircraft="c172x" initialize="reset01"/></runscript>')
    assert main(["validate", str(bad)]) == EXIT_BAD_INPUT
    assert "<run start=... end=... dt=...> is missing" in capsys.readouterr().err


@pytest.mark.parametrize(("text", "message"), [
    ("<runscript", "not well-formed XML"),
    ("<fdm_config/>", "a JSBSim script has <runscript>"),
    ('<runscript><use aircraft="nosuch"/><run end="1" dt="0.01"/></runscript>', "aircraft 'nosuch' not found"),
])
def test_bad_scripts_are_clear_errors(tmp_path, text, message):
    path = tmp_path / "bad.xml"
    path.write_text(text)
    with pytest.raises(SortieError, match=message):
        run_script(path, tmp_path)
    assert not any(tmp_path.glob("bad/*"))  # nothing ran
