"""The Rerun sink: the recording holds every logged sample exactly, renders in the real viewer,
serves on loopback only, survives SIGTERM, and the CLI's ``run --rrd`` / ``view --rrd`` paths."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import psutil
import pytest

rr = pytest.importorskip("rerun")
from rerun.chunk import RrdReader  # noqa: E402

from sortie.runner.cli import main  # noqa: E402
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_OK  # noqa: E402
from sortie.runner.record.trace_writer import read_trace  # noqa: E402
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import load_scenario  # noqa: E402
from sortie.runner.viz.rerun_sink import (  # noqa: E402
    RerunSink,
    entity_name,
    free_port,
    panel_of,
    quaternion_ned_from_body,
    signal_entities,
)

ROOT = Path(__file__).resolve().parents[2]
PULSE = ROOT / "scenarios" / "f18-elevator-pulse.toml"
REFERENCE = ROOT / "references" / "f18-elevator-pulse"
RERUN_EXE = Path(sys.executable).parent / "rerun"


def _read_rrd(path: Path):
    """Temporal scalars by entity: (sim_time [ns], values); static entity paths; and chunk count."""
    series: dict[str, list] = defaultdict(list)
    static, entities, chunks = set(), set(), 0
    for chunk in RrdReader(path).stream():
        chunks += 1
        entities.add(chunk.entity_path)
        batch = chunk.to_record_batch()
        if chunk.is_static:
            static.add(chunk.entity_path)
            continue
        if "Scalars:scalars" in batch.schema.names:
            times = batch.column("sim_time").cast("int64").to_numpy()
            values = np.concatenate(batch.column("Scalars:scalars").to_numpy(zero_copy_only=False))
            series[chunk.entity_path].append((times, values))
    joined = {}
    for entity, parts in series.items():
        times = np.concatenate([t for t, _ in parts])
        values = np.concatenate([v for _, v in parts])
        order = np.argsort(times, kind="stable")
        joined[entity] = (times[order], values[order])
    return joined, static, entities, chunks


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """The elevator pulse flown once into an .rrd through run_scenario(sink=...)."""
    out = tmp_path_factory.mktemp("rerun")
    rrd = out / "pulse.rrd"
    result = run_scenario(load_scenario(PULSE), out, sink=RerunSink("f18-elevator-pulse", rrd_path=rrd))
    return result, rrd


@pytest.mark.jsbsim
def test_every_logged_signal_equals_the_trace_exactly(recorded):
    result, rrd = recorded
    trace = result.trace
    series, static, entities, chunks = _read_rrd(rrd)
    signals = [c for c in trace.columns if c != "time_s"]
    paths = signal_entities(signals)
    assert set(paths.values()) <= set(series)
    expected_ns = np.round(trace["time_s"].to_numpy() * 1e9).astype(np.int64)
    for signal_name in signals:
        times, values = series[paths[signal_name]]
        assert len(values) == len(trace), signal_name  # every sample, once
        # the timeline is integer nanoseconds (Rerun truncates the seconds): within 1 ns
        assert np.abs(times - expected_ns).max() <= 1, signal_name
        # bit-for-bit: float64 round-trips exactly
        assert values.tobytes() == trace[signal_name].to_numpy(dtype=np.float64).tobytes(), signal_name
    # columns in batches, never a call per step (8001 rows in a few chunks per entity)
    assert chunks < 20 * len(entities)
    assert "/world" in static and "/world/aircraft/pose/axes" in static
    assert "/world/aircraft/pose" in entities and any(e.startswith("/world/aircraft/path/") for e in entities)
    assert "/events" in entities


@pytest.mark.jsbsim
def test_a_sink_leaves_the_trace_unchanged(recorded, flown_scenario):
    import pandas as pd

    result, _ = recorded
    without = flown_scenario("f18-elevator-pulse").trace
    pd.testing.assert_frame_equal(result.trace, without, check_exact=True)


@pytest.mark.jsbsim
def test_events_are_markers(recorded):
    _, rrd = recorded
    texts = []
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path == "/events":
            texts += [t for row in chunk.to_record_batch().column("TextLog:text").to_pylist() for t in row]
    assert texts[0] == "trim: level"
    assert "input start: elevator-pulse: pulse" in texts and "input end: elevator-pulse" in texts
    assert texts[-1] == "end: completed: end time"


def test_panels_follow_the_run_plot():
    assert panel_of("fcs/elevator-pos-deg") == "controls" and panel_of("fcs/throttle-cmd-norm") == "controls"
    assert [panel_of(s) for s in ("velocities/mach", "aero/alpha-deg", "velocities/q-rad_sec", "flight-path/gamma-deg")] \
        == ["mach", "alpha", "q", "gamma"]
    assert [panel_of(s) for s in ("velocities/p-rad_sec", "velocities/r-rad_sec", "aero/beta-deg", "attitude/phi-deg")] \
        == ["p", "r", "beta", "phi"]
    assert panel_of("position/h-sl-ft") == "altitude" and panel_of("velocities/vt-fps") == "other"
    assert entity_name("propulsion/engine[0]/thrust-lbs") == "propulsion_engine_0__thrust-lbs"
    assert signal_entities(["a/b", "a_b"]) == {"a/b": "/signals/other/a_b", "a_b": "/signals/other/a_b_2"}


def test_quaternion_is_ned_from_body():
    # psi = 90 deg: the body x axis (nose) points east
    x, y, z, w = quaternion_ned_from_body(0.0, 0.0, np.pi / 2)
    np.testing.assert_allclose([x, y, z, w], [0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)], atol=1e-15)
    # theta = 30 deg, phi = 20 deg: the rotated nose has a down component -sin(theta)
    q = quaternion_ned_from_body(np.radians(20), np.radians(30), np.radians(40))
    v = np.array([1.0, 0, 0])
    u, s = q[:3], q[3]
    nose = 2 * np.dot(u, v) * u + (s * s - np.dot(u, u)) * v + 2 * s * np.cross(u, v)
    np.testing.assert_allclose(nose, [np.cos(np.radians(30)) * np.cos(np.radians(40)),
                                      np.cos(np.radians(30)) * np.sin(np.radians(40)), -np.sin(np.radians(30))],
                               atol=1e-12)


def test_a_second_body_gets_its_own_entities(tmp_path):
    rrd = tmp_path / "store.rrd"
    signals = ["position/distance-from-start-lat-mt", "position/distance-from-start-lon-mt", "position/h-sl-ft",
               "attitude/phi-deg", "attitude/theta-deg", "attitude/psi-deg"]
    sink = RerunSink("two bodies", signals, rrd_path=rrd, min_wall_s=0.0)
    for i in range(100):
        t = i * 0.05
        sink.append([t, 100.0 * t, 0.0, 5000.0, 0.0, 2.0, 0.0])
        if t >= 2.0:  # released at 2 s: falls away
            sink.append_body("store", [t, 100.0 * t, 0.0, 5000.0 - 16.0 * (t - 2.0) ** 2, 0.0, -10.0, 0.0])
    sink.event("store release", 2.0)
    sink.close()
    series, static, entities, _ = _read_rrd(rrd)
    assert "/world/store/pose" in entities and "/world/store/pose/axes" in static
    assert any(e.startswith("/world/store/path/") for e in entities)
    times, values = series["/bodies/store/altitude/position_h-sl-ft"]
    assert len(values) == 60 and values[-1] == pytest.approx(5000.0 - 16.0 * 2.95 ** 2)


def _screenshot(viewer, view_id, timeout_s: float = 20.0) -> bytes:
    """A view's PNG; a view of a blueprint just loaded may not be painted yet ("not found"): retry."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            return viewer.take_screenshot(view_id, max_size=400)
        except ConnectionError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.3)


