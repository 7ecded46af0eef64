"""Stock models that declare network input (the 737's <input port=...>) open no socket unless asked."""

from __future__ import annotations

import psutil
import pytest

from sortie.runner.flight.fdm import JSBSIM_ROOT, create_fdm
from sortie.runner.run import run_script

pytestmark = pytest.mark.jsbsim


def listening() -> list[tuple[int, str]]:
    return [(c.laddr.port, c.status) for c in psutil.Process().net_connections(kind="inet")]


def fly_737(network_input: bool) -> list[tuple[int, str]]:
    fdm = create_fdm("737", 120.0, network_input=network_input)
    fdm["ic/h-sl-ft"], fdm["ic/vc-kts"] = 5000.0, 250.0
    fdm.run_ic()
    fdm.run()
    opened = listening()
    del fdm
    return opened


def test_the_737_opens_no_socket_unless_asked(capfd):
    assert fly_737(network_input=False) == []
    assert "Could not bind" not in capfd.readouterr().out
    assert {port for port, _ in fly_737(network_input=True)} & {5137, 5139}  # what it opens when asked


def test_a_737_script_runs_without_sockets(tmp_path, capfd):
    seen = []
    run_script(JSBSIM_ROOT / "scripts" / "737_test.xml", tmp_path,
               on_progress=lambda sim_s, end_s: seen.append(listening()))
    assert seen and all(opened == [] for opened in seen)
    assert "Could not bind" not in capfd.readouterr().out
