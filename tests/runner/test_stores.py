"""Stores: carried, released at the station, flown to the ground beside the carrier, recorded.

The shipped bomb-drop scenarios (F-18 level at Mach 0.3, 5000 ft, a Mk-82 on the centreline)
are flown once per test session (tests/conftest.py); measured figures are in docs/bomb-drop.md.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from sortie.aircraft import load_aircraft_table
from sortie.analysis.ballistics import release_time_s, vacuum_drop, vacuum_trajectory
from sortie.errors import ScenarioError
from sortie.runner.flight.fdm import create_fdm, resolve_aircraft
from sortie.runner.flight.loop import apply_initial_condition
from sortie.runner.flight.stores import STORE_COLUMNS, interpolate_row, release_condition
from sortie.runner.pipeline import draw_stores_plot
from sortie.runner.record.run_record import read_run_record
from sortie.runner.record.trace_writer import read_trace
from sortie.runner.run import check_scenario, run_scenario
from sortie.runner.scenario.parse import load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
DROP = SCENARIOS / "f18-bomb-drop.toml"
FT = 0.3048
OMEGA_EARTH_RAD_S = 7.292115e-5  # JSBSim's Earth rotation rate
WGS84_A_M = 6378137.0


@pytest.fixture(scope="module")
def flown(flown_scenario):
    """The three bomb-drop scenarios: name -> RunResult (without plots; flown once per session)."""
    return {name: flown_scenario(name) for name in ("f18-bomb-drop", "f18-bomb-drop-vacuum", "f18-bomb-drop-moving-tank")}


def store_of(result, name="mk82") -> dict:
    return next(s for s in result.record.stores if s["name"] == name)


@pytest.mark.jsbsim
@pytest.mark.parametrize("name", ["f18-bomb-drop", "f18-bomb-drop-vacuum", "f18-bomb-drop-moving-tank"])
def test_each_drop_flies_to_the_impact_and_ends_after_it(flown, name):
    result = flown[name]
    store = store_of(result)
    assert store["status"] == "impacted"
    impact_s = store["impact"]["time_s"]
    assert result.record.status == "stopped"
    assert result.record.stop_reason == f"stores impacted (last at t = {impact_s:.3f} s)"
    # 2 s after the impact (after_stores_impact_s), to the step
    assert result.record.end_time_s == pytest.approx(impact_s + 2.0, abs=1.0 / 120.0)
    names = [e.name for e in result.record.events]
    assert names.index("release: mk82") < names.index("impact: mk82")
    assert (result.run_dir / "stores" / "mk82" / "trace.parquet").is_file()
    assert not (result.run_dir / "stores" / "mk82" / "trace.parts").exists()


@pytest.mark.jsbsim
def test_the_carrier_trims_with_the_store_and_drops_its_weight(tmp_path):
    text = DROP.read_text().replace("[log]\nrate_hz = 40.0", '[log]\nrate_hz = 40.0\nadd = ["inertia/weight-lbs"]')
    with_store = run_scenario(parse_scenario(text, "drop"), tmp_path / "with")
    without = run_scenario(parse_scenario(re.sub(r"\[\[stores\]\].*?\n\n|release_stores.*\n|\[stop\].*", "", text,
                                                 flags=re.S), "clean"), tmp_path / "without")
    weight = with_store.trace.set_index("time_s")["inertia/weight-lbs"]
    empty = without.trace["inertia/weight-lbs"].iloc[0]
    assert weight.loc[0.0] == pytest.approx(empty + 500.0) and weight.loc[4.975] == pytest.approx(empty + 500.0)
    assert weight.loc[5.025] == pytest.approx(empty)  # released at 5 s
    # 1.5 % heavier: trimmed at a higher angle of attack
    assert with_store.record.trim["state"]["alpha_deg"] > without.record.trim["state"]["alpha_deg"] + 0.02


class _Carrier(dict):
    """A carrier state as the property look-ups release_condition makes."""


def test_the_release_state_is_the_carriers_moved_to_the_station():
    # heading east, level, pitching up at 0.5 rad/s; the station 24 in aft of and 1 m below the CG
    carrier = _Carrier({
        "attitude/phi-rad": 0.0, "attitude/theta-rad": 0.0, "attitude/psi-rad": math.pi / 2,
        "inertia/pointmass-location-X-inches[1]": 24.0, "inertia/pointmass-location-Y-inches[1]": 0.0,
        "inertia/pointmass-location-Z-inches[1]": -39.37,
        "inertia/cg-x-in": 0.0, "inertia/cg-y-in": 0.0, "inertia/cg-z-in": 0.0,
        "velocities/p-rad_sec": 0.0, "velocities/q-rad_sec": 0.5, "velocities/r-rad_sec": 0.0,
        "velocities/v-north-fps": 0.0, "velocities/v-east-fps": 300.0, "velocities/v-down-fps": 0.0,
        "position/lat-geod-rad": 0.0, "position/long-gc-rad": 0.0, "position/h-sl-ft": 5000.0,
    })
    station = load_aircraft_table("f18").store_stations()[0]
    start = release_condition(carrier, station)
    # the arm in body axes: 2 ft back (west, heading east) and 3.28 ft down
    assert start.h_sl_ft == pytest.approx(5000.0 - 39.37 / 12.0, abs=1e-9)
    assert start.lat_geod_rad == pytest.approx(0.0, abs=1e-20)
    assert start.lon_rad * WGS84_A_M / FT == pytest.approx(-2.0, rel=1e-3)
    # omega x r = (q z, 0, -q x) in body axes = (1.64, 0, 1.0) ft/s: forward (east) and down
    assert start.v_ned_fps == pytest.approx((0.0, 300.0 + 0.5 * 39.37 / 12.0, 0.5 * 2.0), abs=1e-12)
    assert (start.phi_rad, start.theta_rad, start.psi_rad, start.pqr_rad_s) == (0.0, 0.0, math.pi / 2, (0.0, 0.5, 0.0))


@pytest.mark.jsbsim
def test_the_store_starts_at_the_station_of_the_carrier(flown):
    result = flown["f18-bomb-drop"]
    store = read_trace(result.run_dir / "stores" / "mk82")
    carrier = result.trace.set_index("time_s")
    release = store_of(result)["release"]
    first = store.iloc[0]
    at = carrier.loc[release["time_s"]]
    theta = math.radians(at["attitude/theta-deg"])
    arm_m = 1.0 - 0.0148  # the station is 1 m below the reference CG; the store's weight lowers the CG 1.5 cm
    assert first["time_s"] == release["time_s"] == 5.0
    assert first["position/h-sl-ft"] == pytest.approx(at["position/h-sl-ft"] - arm_m * math.cos(theta) / FT, abs=1e-3)
    # in the carrier's start frame: along the track the station is sin(theta) * arm ahead of the CG
    assert first["along_track_m"] == pytest.approx(at["position/distance-from-start-lat-mt"] + arm_m * math.sin(theta),
                                                   abs=2e-3)
    # velocity: the carrier's plus omega x r (the altitude hold pitches at q ~ 1e-5 rad/s: 3e-5 ft/s)
    gamma, psi = math.radians(at["flight-path/gamma-deg"]), math.radians(at["attitude/psi-deg"])
    swing_fps = at["velocities/q-rad_sec"] * arm_m / FT
    assert first["velocities/v-north-fps"] == pytest.approx(
        at["velocities/vt-fps"] * math.cos(gamma) * math.cos(psi) + swing_fps * math.cos(theta), abs=1e-7)
    assert first["velocities/v-down-fps"] == pytest.approx(
        -at["velocities/vt-fps"] * math.sin(gamma) - swing_fps * math.sin(theta), abs=1e-7)
    assert first["attitude/theta-deg"] == pytest.approx(at["attitude/theta-deg"], abs=1e-9)
    assert first["aero/alpha-deg"] == pytest.approx(at["aero/alpha-deg"], abs=1e-5)  # omega x r: 2e-7 deg


@pytest.mark.jsbsim
def test_the_frame_agrees_with_jsbsims_distance_from_start(flown):
    # the carrier flies north on the equator: JSBSim's own distance and the frame's agree to 3 ppm
    result = flown["f18-bomb-drop"]
    carrier = result.trace.set_index("time_s")
    release = store_of(result)["release"]
    assert release["along_track_m"] == pytest.approx(carrier.loc[5.0, "position/distance-from-start-lat-mt"],
                                                     rel=3e-6, abs=0.05)


@pytest.mark.jsbsim
def test_the_vacuum_drop_matches_the_flat_earth_formula(flown):
    store = store_of(flown["f18-bomb-drop-vacuum"])
    release, impact, vacuum = store["release"], store["impact"], store["vacuum"]
    assert store["aerodynamics"] is False
    # The formula with JSBSim's local gravity at release (9.8095 m/s^2) gives 17.62 s and 1767.8 m;
    # JSBSim falls 0.031 s (0.18 %) and 3.0 m (0.17 %) longer. Bound: 0.1 .. 0.25 %, JSBSim longer.
    # Why: in the Earth-fixed frame the falling store also feels the centrifugal acceleration of the
    # Earth's rotation, Omega^2 r = 0.0339 m/s^2 up at the equator (0.35 % of g), and flying level
    # over a curved Earth the centripetal V^2 / r (0.0016 m/s^2); gravity growing as it descends
    # (2 g h / r, 0.0016 m/s^2 on average) nearly cancels the second.
    fall_error = impact["fall_time_s"] / vacuum["fall_time_s"] - 1.0
    range_error = impact["range_m"] / vacuum["range_m"] - 1.0
    assert 0.001 < fall_error < 0.0025 and 0.001 < range_error < 0.0025
    assert vacuum["shortfall_m"] == pytest.approx(-(impact["range_m"] - vacuum["range_m"]))
    # With those terms in g the formula falls within 3 ms; the ground range is travelled at the
    # store's height, shorter on the ground by the mean h / 3R: then within 0.3 m.
    h0 = release["h_agl_m"]
    r = WGS84_A_M + h0
    speed = release["speed_m_s"]
    g_effective = release["gravity_m_s2"] - OMEGA_EARTH_RAD_S**2 * r - speed**2 / r + 2 * release["gravity_m_s2"] * h0 / (3 * r)
    corrected = vacuum_drop(h0, speed, math.radians(release["path_angle_deg"]), g_effective)
    assert impact["fall_time_s"] == pytest.approx(corrected.fall_time_s, abs=0.003)
    assert impact["range_m"] == pytest.approx(corrected.range_m * (1 - h0 / (3 * WGS84_A_M)), abs=0.3)
    # Coriolis: a body falling at the equator is deflected east by Omega g T^3 / 3 (1.31 m)
    drift_m = impact["cross_track_m"] - release["cross_track_m"]
    assert drift_m == pytest.approx(OMEGA_EARTH_RAD_S * g_effective * impact["fall_time_s"] ** 3 / 3, rel=0.02)
    # no aerodynamic moments: it keeps the carrier's pitch attitude to the ground
    assert impact["theta_deg"] == pytest.approx(release["theta_deg"], abs=0.02)


@pytest.mark.jsbsim
def test_the_whole_vacuum_trajectory_follows_the_formula(flown):
    # not only the impact: every logged sample of the fall, x(t) along the track and y(t) above
    # the ground, against the formula with the effective g of the test above (within 0.3 m;
    # measured 0.12 m in height, 0.20 m along the track); with the flat-earth g the height is off
    # by up to 0.35 % of the 1523 m fall (measured 5.4 m)
    result = flown["f18-bomb-drop-vacuum"]
    release = store_of(result)["release"]
    trace = read_trace(result.run_dir / "stores" / "mk82")
    t = trace["time_s"].to_numpy() - release["time_s"]
    x = trace["along_track_m"].to_numpy() - release["along_track_m"]
    y = trace["position/h-agl-ft"].to_numpy() * 0.3048
    assert len(t) > 500 and t[0] == 0.0
    h0, speed, g = release["h_agl_m"], release["speed_m_s"], release["gravity_m_s2"]
    r = WGS84_A_M + h0
    g_effective = g - OMEGA_EARTH_RAD_S**2 * r - speed**2 / r + 2 * g * h0 / (3 * r)
    gamma = math.radians(release["path_angle_deg"])
    x_formula, y_formula = vacuum_trajectory(h0, speed, gamma, g_effective, t)
    assert np.max(np.abs(y - y_formula)) < 0.3 and np.max(np.abs(x - x_formula)) < 0.3
    _, y_flat = vacuum_trajectory(h0, speed, gamma, g, t)
    assert 3.0 < np.max(np.abs(y - y_flat)) < 8.0


@pytest.mark.jsbsim
def test_with_drag_the_bomb_falls_short_of_the_vacuum_parabola(flown):
    store = store_of(flown["f18-bomb-drop"])
    impact, vacuum = store["impact"], store["vacuum"]
    # measured: 18.27 s, 1692.1 m, 179.8 m/s at 62.5 deg; vacuum 17.62 s, 1767.8 m, 199.9 m/s at 59.9 deg
    assert 60.0 < vacuum["shortfall_m"] < 90.0 and vacuum["shortfall_m"] == pytest.approx(
        vacuum["range_m"] - impact["range_m"])
    assert 0.4 < vacuum["fall_time_excess_s"] < 0.9
    assert impact["speed_m_s"] < vacuum["impact_speed_m_s"] - 10.0
    assert impact["angle_deg"] > vacuum["impact_angle_deg"] + 1.0  # drag steepens the path
    assert impact["theta_deg"] < -55.0  # and the fins turn the nose into it


@pytest.mark.jsbsim
def test_the_moving_tank_is_hit(flown):
    result = flown["f18-bomb-drop-moving-tank"]
    store = store_of(result)
    target, release, impact = store["target"], store["release"], store["impact"]
    # the throwaway store from the trimmed carrier foresaw this fall to 0.2 ms and 5 cm
    assert impact["fall_time_s"] == pytest.approx(target["predicted_fall_time_s"], abs=2e-4)
    assert target["lead_m"] == pytest.approx(target["predicted_travel_m"] - 10.0 * target["predicted_fall_time_s"])
    # released at the step nearest to gap = lead: within half a step of closing (90 m/s / 120 Hz / 2 = 0.38 m)
    closing_m_s = release["speed_m_s"] - target["speed_m_s"]
    assert abs(target["release_gap_m"] - target["lead_m"]) <= 0.5 * closing_m_s / 120.0 + 1e-6
    assert release["time_s"] == pytest.approx(
        release_time_s(target["distance_m"], release["speed_m_s"], target["speed_m_s"], target["lead_m"]), abs=1.0 / 120)
    # Bound on the along-track miss: that half step, plus 5 cm for the carrier's drift since t = 0
    # (measured +0.36 m: the release was 0.36 m of gap late)
    assert abs(target["miss_along_track_m"]) <= 0.5 * closing_m_s / 120.0 + 0.05
    assert target["miss_along_track_m"] == pytest.approx(target["lead_m"] - target["release_gap_m"], abs=0.05)
    # Across the track the bomb drifts 2.26 m right (east: Coriolis and its aerodynamics), as in the
    # timed drop; the lead is along the track only. Bound on the total: 2.5 m (measured 2.29 m).
    timed = store_of(flown["f18-bomb-drop"])
    assert target["miss_cross_track_m"] == pytest.approx(timed["impact"]["cross_track_m"], abs=0.01)
    assert target["miss_m"] < 2.5
    assert target["along_track_m"] == pytest.approx(target["distance_m"] + target["speed_m_s"] * impact["time_s"])


@pytest.mark.jsbsim
def test_the_store_trace(flown_scenario, tmp_path):
    result = draw_stores_plot(flown_scenario("f18-bomb-drop", copy_to=tmp_path))  # the plot on a copy
    store = store_of(result)
    trace = read_trace(result.run_dir / "stores" / "mk82")
    assert tuple(trace.columns) == STORE_COLUMNS
    times = trace["time_s"].to_numpy()
    assert times[0] == 5.0 and times[-1] == pytest.approx(store["impact"]["time_s"], abs=1e-12)
    # on the run's 40 Hz log grid between the release and the interpolated impact
    np.testing.assert_allclose(times[1:-1], 5.0 + np.arange(1, len(times) - 1) / 40.0, atol=1e-9)
    assert trace["position/h-agl-ft"].iloc[-1] == pytest.approx(0.0, abs=1e-6)
    assert np.all(np.diff(trace["position/h-agl-ft"]) < 0)
    assert trace["along_track_m"].iloc[-1] == pytest.approx(store["impact"]["along_track_m"])
    assert trace["attitude/theta-deg"].iloc[-1] == pytest.approx(store["impact"]["theta_deg"])
    assert (result.run_dir / "stores.png").stat().st_size > 10_000


@pytest.mark.jsbsim
def test_the_impact_is_the_same_when_the_nose_touches_first(flown, tmp_path):
    # At 600 Hz the Mk-82's nose (2.3 ft below its CG at -64 deg) touches the ground steps before
    # the CG: the impact is extrapolated from the last step free of ground forces (3.4 steps on).
    # Without that, the nose contact's damping (200000 lb/(ft/s)) throws the bomb back up (it lands 27 s later).
    fine = parse_scenario(DROP.read_text().replace("rate_hz = 120.0", "rate_hz = 600.0"), "drop at 600 Hz")
    impact = store_of(run_scenario(fine, tmp_path))["impact"]
    at_120_hz = store_of(flown["f18-bomb-drop"])["impact"]
    assert impact["time_s"] == pytest.approx(at_120_hz["time_s"], abs=0.002)
    assert impact["range_m"] == pytest.approx(at_120_hz["range_m"], abs=0.5)
    assert impact["speed_m_s"] == pytest.approx(at_120_hz["speed_m_s"], abs=0.05)
    assert read_trace(tmp_path / "f18-bomb-drop" / "stores" / "mk82")["position/h-agl-ft"].iloc[-1] == pytest.approx(
        0.0, abs=1e-6)


def test_rows_interpolate_angles_the_short_way_round():
    a, b = [0.0] * len(STORE_COLUMNS), [1.0] * len(STORE_COLUMNS)
    psi, phi = STORE_COLUMNS.index("attitude/psi-deg"), STORE_COLUMNS.index("attitude/phi-deg")
    a[psi], b[psi], a[phi], b[phi] = 359.0, 1.0, 179.0, -179.0
    row = interpolate_row(a, b, 0.75)
    assert row[0] == 0.75 and row[psi] == pytest.approx(0.5) and row[phi] == pytest.approx(-179.5)
    assert interpolate_row(a, b, 2.0)[0] == 2.0  # beyond the last step: extrapolated


@pytest.mark.jsbsim
def test_run_json_keeps_the_stores(flown):
    result = flown["f18-bomb-drop-moving-tank"]
    on_disk = read_run_record(result.run_dir).stores
    assert on_disk == result.record.to_dict()["stores"]
    assert read_run_record(result.run_dir) == result.record  # the whole record reads back as flown
    entry = on_disk[0]
    assert set(entry) >= {"name", "model", "station", "aerodynamics", "weight_lbs", "model_file", "model_hash",
                          "status", "release", "impact", "vacuum", "target"}
    assert set(entry["release"]) >= {"time_s", "h_agl_m", "true_airspeed_m_s", "gamma_deg", "theta_deg"}
    assert set(entry["impact"]) >= {"fall_time_s", "north_m", "east_m", "range_m", "speed_m_s", "angle_deg"}
    assert set(entry["vacuum"]) >= {"fall_time_s", "range_m", "shortfall_m"}
    assert set(entry["target"]) >= {"along_track_m", "miss_along_track_m", "miss_m"}
    assert entry["weight_lbs"] == 500.0 and len(entry["model_hash"]) == 64


@pytest.mark.jsbsim
def test_the_vacuum_model_is_a_recorded_copy_without_aerodynamics(flown, tmp_path, monkeypatch):
    store = store_of(flown["f18-bomb-drop-vacuum"])
    copy = Path(store["model_file"])
    text = copy.read_text()
    assert copy.is_relative_to(flown["f18-bomb-drop-vacuum"].run_dir)
    assert "<function" not in text and "<axis" not in text
    assert f"Derived by sortie from {resolve_aircraft('mk82').xml_path} (SHA-256 {store['source_model_hash']})" in text
    # a relative output folder works too (JSBSim would look for a relative model path under its root)
    monkeypatch.chdir(tmp_path)
    relative = run_scenario(load_scenario(SCENARIOS / "f18-bomb-drop-vacuum.toml"), "runs")
    assert store_of(relative)["status"] == "impacted"


def _store_in_recording(rrd: Path, carrier, store) -> None:
    """The store's entities are in the recording, every row, drawn in the carrier's frame."""
    from rerun.chunk import RrdReader

    entities, poses, heights = set(), [], []
    for chunk in RrdReader(rrd).stream():
        entities.add(chunk.entity_path)
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        if chunk.entity_path == "/world/mk82/pose":
            poses += [row[0] for row in batch.column("Transform3D:translation").to_pylist()]
        if chunk.entity_path == "/bodies/mk82/altitude/position_h-sl-ft":
            heights += [v for row in batch.column("Scalars:scalars").to_pylist() for v in row]
    assert {"/world/mk82/pose", "/world/mk82/pose/axes", "/world/mk82/pose/outline"} <= entities
    assert any(e.startswith("/world/mk82/path/") for e in entities)
    assert sorted(heights, reverse=True) == store["position/h-sl-ft"].tolist()  # every row
    # drawn in the carrier's frame: north from the carrier's start, down from its start height
    h0_ft = carrier["position/h-sl-ft"].iloc[0]
    assert len(poses) == len(store)
    np.testing.assert_allclose([p[0] for p in poses], store["north_m"], atol=1e-3 * store["north_m"].abs().max())
    np.testing.assert_allclose([p[2] for p in poses], (h0_ft - store["position/h-sl-ft"]) * FT, atol=1e-3)
    assert poses[0][2] == pytest.approx(0.985, abs=0.01)  # released 1 m below the carrier


@pytest.mark.jsbsim
def test_the_store_is_in_the_live_recording(tmp_path):
    from sortie.runner.viz.rerun_sink import RerunSink

    rrd = tmp_path / "drop.rrd"
    result = run_scenario(load_scenario(DROP), tmp_path, sink=RerunSink("drop", rrd_path=rrd))
    _store_in_recording(rrd, result.trace, read_trace(result.run_dir / "stores" / "mk82"))


@pytest.mark.jsbsim
def test_sortie_view_replays_the_store(flown, tmp_path):
    from sortie.runner.viz.rerun_sink import RerunSink, send_run

    result, rrd = flown["f18-bomb-drop"], tmp_path / "view.rrd"
    send_run(RerunSink("view", rrd_path=rrd), result.run_dir)
    _store_in_recording(rrd, result.trace, read_trace(result.run_dir / "stores" / "mk82"))


@pytest.mark.jsbsim
@pytest.mark.parametrize("kind", ["interrupted", "failed"])
def test_an_interrupted_run_keeps_the_store_trace_and_record(tmp_path, kind):
    def stop_at_10_s(sim_s, duration_s):
        if sim_s >= 10.0:
            raise KeyboardInterrupt if kind == "interrupted" else RuntimeError("lost the carrier")

    result = run_scenario(load_scenario(DROP), tmp_path, on_progress=stop_at_10_s)
    assert result.record.status == kind
    trace = read_trace(result.run_dir / "stores" / "mk82")
    assert trace["time_s"].iloc[0] == 5.0 and trace["time_s"].iloc[-1] == pytest.approx(10.0, abs=0.05)
    entry = read_run_record(result.run_dir).stores[0]
    assert entry["status"] == "falling" and entry["release"]["time_s"] == 5.0 and entry["impact"] is None
    assert "before the store reached the ground" in entry["note"]


@pytest.mark.jsbsim
def test_a_store_still_falling_at_the_end_of_the_run(tmp_path):
    short = parse_scenario(DROP.read_text().replace("duration_s = 60.0", "duration_s = 10.0"), "short")
    result = run_scenario(short, tmp_path)
    assert result.record.status == "completed" and store_of(result)["status"] == "falling"
    assert read_trace(result.run_dir / "stores" / "mk82")["time_s"].iloc[-1] == 10.0


STORE = '\n[[stores]]\nname = "mk82"\nmodel = "mk82"\nstation = "centerline"\n'
RELEASE = '\n[[events]]\nname = "pickle"\nat_s = 5.0\nrelease_stores = ["mk82"]\n'


@pytest.mark.parametrize(("addition", "message"), [
    (STORE.replace('station', 'wieght = 1.0\nstation') + RELEASE,
     r"stores\[0\]\.wieght: unknown key 'wieght' \(value 1\.0\); valid keys in \[\[stores\]\]: name, model, station"),
    (STORE + '[stores.target]\ndistance_m = 100.0\nspeed_kts = 5.0\n',
     r"stores\[0\]\.target\.speed_kts: unknown key 'speed_kts'.*valid keys in \[stores\.target\]: distance_m, speed_m_s"),
    (STORE + '[stores.target]\ndistance_m = -100.0\n', r"stores\[0\]\.target\.distance_m: value -100\.0 is out of range"),
    (STORE.replace('station', 'aerodynamics = "no"\nstation') + RELEASE,
     r"stores\[0\]\.aerodynamics: value 'no' is not a boolean; expected true or false"),
    (STORE.replace('station = "centerline"\n', '') + RELEASE, r"stores\[0\]\.station: missing required key 'station'"),
    (STORE.replace('"mk82"\nmodel', '"../mk82"\nmodel') + RELEASE, r"stores\[0\]\.name: value '\.\./mk82' is not a folder name"),
    (STORE + RELEASE.replace('["mk82"]', '["mk83"]'),
     r"events\[0\]\.release_stores\[0\]: value 'mk83' names no store; expected one of the store names 'mk82'"),
    (STORE, r"stores\[0\]: store 'mk82' is never released"),
    (STORE + RELEASE + RELEASE.replace('pickle', 'again'), r"events\[1\]\.release_stores\[0\].*already released by event 'pickle'"),
    (STORE + '[stores.target]\ndistance_m = 100.0\n' + RELEASE, r"events\[0\]\.release_stores\[0\].*has a target"),
    (STORE + RELEASE + STORE.replace('centerline', 'other'), r"stores\[1\]\.name: value 'mk82' is also the name of stores\[0\]"),
    (STORE + RELEASE + STORE.replace('"mk82"\nmodel', '"second"\nmodel'),
     r"stores\[1\]\.station: value 'centerline' is also the station of stores\[0\]"),
    ('\n[stop]\nafter_stores_impact_s = 1.0\n', r"stop\.after_stores_impact_s: the scenario has no \[\[stores\]\]"),
], ids=["unknown-key", "unknown-target-key", "negative-distance", "not-a-boolean", "no-station", "bad-name",
        "unknown-store", "never-released", "released-twice", "event-and-target", "same-name", "same-station",
        "impact-stop-without-stores"])
def test_bad_store_keys_are_rejected(addition, message):
    base = DROP.read_text().split("\n[[stores]]")[0]
    with pytest.raises(ScenarioError, match=message) as info:
        parse_scenario(base + addition, "drop.toml")
    assert str(info.value).startswith("drop.toml: ")


@pytest.mark.jsbsim
@pytest.mark.parametrize(("old", "new", "message"), [
    ('station = "centerline"', 'station = "left-wing"',
     r"stores\[0\]\.station: value 'left-wing' is not a store station of aircraft 'f18'; expected one of 'centerline'"),
    ('model = "mk82"', 'model = "mk83"', r"stores\[0\]\.model: value 'mk83' is not a model sortie can fly"),
    ('aircraft = "f18"', 'aircraft = "c172p"', r"not a store station of aircraft 'c172p'; expected one of \(it has none\)"),
])
def test_stations_and_models_are_checked_against_the_carrier(tmp_path, old, new, message):
    scenario = parse_scenario(DROP.read_text().replace(old, new), "drop.toml")
    with pytest.raises(ScenarioError, match=message):
        check_scenario(scenario)
    with pytest.raises(ScenarioError, match=message):
        run_scenario(scenario, tmp_path)
    assert not (tmp_path / "f18-bomb-drop").exists()  # nothing ran


@pytest.mark.jsbsim
def test_a_carrier_without_stores_trims_as_before():
    # the station is empty unless a scenario loads it: the pulse scenario's carrier weighs its empty weight
    scenario = load_scenario(SCENARIOS / "f18-elevator-pulse.toml")
    model = resolve_aircraft("f18")
    fdm = create_fdm(model, scenario.rate_hz)
    apply_initial_condition(fdm, scenario, model)
    assert fdm["inertia/pointmass-weight-lbs[1]"] == 0.0
    assert fdm["inertia/weight-lbs"] == pytest.approx(fdm["inertia/empty-weight-lbs"])


def test_summary_line_says_what_the_run_summary_shows():
    from sortie.runner.flight.stores import summary_line

    entry = {"name": "mk82", "status": "impacted",
             "impact": {"fall_time_s": 18.27, "range_m": 1692.06, "speed_m_s": 179.76, "angle_deg": 62.48},
             "vacuum": {"fall_time_s": 17.62, "range_m": 1767.77, "shortfall_m": 75.71},
             "target": {"miss_m": 2.29, "miss_along_track_m": 0.36}}
    assert summary_line(entry) == ("mk82: fall 18.27 s, range 1692.1 m, impact 179.8 m/s at 62.5 deg; vacuum "
                                   "formula 17.62 s, 1767.8 m (shortfall 75.7 m); miss 2.29 m (+0.36 m along the track)")
    assert summary_line({"name": "mk82", "status": "carried"}) == "mk82: carried (never released)"
    assert summary_line({"name": "mk82", "status": "falling"}) == "mk82: falling (the run ended before its impact)"


@pytest.mark.jsbsim
def test_a_store_dropped_on_the_runway_does_not_stop_the_take_off(tmp_path):
    # standing still, alpha is meaningless: the 500 lb release lifting the jet by 0.01 ft/s must
    # not read as "alpha out of range"
    text = (SCENARIOS / "f18-takeoff.toml").read_text() + """