NO_RENDER_CONTEXT = "Failed to get render context"  # the viewer's panic where no Vulkan/GL adapter works


@pytest.mark.jsbsim
@pytest.mark.skipif(not RERUN_EXE.is_file() and not os.environ.get("CI"), reason="rerun viewer not installed beside Python")
def test_headless_viewer_renders_every_view(recorded, tmp_path, capfd):
    """Renders here; skips (outside CI only) where the viewer starts but gets no render context."""
    try:
        _render_every_view(recorded, tmp_path)
    except ConnectionError as exc:  # the viewer panicked and the connection dropped: why?
        err = capfd.readouterr().err
        sys.stderr.write(err)
        if NO_RENDER_CONTEXT in err and not os.environ.get("CI"):  # .ci/run installs mesa-vulkan-drivers
            pytest.skip(f"no usable renderer: the headless Rerun viewer panicked {NO_RENDER_CONTEXT!r} "
                        f"({type(exc).__name__}: {exc}); install a Vulkan driver (mesa-vulkan-drivers)")
        raise


def _render_every_view(recorded, tmp_path) -> None:
    import rerun.experimental as rex

    _, rrd = recorded
    try:
        viewer = rex.ViewerClient.spawn(headless=True, port=free_port(), hide_welcome_screen=True,
                                        executable_path=str(RERUN_EXE))
    except Exception as exc:  # no Vulkan adapter: .ci/run installs mesa-vulkan-drivers, so CI must not skip
        if os.environ.get("CI"):
            raise
        pytest.skip(f"headless viewer unavailable: {exc}")
    with viewer:
        viewer.open(str(rrd))
        deadline = time.monotonic() + 30
        state = viewer.get_state()
        while (state.loading or len(state.views) < 13) and time.monotonic() < deadline:
            time.sleep(0.2)
            state = viewer.get_state()
        assert state.viewer_version == rr.__version__
        names = {v.name for v in state.views}
        assert {"controls", "Mach number", "angle of attack", "pitch rate", "flight-path angle", "roll rate",
                "yaw rate", "sideslip angle", "bank angle", "altitude", "flight path (NED)", "events"} <= names
        viewer.take_screenshot(max_size=200)  # one paint of the whole layout first
        for view in state.views:
            png = _screenshot(viewer, view.view_id)
            assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 1000, view.name
        whole = viewer.take_screenshot()
        (tmp_path / "viewer.png").write_bytes(whole)
        assert whole[:4] == b"\x89PNG"
        state = viewer.get_state()
        errors = {v.name: [r.summary for r in v.reports if r.severity == "error"] for v in state.views}
        assert not any(errors.values()), errors


