"""``sortie build-aircraft`` with DAVE-ML: a .dml file, a daveml.toml, an aircraft name."""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET

import pytest

from sortie.aircraft.table import AIRCRAFT_DIR
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK

DAVEML_DIR = AIRCRAFT_DIR / "f16_nesc" / "daveml"


@pytest.mark.jsbsim
def test_a_dml_file_is_written_as_a_system_and_checked(tmp_path, capsys):
    assert main(["build-aircraft", str(DAVEML_DIR / "F16_prop.dml"), "--output", str(tmp_path)]) == EXIT_OK
    out = capsys.readouterr().out
    assert "checkData: 54 of 54 outputs of 9 cases within the file's tolerance" in out
    assert ET.parse(tmp_path / "F16_prop.xml").getroot().tag == "system"


@pytest.mark.jsbsim
def test_a_failing_check_is_exit_1(tmp_path, capsys):
    path = tmp_path / "F16_prop.dml"
    path.write_text((DAVEML_DIR / "F16_prop.dml").read_text().replace(">1060.0<", ">1061.0<", 1))
    assert main(["build-aircraft", str(path)]) == EXIT_FAILURE
    assert "FAIL lower left corner of envelope, idle: thrustBodyForce_X" in capsys.readouterr().out


def test_a_description_builds_by_name_and_by_path(tmp_path, capsys):
    assert main(["build-aircraft", "f16_nesc", "--output", str(tmp_path / "a")]) == EXIT_OK
    folder = tmp_path / "f16_nesc"
    shutil.copytree(AIRCRAFT_DIR / "f16_nesc", folder)
    assert main(["build-aircraft", str(folder / "daveml.toml")]) == EXIT_OK
    assert (tmp_path / "a" / "f16_nesc.xml").read_text() == (folder / "f16_nesc.xml").read_text()
    assert "wrote" in capsys.readouterr().out


def test_an_unsupported_element_is_bad_input(tmp_path, capsys):
    path = tmp_path / "m.dml"
    path.write_text('<DAVEfunc xmlns="http://daveml.org/2010/DAVEML"><variableDef name="z" varID="z" units="nd">'
                    '<calculation><math xmlns="http://www.w3.org/1998/Math/MathML"><apply><factorial/><cn>3</cn></apply>'
                    '</math></calculation></variableDef></DAVEfunc>')
    assert main(["build-aircraft", str(path)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert f"{path}: variable 'z': MathML element <factorial> is not supported" in err and "Traceback" not in err
