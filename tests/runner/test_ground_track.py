"""JSBSim's unsigned distances from the start, signed by the direction of flight (plot and Rerun)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.viz.ground_track import TrackSigner
from sortie.runner.viz.rerun_sink import RerunSink

PULSE = Path(__file__).resolve().parents[2] / "scenarios" / "f18-elevator-pulse.toml"


def _square_flight():
    """East, then south, then west, then north at 100 m/s: the distances are magnitudes."""
    time_s = np.linspace(0.0, 400.0, 4001)
    leg = np.minimum(time_s // 100.0, 3).astype(int)
    heading_deg = np.array([90.0, 180.0, 270.0, 0.0])[leg]
    into_leg = 100.0 * (time_s - 100.0 * leg)
    north = np.choose(leg, [0.0 * time_s, -into_leg, -1e4 + 0.0 * time_s, -1e4 + into_leg])
    east = np.choose(leg, [into_leg, 1e4 + 0.0 * time_s, 1e4 - into_leg, 0.0 * time_s])
    return time_s, heading_deg, north, east


def test_signs_follow_the_flight_and_do_not_depend_on_the_blocks():
    time_s, heading_deg, north, east = _square_flight()
    airspeed_fps = np.full_like(time_s, 100.0 / 0.3048)
    whole = TrackSigner().signed(time_s, np.abs(north), np.abs(east), airspeed_fps, heading_deg)
    np.testing.assert_allclose(whole[0], north, atol=1e-6)
    np.testing.assert_allclose(whole[1][time_s < 399.0], east[time_s < 399.0], atol=1e-6)
    signer = TrackSigner()
    parts = [signer.signed(time_s[s], np.abs(north[s]), np.abs(east[s]), airspeed_fps[s], heading_deg[s])
             for s in (slice(0, 7), slice(7, 2500), slice(2500, None))]
    np.testing.assert_array_equal(np.concatenate([p[0] for p in parts]), whole[0])
    np.testing.assert_array_equal(np.concatenate([p[1] for p in parts]), whole[1])


@pytest.mark.jsbsim
def test_rerun_draws_a_westbound_flight_west(tmp_path):
    text = PULSE.read_text().replace("mach = 0.3", "mach = 0.3\nheading_deg = 270.0").replace(
        "duration_s = 200.0", "duration_s = 20.0")
    rrd = tmp_path / "west.rrd"
    result = run_scenario(parse_scenario(text), tmp_path, sink=RerunSink("west", rrd_path=rrd))
    east = []
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path == "/world/aircraft/pose" and not chunk.is_static:
            east += [row[0][1] for row in chunk.to_record_batch().column("Transform3D:translation").to_pylist()]
    distance = result.trace["position/distance-from-start-lon-mt"].to_numpy()
    assert len(east) == len(distance) and distance[-1] > 2000.0  # JSBSim: positive, 2.1 km
    np.testing.assert_allclose(east, -distance, rtol=1e-6, atol=1e-3)  # drawn west of the start
