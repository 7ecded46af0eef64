"""What JSBSim prints while it loads a model stays out of standard output, where a command's own output goes."""

from __future__ import annotations

import pytest

from sortie.errors import ModelError
from sortie.runner.flight.fdm import AircraftModel, create_fdm

pytestmark = pytest.mark.jsbsim


def test_a_model_files_warnings_go_to_standard_error_on_one_line(capfd):
    create_fdm("Camel")  # its Systems/automixture.xml has a one-argument <product>, which JSBSim warns of
    out, err = capfd.readouterr()
    assert "no-op" not in out
    (line,) = [line for line in err.splitlines() if "no-op" in line]
    assert line.startswith("JSBSim, loading ") and "Camel.xml" in line and "automixture.xml: line 11" in line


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
