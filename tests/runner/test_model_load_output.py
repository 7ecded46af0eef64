"""What JSBSim prints while it loads a model stays out of standard output, where a command's own output goes."""

from __future__ import annotations

import pytest

from sortie.errors import ModelError
from sortie.runner.flight.fdm import JSBSIM_ROOT, AircraftModel, create_fdm

pytestmark = pytest.mark.jsbsim


WARNING_SYSTEM = ('<system name="warns"><channel name="c"><fcs_function name="systems/warns"><function>'
                  '<product><value>1.0</value></product></function></fcs_function></channel></system>\n')


def test_a_model_files_warnings_go_to_standard_error_on_one_line(tmp_path, capfd):
    # a one-argument <product>, which JSBSim warns of on every load (the stock Camel's automixture has one)
    path = tmp_path / "warns" / "warns.xml"
    path.parent.mkdir()
    stock = (JSBSIM_ROOT / "aircraft" / "c172p" / "c172p.xml").read_text()
    path.write_text(stock.replace("</fdm_config>", WARNING_SYSTEM + "</fdm_config>"))
    create_fdm(AircraftModel("warns", path, origin="derived"))
    out, err = capfd.readouterr()
    assert "no-op" not in out
    (line,) = [line for line in err.splitlines() if "no-op" in line]
    assert line.startswith(f"JSBSim, loading {path}: ") and "<product> only has one argument" in line


def test_a_quiet_model_says_nothing(capfd):
    create_fdm("c172p")
    assert capfd.readouterr() == ("", "")


def test_a_model_that_does_not_load_says_why_in_its_error(tmp_path, capfd):
    path = tmp_path / "broken" / "broken.xml"
    path.parent.mkdir()
    path.write_text('<?xml version="1.0"?>\n<fdm_config name="broken" version="2.0" release="ALPHA">\n'
                    '  <metrics><wingarea unit="FT2">1</wingarea></metrics>\n</fdm_config>\n')
    with pytest.raises(ModelError, match=r"broken\.xml: JSBSim could not load this model: No mass_balance element"):
        create_fdm(AircraftModel("broken", path, origin="derived"))
    assert "mass_balance" not in capfd.readouterr().out
