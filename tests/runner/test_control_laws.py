"""Control laws in scenarios: DAVE-ML variables by name, commands from the trimmed state, an autopilot engaged at t = 0."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sortie.errors import ScenarioError
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_OK
from sortie.runner.run import check_scenario
from sortie.runner.scenario.link import daveml_names, resolve_daveml_names
from sortie.runner.scenario.model import TrimmedValue
from sortie.runner.scenario.parse import parse_scenario

HEAD = """[scenario]
name = "f16-names"
description = ""
aircraft = "f16_nesc"
duration_s = 1.0
[initial]
altitude_ft = 10013.0
vt_fps = 565.7
"""


def test_daveml_names_map_to_the_properties_sortie_builds():
    catalogue = ["daveml/control/apOn (RW)", "daveml/control/keasCmd-nmi_h", "daveml/control/limited/keasCmd-nmi_h",
                 "daveml/aero/alpha-deg", "daveml/control/alpha-deg", "aero/alpha-deg"]
    names = daveml_names(catalogue)
    assert names["apOn"] == ("daveml/control/apOn",) and names["control/keasCmd"] == ("daveml/control/keasCmd-nmi_h",)
    assert names["keasCmd"] == ("daveml/control/keasCmd-nmi_h",)  # the limited copy is what the model reads
    assert names["alpha"] == ("daveml/aero/alpha-deg", "daveml/control/alpha-deg")
    scenario = parse_scenario(HEAD + 'properties = { "daveml:apOn" = 1.0 }\n[[events]]\nname = "e"\nat_s = 0.0\n'
                              'set_trimmed = { "daveml:keasCmd" = { property = "daveml:aero/alpha", add = 1.0 } }\n'
                              '[log]\nsignals = ["daveml:control/alpha"]\n')
    resolved = resolve_daveml_names(scenario, catalogue)
    assert dict(resolved.initial.properties) == {"daveml/control/apOn": 1.0}
    assert dict(resolved.events[0].set_trimmed) == {"daveml/control/keasCmd-nmi_h": TrimmedValue("daveml/aero/alpha-deg", 1.0)}
    assert resolved.log.signals == ("daveml/control/alpha-deg",)
    plain = parse_scenario(HEAD)
    assert resolve_daveml_names(plain, catalogue) is plain


@pytest.mark.jsbsim
@pytest.mark.parametrize(("extra", "message"), [
    ('[log]\nsignals = ["daveml:alpha"]',
     r"log\.signals\[0\]: value 'daveml:alpha' is a variable of several models \(daveml/aero/alpha-deg, "
     r"daveml/control/alpha-deg\); expected daveml:MODEL/alpha"),
    ('[[events]]\nname = "e"\nat_s = 0.0\nset = { "daveml:apOnn" = 1.0 }',
     r"events\[0\]\.set\.\"daveml:apOnn\": value 'daveml:apOnn' is not a DAVE-ML variable of aircraft 'f16_nesc'; "
     r"nearest: daveml:apOn"),
])
def test_a_daveml_name_the_aircraft_lacks_is_one_line(extra, message):
    with pytest.raises(ScenarioError, match=message) as caught:
        check_scenario(parse_scenario(HEAD + extra, "f16.toml"))
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize(("table", "message"), [
    ('set_trimmed = { "ap/cmd" = 1.0 }', r"events\[0\]\.set_trimmed\.\"ap/cmd\": value 1\.0 is not a string"),
    ('set_trimmed = { "ap/cmd" = { add = 1.0 } }', r"set_trimmed\.\"ap/cmd\"\.property: missing required key"),
    ('set_trimmed = { "ap/cmd" = { property = "velocities/ve-kts", scale = 2.0 } }', r"unknown key 'scale'"),
])
def test_bad_set_trimmed_is_one_line(table, message):
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(HEAD + f'[[events]]\nname = "e"\nat_s = 0.0\n{table}\n', "f16.toml")


@pytest.mark.jsbsim
def test_an_autopilot_engaged_at_the_start_holds_the_trimmed_state(flown_scenario):
    result = flown_scenario("f16-autopilot-engaged-by-event")
    trace = result.trace
    first = trace.iloc[0]
    # the commands are the trimmed values (no probe run), the logged names JSBSim's properties
    assert first["daveml/control/keasCmd-nmi_h"] == first["velocities/ve-kts"]
    assert first["daveml/control/altCmd-ft"] == first["position/geod-alt-ft"]
    assert first["daveml/control/baseChiCmd-deg"] == first["attitude/psi-deg"] == pytest.approx(45.0)
    assert (trace["daveml/control/apOn"] == 1.0).all()
    before = trace[trace["time_s"] < 10.0]
    assert np.ptp(before["position/geod-alt-ft"]) < 1.0 and np.ptp(before["velocities/ve-kts"]) < 0.01
    after = trace[trace["time_s"] >= 10.0]
    assert (after["daveml/control/baseChiCmd-deg"] == first["attitude/psi-deg"] + 15.0).all()
    assert trace["attitude/psi-deg"].iloc[-1] == pytest.approx(60.0, abs=0.1)  # the new course, held
    notes = json.loads((result.run_dir / "run.json").read_text())["notes"]
    assert any("daveml/control/keasCmd-nmi_h = " in note and "trimmed velocities/ve-kts" in note for note in notes)


@pytest.mark.jsbsim
def test_sortie_properties_lists_daveml_names(capsys):
    assert main(["properties", "f16_nesc"]) == EXIT_OK
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("f16_nesc: ") and "DAVE-ML variables" in lines[0]
    assert any(line.split() == ["daveml:control/keasCmd", "daveml/control/keasCmd-nmi_h", "(daveml:keasCmd)"]
               for line in lines)
    assert any(line.split() == ["daveml:aero/alpha", "daveml/aero/alpha-deg"] for line in lines)  # shared: no short name
    assert main(["properties", "no-such-aircraft"]) == EXIT_BAD_INPUT