[[stores]]
name = "mk82"
model = "mk82"
station = "centerline"

[[events]]
name = "pickle"
at_s = 0.5
release_stores = ["mk82"]
"""
    result = run_scenario(parse_scenario(text, "ground-drop.toml"), tmp_path)
    assert result.record.stop_reason == "event: climb-out"
    (entry,) = result.record.stores
    assert entry["status"] == "impacted"
    # from the station, 1 m below the CG's 1.9 m: sqrt(2 h / g) for about 0.9 m
    assert entry["impact"]["fall_time_s"] == pytest.approx(entry["vacuum"]["fall_time_s"], abs=0.01)
    assert 0.35 < entry["impact"]["fall_time_s"] < 0.5


@pytest.mark.jsbsim
def test_a_target_faster_than_the_carrier_is_never_released_on_and_the_record_says_why(tmp_path):
    text = (SCENARIOS / "f18-bomb-drop-moving-tank.toml").read_text()
    assert "speed_m_s = 10.0" in text
    result = run_scenario(parse_scenario(text.replace("speed_m_s = 10.0", "speed_m_s = 200.0"), "fast-tank.toml"),
                          tmp_path)
    (entry,) = result.record.stores
    assert entry["status"] == "carried"
    (note,) = [n for n in result.record.notes if n.startswith("store mk82:")]
    assert "no slower than the carrier's 100.3 m/s" in note and "not released" in note


@pytest.mark.jsbsim
def test_the_linearization_trims_with_the_stores_as_the_run_does(flown):
    from sortie.runner.flight.linearize import linearize_scenario

    result = flown["f18-bomb-drop"]
    linear = linearize_scenario(load_scenario(SCENARIOS / "f18-bomb-drop.toml"))
    assert linear.condition["trim"]["state"]["alpha_deg"] == pytest.approx(result.record.trim["state"]["alpha_deg"],
                                                                        abs=1e-9)
    bare = linearize_scenario(load_scenario(SCENARIOS / "f18-elevator-pulse.toml"))
    assert linear.condition["trim"]["state"]["alpha_deg"] > bare.condition["trim"]["state"]["alpha_deg"] + 0.1