def test_server_binds_to_loopback_only():
    port = free_port()
    sink = RerunSink("served", ["velocities/mach"], live=True, spawn=False, port=port, log=lambda text: None)
    try:
        deadline = time.monotonic() + 10
        listening = []
        while not listening and time.monotonic() < deadline:
            listening = [c for c in psutil.Process().net_connections(kind="inet")
                         if c.status == psutil.CONN_LISTEN and c.laddr.port == port]
            time.sleep(0.05)
        assert listening and {c.laddr.ip for c in listening} == {"127.0.0.1"}
        sink.append([0.0, 0.3])
    finally:
        sink.close()


def test_an_absent_viewer_does_not_stall(tmp_path):
    # nothing listens on the port and spawning is not asked for: the run serves instead, at once
    started = time.monotonic()
    messages = []
    sink = RerunSink("no viewer", ["velocities/mach"], live=True, spawn=False, port=free_port(), log=messages.append)
    sink.append([0.0, 0.3])
    sink.close()
    assert time.monotonic() - started < 30.0  # a guard against a stall, far above the 0.2-s probe even when loaded
    assert "rerun --connect rerun+http://127.0.0.1:" in messages[0]


@pytest.mark.jsbsim
def test_sigterm_keeps_a_readable_recording(tmp_path, wait_for_trace_chunks):
    slow = tmp_path / "long.toml"
    slow.write_text(PULSE.read_text().replace("duration_s = 200.0", "duration_s = 20000.0"))
    rrd = tmp_path / "long.rrd"
    process = subprocess.Popen([sys.executable, "-m", "sortie.runner.cli", "run", str(slow), "--out", str(tmp_path),
                                "--quiet", "--rrd", str(rrd)])
    wait_for_trace_chunks(process, tmp_path / "f18-elevator-pulse" / "trace.parts", 1)
    process.send_signal(signal.SIGTERM)
    assert process.wait(timeout=600) == EXIT_INTERRUPTED  # a hang guard, not a race: the run stops at its next sample
    run_dir = tmp_path / "f18-elevator-pulse"
    record = json.loads((run_dir / "run.json").read_text())
    assert record["status"] == "interrupted" and record["stop_reason"].startswith("interrupted at t =")
    trace = read_trace(run_dir)
    series, _, _, _ = _read_rrd(rrd)  # reads to the end: the footer is there
    times, values = series["/signals/mach/velocities_mach"]
    assert len(values) == len(trace)  # what the trace has, the recording has
    assert values.tobytes() == trace["velocities/mach"].to_numpy().tobytes()
    if RERUN_EXE.is_file():
        verified = subprocess.run([str(RERUN_EXE), "rrd", "verify", str(rrd)], capture_output=True, text=True)
        assert verified.returncode == 0, verified.stderr


@pytest.mark.jsbsim
def test_cli_run_rrd_and_view_rrd(tmp_path, capsys):
    rrd = tmp_path / "run.rrd"
    assert main(["run", str(PULSE), "--out", str(tmp_path), "--quiet", "--rrd", str(rrd)]) == EXIT_OK
    run_dir = tmp_path / "f18-elevator-pulse"
    series, _, _, _ = _read_rrd(rrd)
    assert len(series["/signals/alpha/aero_alpha-deg"][1]) == len(read_trace(run_dir))
    replay = tmp_path / "view.rrd"
    assert main(["view", str(run_dir), "--reference", str(REFERENCE), "--rrd", str(replay)]) == EXIT_OK
    assert f"wrote {replay}" in capsys.readouterr().out
    series, _, entities, _ = _read_rrd(replay)
    np.testing.assert_array_equal(series["/signals/alpha/aero_alpha-deg"][1], read_trace(run_dir)["aero/alpha-deg"])
    assert "/reference/alpha/aero_alpha-deg" in series
    assert main(["view", str(tmp_path / "missing"), "--rrd", str(replay)]) == EXIT_BAD_INPUT
