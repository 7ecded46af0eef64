"""Stream a run into Rerun: time series by plot panel, a 3-D view in NED axes, event markers.

Rows are buffered and sent in columns, one ``send_columns`` per entity for about a second of
simulated time (``batch_s``), never one log call per step. Entities:

``/signals/<panel>/<signal>``
    Every logged signal, verbatim (JSBSim units), grouped as the run plot groups them
    (``controls``; ``mach``, ``alpha``, ``q``, ``gamma``; ``p``, ``r``, ``beta``, ``phi``;
    ``altitude``; anything else under ``other``). ``<signal>`` is the property name with every
    character outside ``[A-Za-z0-9_-]`` replaced by ``_`` (``fcs/elevator-pos-deg`` ->
    ``fcs_elevator-pos-deg``, ``propulsion/engine[0]/thrust-lbs`` -> ``propulsion_engine_0__thrust-lbs``).
``/world``
    NED axes (``RIGHT_HAND_Z_DOWN``), origin at the start point: north and east from
    ``position/distance-from-start-lat-mt`` / ``-lon-mt`` [m], down = -(h - h0) [m].
``/world/<body>/path/<segment>``
    The flight path, a line strip per ``PATH_SEGMENT_S`` of simulated time.
``/world/<body>/pose``
    The body's pose (``Transform3D``: translation and NED-from-body quaternion from phi, theta,
    psi) with body axes and an outline underneath. ``<body>`` is ``aircraft``; a second body (a
    released store) logs through :meth:`RerunSink.append_body` under its own name.
``/events``
    Text markers (trim, input start and end, scenario events, stop reason) at their times, and
    ``/world/events/<n>`` points in space where the aircraft was.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import socket
import subprocess
import sys
import time
import uuid
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from sortie.runner.viz.ground_track import (
    AIRSPEED_FPS,
    EAST_M,
    GAMMA_DEG,
    HEADING_DEG,
    NORTH_M,
    TrackSigner,
)
from sortie.runner.viz.plots import TIME_PANELS  # the plot's grouping
from sortie.trace import TIME_COLUMN, find_signal, signal_columns
from sortie.units import FT

APP_ID = "sortie"
TIMELINE = "sim_time"
DEFAULT_PORT = 9876
LOOPBACK = "127.0.0.1"
PATH_SEGMENT_S = 10.0  # simulated time per flight-path line strip [s]
BODY_AXIS_LENGTH_M = 60.0  # drawn length of the body axes: visible at kilometre scale [m]
_H_FT = "position/h-sl-ft"
# a second body's position from the carrier's start point (sortie.runner.flight.stores' frame columns) [m]
_NORTH_COLUMNS, _EAST_COLUMNS = ("north_m", NORTH_M), ("east_m", EAST_M)  # signed first
# panels in the order of the run plot: controls, row 2, row 3, altitude
PANELS = ("controls",) + tuple(p[0] for p in TIME_PANELS) + ("other",)
_PANEL_TITLES = {"controls": "controls", **{p[0]: p[1] for p in TIME_PANELS}, "other": "other signals"}
# a small aircraft outline in body axes (x forward, y right, z down) [m], scaled to be visible
_OUTLINE_M = [3.0 * np.array(strip, dtype=float) for strip in (
    [[8, 0, 0], [-7, 0, 0]],  # fuselage
    [[1, 0, 0], [-3, -6, 0], [-4, -6, 0], [-3, 0, 0], [-4, 6, 0], [-3, 6, 0], [1, 0, 0]],  # wing
    [[-5, 0, 0], [-7, -2.5, 0], [-7, 2.5, 0], [-5, 0, 0]],  # tailplane
    [[-5, 0, 0], [-7, 0, -3], [-7, 0, 0]],  # fin (up is -z)
)]


def panel_of(signal: str) -> str:
    """The run-plot panel a signal is drawn in ("controls", "mach", ..., "altitude", "other")."""
    if signal.startswith("fcs/"):  # the plot's controls (surfaces, throttle) and every other fcs property
        return "controls"
    for key, _title, _label, unit, *_ in TIME_PANELS:
        if signal in signal_columns(key, unit):
            return key
    if signal.startswith("position/h-"):
        return "altitude"
    return "other"


def entity_name(signal: str) -> str:
    """A property name as one entity-path part: anything outside ``[A-Za-z0-9_-]`` becomes ``_``."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", signal)


def signal_entities(signals: Sequence[str], root: str = "signals") -> dict[str, str]:
    """Entity path of each signal, ``/<root>/<panel>/<name>`` (unique even if names collide)."""
    paths: dict[str, str] = {}
    taken: set[str] = set()
    for signal in signals:
        base = f"/{root}/{panel_of(signal)}/{entity_name(signal)}"
        path, n = base, 1
        while path in taken:
            n += 1
            path = f"{base}_{n}"
        taken.add(path)
        paths[signal] = path
    return paths


def quaternion_ned_from_body(phi_rad, theta_rad, psi_rad) -> np.ndarray:
    """Quaternions (x, y, z, w) rotating body axes into NED for 3-2-1 Euler angles [rad]; shape (n, 4)."""
    cf, sf = np.cos(np.asarray(phi_rad) / 2), np.sin(np.asarray(phi_rad) / 2)
    ct, st = np.cos(np.asarray(theta_rad) / 2), np.sin(np.asarray(theta_rad) / 2)
    cp, sp = np.cos(np.asarray(psi_rad) / 2), np.sin(np.asarray(psi_rad) / 2)
    return np.stack([sf * ct * cp - cf * st * sp,
                     cf * st * cp + sf * ct * sp,
                     cf * ct * sp - sf * st * cp,
                     cf * ct * cp + sf * st * sp], axis=-1)


def rerun_executable() -> str | None:
    """The ``rerun`` viewer: the one installed beside this Python (same wheel), else on PATH."""
    beside = Path(sys.executable).parent / "rerun"
    return str(beside) if beside.is_file() else shutil.which("rerun")


def viewer_version() -> str | None:
    """The version of the ``rerun`` viewer that would be spawned ("0.41.0"), or None if there is none."""
    exe = rerun_executable()
    if exe is None:
        return None
    try:
        out = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    match = re.search(r"(\d+\.\d+\.\d+\S*)", out)
    return match.group(1) if match else None


def version_mismatch_message(viewer: str | None) -> str | None:
    """A clear message when the viewer's version differs from the SDK's (they must match exactly)."""
    import rerun as rr

    if viewer is None or viewer == rr.__version__:
        return None
    return (f"the Rerun viewer ({rerun_executable()}) is version {viewer}, but sortie logs with rerun-sdk {rr.__version__}; "
            f"the versions must match exactly: use the viewer from the same install "
            f"({Path(sys.executable).parent / 'rerun'}) or `pip install rerun-sdk=={viewer}`")


def display_available() -> bool:
    """Whether a native viewer can open a window here: a display that answers, and ``rerun`` on PATH.

    A display is taken to be there only if its socket accepts a connection (X11's ``DISPLAY``, a
    Wayland compositor's ``WAYLAND_DISPLAY``): a variable naming no reachable display (a stale
    ``DISPLAY`` after ``ssh -X``, garbage) means serving, always, never a viewer that dies.
    """
    return (_x11_display_answers(os.environ.get("DISPLAY", "")) or _wayland_display_answers(
        os.environ.get("WAYLAND_DISPLAY", ""))) and rerun_executable() is not None


def _x11_display_answers(display: str) -> bool:
    """Whether the X server of ``display`` (``[host]:N[.screen]``) accepts a connection."""
    match = re.fullmatch(r"(?P<host>[^:]*):(?P<number>\d+)(?:\.\d+)?", display)
    if match is None:
        return False
    host, number = match.group("host"), int(match.group("number"))
    if host in ("", "unix"):
        socket_path = f"/tmp/.X11-unix/X{number}"
        return _unix_socket_answers(socket_path) or _unix_socket_answers("\0" + socket_path)  # file, or abstract
    try:
        with socket.create_connection((host, 6000 + number), timeout=0.5):
            return True
    except (OSError, ValueError, OverflowError):
        return False


def _wayland_display_answers(name: str) -> bool:
    """Whether the Wayland compositor ``name`` (in ``$XDG_RUNTIME_DIR``, or an absolute path) accepts a connection."""
    if not name:
        return False
    path = name if name.startswith("/") else os.path.join(os.environ.get("XDG_RUNTIME_DIR", ""), name)
    return _unix_socket_answers(path)


def _unix_socket_answers(path: str) -> bool:
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as probe:
        probe.settimeout(0.5)
        try:
            probe.connect(path)
        except (OSError, ValueError):
            return False
    return True


def _port_open(port: int, host: str = LOOPBACK) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.settimeout(0.2)
        return probe.connect_ex((host, port)) == 0


def check_port_free(port: int, option: str = "--port") -> None:
    """Raise OutputError when ``port`` cannot be served on 127.0.0.1, naming the next free one."""
    from sortie.errors import OutputError

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        try:
            probe.bind((LOOPBACK, port))
        except OSError as exc:
            suggestion = next((p for p in range(port + 1, min(port + 100, 65536)) if _port_bindable(p)), None)
            hint = f", e.g. {option} {suggestion}" if suggestion else ""
            raise OutputError(f"{option}: value {port}: {LOOPBACK}:{port} is taken ({exc.strerror or exc}); "
                              f"expected a free port{hint}") from None


def _port_bindable(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        try:
            probe.bind((LOOPBACK, port))
        except OSError:
            return False
    return True


def free_port() -> int:
    """A TCP port free on the loopback interface now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((LOOPBACK, 0))
        return s.getsockname()[1]


class RerunSink:
    """Send a run to Rerun: live to a viewer and/or into an ``.rrd`` file.

    Parameters
    ----------
    run_name
        Shown as the recording's name.
    signals
        Logged signal names (the trace's columns after the time column); may be given later by
        :meth:`start`.
    live
        Stream to a viewer: a native viewer is spawned (bound to 127.0.0.1) when a display
        exists, otherwise the recording is served on 127.0.0.1:``port`` for a viewer to connect.
    rrd_path
        Save the recording here (overwritten), with or without ``live``.
    batch_s
        Simulated time [s] buffered between sends (at least).
    min_wall_s
        Wall-clock time [s] at least between sends: each send costs about 0.2 ms per entity,
        so a run flying hundreds of times faster than real time sends bigger batches (a viewer
        still updates four times a second). 0 sends exactly every ``batch_s``.
    port
        TCP port of the server or the spawned viewer.
    spawn
        Spawn a native viewer; default: when a display exists.
    linger
        When serving, keep the server up after :meth:`close` (for viewers still to connect)
        until :meth:`stop_serving`; the ``.rrd`` footer is written then.
    log
        Where the sink says how to connect, or that a viewer cannot be reached.
    """

    def __init__(self, run_name: str, signals: Sequence[str] | None = None, live: bool = False,
                 rrd_path: Path | str | None = None, batch_s: float = 1.0, port: int = DEFAULT_PORT,
                 spawn: bool | None = None, log=None, min_wall_s: float = 0.25,
                 linger: bool = False) -> None:
        import rerun as rr

        self._rr = rr
        self.run_name = run_name
        self.rrd_path = Path(rrd_path) if rrd_path is not None else None
        self.batch_s = float(batch_s)
        self.linger = bool(linger)
        self.min_wall_s = float(min_wall_s)
        self.port = int(port)
        self.url = f"rerun+http://{LOOPBACK}:{self.port}/proxy"
        self.serving = False
        self.viewer_process: subprocess.Popen | None = None
        self._say = log or (lambda text: print(text, file=sys.stderr))
        self.recording_id = str(uuid.uuid4())
        self.rec = rr.RecordingStream(application_id=APP_ID, recording_id=self.recording_id)
        self.rec.send_recording_name(run_name)
        sinks = []
        if self.rrd_path is not None:
            self.rrd_path.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(self.rrd_path)))
        if live:
            spawn = display_available() if spawn is None else spawn
            if spawn and self._spawn_viewer():
                sinks.append(rr.GrpcSink(self.url))
            else:
                check_port_free(self.port)  # else the server thread dies after the run has flown
                sinks.append(rr.GrpcServerSink(bind_ip=LOOPBACK, port=self.port))
                self.serving = True
                self._say(f"rerun: serving the recording on {LOOPBACK}:{self.port}; watch it with\n"
                          f"    rerun --connect {self.url}")
        if sinks:
            self.rec.set_sinks(*sinks)  # one call: each set_sinks replaces the previous sinks
        self._signals: list[str] = []
        self._rows: list = []
        # buffer a row only; the caller then calls maybe_send every batch_s or so (the hot path)
        self.append_unchecked = self._rows.append
        self._next_send = -math.inf
        self._next_wall = -math.inf
        self._bodies: dict[str, _Body] = {}
        self._events = 0
        self.closed = False
        if signals is not None:
            self.start(signals)

    # -- set-up ----------------------------------------------------------------------------

    def _spawn_viewer(self) -> bool:
        """Spawn ``rerun`` on loopback and wait for it; False (and a message) if it does not come up."""
        message = version_mismatch_message(viewer_version())
        if message:
            self._say(f"rerun: {message}")
        exe = rerun_executable()
        if exe is None:
            return False
        if not _port_open(self.port):
            self.viewer_process = subprocess.Popen(
                [exe, "--bind", LOOPBACK, "--port", str(self.port), "--expect-data-soon"],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                start_new_session=True)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            if _port_open(self.port):
                return True
            if self.viewer_process is not None and self.viewer_process.poll() is not None:
                break
            time.sleep(0.1)
        self._say(f"rerun: the viewer did not come up on {LOOPBACK}:{self.port}; serving the recording instead")
        return False

    def start(self, signals: Sequence[str]) -> None:
        """Declare the logged signals and send the static parts: axes, blueprint, series names."""
        rr = self._rr
        self._signals = list(signals)
        self._paths = signal_entities(self._signals)
        rr.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True, recording=self.rec)
        for signal, path in self._paths.items():
            rr.log(path, rr.SeriesLines(names=signal), static=True, recording=self.rec)
        self._bodies["aircraft"] = _Body(self, "aircraft", self._signals, (0.2, 0.6, 1.0))
        self.send_blueprint()
        self._next_wall = time.perf_counter() + self.min_wall_s  # no send for the very first rows

    def send_blueprint(self, reference: bool = False) -> None:
        """The layout: the run plot's panels as time-series views, the 3-D view, the event log."""
        self.rec.send_blueprint(build_blueprint(reference=reference), make_active=True, make_default=True)

    # -- data ------------------------------------------------------------------------------

    def append(self, row: Sequence[float]) -> None:
        """Buffer one logged row ``[t, *signal values]`` and send when a batch is due."""
        self._rows.append(row)
        self.maybe_send(row[0])

    def maybe_send(self, time_s: float) -> None:
        """Send the buffer if ``batch_s`` [s] of simulated time and ``min_wall_s`` [s] of wall-clock
        time have passed since the last send (faster than real time the batches grow)."""
        if time_s >= self._next_send:
            if time.perf_counter() >= self._next_wall:
                self.flush()
            else:
                self._next_send = time_s + self.batch_s

    def flush(self) -> None:
        """Send the buffered rows in columns."""
        rows = self._rows[:]
        self._rows.clear()  # the same list: append_unchecked stays bound to it
        if rows:
            self.send_rows(np.asarray(rows, dtype=np.float64))
            self._next_send = rows[-1][0] + self.batch_s
            self._next_wall = time.perf_counter() + self.min_wall_s

    def send_rows(self, block: np.ndarray) -> None:
        """Send a block of rows (``time_s`` first) in columns: signals, then the aircraft's pose and path."""
        rr = self._rr
        times = rr.TimeColumn(TIMELINE, duration=block[:, 0])
        for i, signal in enumerate(self._signals, start=1):
            rr.send_columns(self._paths[signal], indexes=[times], columns=rr.Scalars.columns(scalars=block[:, i]),
                            recording=self.rec)
        self._bodies["aircraft"].send(block)

    def send_series(self, root: str, columns: Sequence[str], block: np.ndarray, label: str) -> None:
        """Send other time histories (a reference) under ``/<root>/<panel>/<signal>`` in one batch.

        ``columns`` names ``block``'s columns after the first (``time_s``) [s].
        """
        rr = self._rr
        times = rr.TimeColumn(TIMELINE, duration=block[:, 0])
        for i, (signal, path) in enumerate(signal_entities(columns, root).items(), start=1):
            rr.log(path, rr.SeriesLines(names=f"{label}: {signal}", widths=1.0), static=True, recording=self.rec)
            rr.send_columns(path, indexes=[times], columns=rr.Scalars.columns(scalars=block[:, i]),
                            recording=self.rec)

    def append_body(self, name: str, row: Sequence[float], signals: Sequence[str] | None = None) -> None:
        """Log a row of a second body (a released store) under ``/world/<name>`` (and its signals).

        ``signals`` (given with the body's first row) names the row's columns after ``time_s``;
        it needs the position and attitude properties to be drawn: north and east from the
        aircraft's start point [m] (``north_m``, ``east_m``, or the distance-from-start properties
        measured from there) and ``position/h-sl-ft``, drawn from the aircraft's first height.
        """
        if name not in self._bodies:
            self._bodies[name] = _Body(self, name, list(signals or self._signals), (1.0, 0.5, 0.1),
                                       series_root=f"bodies/{entity_name(name)}")
        self._bodies[name].append(row)

    def event(self, name: str, time_s: float, detail: str = "") -> None:
        """A marker at ``time_s`` [s]: a text line under ``/events`` and a point where the aircraft is."""
        rr = self._rr
        self._events += 1
        text = f"{name}: {detail}" if detail else name
        self.rec.set_time(TIMELINE, duration=time_s)
        rr.log("/events", rr.TextLog(text, level="INFO"), recording=self.rec)
        aircraft = self._bodies.get("aircraft")
        position = None
        if aircraft is not None:  # where the aircraft is now (the newest row, sent or not)
            position = aircraft.position_of(self._rows[-1]) if self._rows else aircraft.last_position
        if position is not None:
            rr.log(f"/world/events/{self._events:03d}", rr.Points3D([position], radii=8.0, labels=[name],
                                                                     colors=[(1.0, 0.9, 0.1)]),
                   recording=self.rec)
        self.rec.reset_time()

    def close(self) -> None:
        """Send what is buffered and end the recording (the ``.rrd`` gets its footer), unless the
        sink lingers as a server: then :meth:`stop_serving` ends it."""
        if self.closed:
            return
        self.flush()
        for body in self._bodies.values():
            body.flush()
        self.closed = True
        if not (self.linger and self.serving):
            self.stop_serving()

    def stop_serving(self) -> None:
        """Disconnect every sink: writes the file footer, stops the server. A viewer that went away
        (its window closed, or it could not open one) is said, not raised: the run is on disk."""
        try:
            self.rec.flush()
        except RuntimeError as exc:  # gRPC: the viewer's end of the connection is gone
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            self._say(f"rerun: the viewer at {self.url} went away ({reason}); the run's files are whole")
        self.rec.disconnect()
        self.serving = False


def send_run(sink: RerunSink, run_dir: Path | str, reference: Path | str | None = None) -> None:
    """Send a finished run (``trace.parquet``, the stores' traces under ``stores/<name>/`` and the
    events of ``run.json``) in one batch, and overlay a reference history under
    ``/reference/<panel>/<signal>``; then close the sink.

    Parameters
    ----------
    run_dir
        A run directory.
    reference
        A reference directory holding ``trace.parquet``, or a Parquet file of a trace.

    Raises
    ------
    FileNotFoundError
        ``run_dir`` has no trace, or ``reference`` is neither.
    """
    import pandas as pd

    from sortie.runner.record.run_record import read_run_record
    from sortie.runner.record.trace_writer import read_trace

    run_dir = Path(run_dir)
    trace = read_trace(run_dir)
    try:
        record = read_run_record(run_dir)
    except FileNotFoundError:
        record = None
    signals = [c for c in trace.columns if c != TIME_COLUMN]
    sink.start(signals)
    if reference is not None:
        sink.send_blueprint(reference=True)
    try:
        block = trace[[TIME_COLUMN, *signals]].to_numpy(dtype=np.float64)
        if len(block):
            sink.send_rows(block)
        for store in record.stores if record else []:  # second bodies, drawn from the aircraft's origin
            try:
                store_trace = read_trace(run_dir / "stores" / store["name"])
            except FileNotFoundError:  # never released
                continue
            columns = [c for c in store_trace.columns if c != TIME_COLUMN]
            for row in store_trace[[TIME_COLUMN, *columns]].to_numpy(dtype=np.float64).tolist():
                sink.append_body(store["name"], row, columns)
        for event in record.events if record else []:
            sink.event(event.name, event.time_s, event.detail)
        if record and record.end_time_s is not None:
            sink.event(f"end: {record.status}", record.end_time_s, record.stop_reason)
        elif record and record.status == "killed" and len(trace):  # the last sample that survived
            sink.event("end: killed", float(trace[TIME_COLUMN].iloc[-1]), record.stop_reason)
        if reference is not None:
            path = Path(reference)
            path = path / "trace.parquet" if path.is_dir() else path
            if not path.is_file():
                raise FileNotFoundError(f"{reference}: no reference trace (a directory with trace.parquet, or a .parquet file)")
            ref = pd.read_parquet(path)
            columns = [c for c in ref.columns if c != TIME_COLUMN]
            sink.send_series("reference", columns, ref[[TIME_COLUMN, *columns]].to_numpy(dtype=np.float64),
                             label="reference")
    finally:
        sink.close()


class _Body:
    """One body in the 3-D view: its pose, body axes, outline and flight path from logged rows."""

    def __init__(self, sink: RerunSink, name: str, signals: Sequence[str], color, series_root: str | None = None):
        rr = sink._rr
        self.sink, self.name, self.signals = sink, name, list(signals)
        self.root = f"/world/{entity_name(name)}"
        self.series_root = series_root
        index = {s: i + 1 for i, s in enumerate(self.signals)}
        self.north = next((index[n] for n in _NORTH_COLUMNS if n in index), None)
        self.east = next((index[n] for n in _EAST_COLUMNS if n in index), None)
        self.h = index.get(_H_FT)
        self.angles = []  # (column, factor to rad) of phi, theta, psi
        for axis in ("phi", "theta", "psi"):
            found = find_signal(index, axis, "rad")
            self.angles.append(None if found is None else (index[found.column], found.factor))
        self.drawable = None not in (self.north, self.east, self.h)
        # JSBSim's distances from the start are unsigned: signed by the direction of flight
        direction = [index.get(n) for n in (AIRSPEED_FPS, HEADING_DEG, GAMMA_DEG)]
        self.signer = None
        if self.drawable and self.north == index.get(NORTH_M) and None not in direction[:2]:
            self.signer, self.direction = TrackSigner(), direction
        self.h0_m: float | None = None
        self.segment_points: list[np.ndarray] = []
        self.segment = -1
        self.last_position = None
        self.rows: list = []
        self.color = color
        if self.drawable:
            axes = np.eye(3) * BODY_AXIS_LENGTH_M
            rr.log(f"{self.root}/pose/axes", rr.Arrows3D(vectors=axes, colors=[(1.0, 0, 0), (0, 0.8, 0), (0.2, 0.4, 1.0)],
                                                          labels=["x", "y", "z"]),
                   static=True, recording=sink.rec)
            rr.log(f"{self.root}/pose/outline", rr.LineStrips3D(_OUTLINE_M,
                                                                 colors=[color]),
                   static=True, recording=sink.rec)
        if series_root is not None:
            for signal, path in signal_entities(self.signals, series_root).items():
                rr.log(path, rr.SeriesLines(names=f"{name}: {signal}"), static=True, recording=sink.rec)

    def append(self, row) -> None:
        self.rows.append(row)
        if row[0] - self.rows[0][0] >= self.sink.batch_s:
            self.flush()

    def flush(self) -> None:
        rows, self.rows = self.rows, []
        if rows:
            block = np.asarray(rows, dtype=np.float64)
            rr = self.sink._rr
            times = rr.TimeColumn(TIMELINE, duration=block[:, 0])
            for i, (signal, path) in enumerate(signal_entities(self.signals, self.series_root).items(), start=1):
                rr.send_columns(path, indexes=[times], columns=rr.Scalars.columns(scalars=block[:, i]),
                                recording=self.sink.rec)
            self.send(block)

    def position_of(self, row) -> list[float] | None:
        """The NED position [m] of one row, or None if the body is not drawn."""
        if not self.drawable:
            return None
        if self.h0_m is None:
            self.h0_m = self.height_origin_m(float(row[self.h]) * FT)
        north, east = float(row[self.north]), float(row[self.east])
        if self.signer is not None:  # the signs as of the last rows sent
            north, east = north * self.signer.signs[0], east * self.signer.signs[1]
        return [north, east, -(float(row[self.h]) * FT - self.h0_m)]

    def height_origin_m(self, own_first_h_m: float) -> float:
        """The height [m] drawn at down = 0: the aircraft's first, so a second body is drawn in the
        aircraft's frame (its own first height only when there is no aircraft to go by)."""
        aircraft = self.sink._bodies.get("aircraft")
        if aircraft is None or aircraft is self or not aircraft.drawable:
            return own_first_h_m
        if aircraft.h0_m is None:  # the aircraft's rows may all still be in the buffer
            if not self.sink._rows:
                return own_first_h_m
            aircraft.h0_m = float(self.sink._rows[0][aircraft.h]) * FT
        return aircraft.h0_m

    def send(self, block: np.ndarray) -> None:
        """The pose at every row, and the path extended by these rows."""
        if not self.drawable:
            return
        rr, rec = self.sink._rr, self.sink.rec
        if self.h0_m is None:
            self.h0_m = self.height_origin_m(float(block[0, self.h]) * FT)
        north, east = block[:, self.north], block[:, self.east]
        if self.signer is not None:
            speed, heading, gamma = self.direction
            north, east = self.signer.signed(block[:, 0], north, east, block[:, speed], block[:, heading],
                                             None if gamma is None else block[:, gamma])
        ned = np.column_stack([north, east, -(block[:, self.h] * FT - self.h0_m)])
        times = rr.TimeColumn(TIMELINE, duration=block[:, 0])
        if None not in self.angles:
            phi, theta, psi = (block[:, i] * factor for i, factor in self.angles)
            quaternion = quaternion_ned_from_body(phi, theta, psi)
        else:
            quaternion = np.tile([0.0, 0.0, 0.0, 1.0], (len(block), 1))
        rr.send_columns(f"{self.root}/pose", indexes=[times],
                        columns=rr.Transform3D.columns(translation=ned, quaternion=quaternion), recording=rec)
        # the path: a line strip per PATH_SEGMENT_S, re-sent as it grows, at the block's last time
        t_last = float(block[-1, 0])
        segment = int(t_last // PATH_SEGMENT_S)
        if segment != self.segment:
            self.segment_points = [self.segment_points[-1][-1:]] if self.segment_points else []
            self.segment = segment
        self.segment_points.append(ned)
        rec.set_time(TIMELINE, duration=t_last)
        rr.log(f"{self.root}/path/{segment:04d}", rr.LineStrips3D([np.concatenate(self.segment_points)],
                                                                    colors=[self.color]), recording=rec)
        rec.reset_time()
        self.last_position = ned[-1].tolist()


def build_blueprint(reference: bool = False):
    """The viewer layout: rows like the run plot (controls; Mach, alpha, q, gamma; p, r, beta, phi;
    altitude beside the 3-D view), then the event log. ``reference`` adds ``/reference/<panel>``."""
    import rerun.blueprint as rrb

    def series(panel: str):
        contents = [f"/signals/{panel}/**", f"/bodies/*/{panel}/**"]
        if reference:
            contents.append(f"/reference/{panel}/**")
        return rrb.TimeSeriesView(origin="/", contents=contents, name=_PANEL_TITLES[panel])

    row2 = [series(p[0]) for p in TIME_PANELS if p[4] == 1]
    row3 = [series(p[0]) for p in TIME_PANELS if p[4] == 2]
    world = rrb.Spatial3DView(origin="/world", name="flight path (NED)")
    bottom = rrb.Horizontal(series("altitude"), world,
                            rrb.Vertical(rrb.TextLogView(origin="/events", name="events"), series("other")),
                            column_shares=[1.0, 1.5, 1.0])
    return rrb.Blueprint(rrb.Vertical(series("controls"), rrb.Horizontal(*row2), rrb.Horizontal(*row3), bottom,
                                      row_shares=[1.2, 1.0, 1.0, 1.6]),
                         collapse_panels=True)


def wait_while_serving(sinks: Sequence[RerunSink], wait: bool = True) -> None:
    """Keep lingering servers up until Ctrl-C or SIGTERM (if ``wait``), then end every recording."""
    import signal

    serving = [s for s in sinks if s.serving]
    if serving and wait:
        print(f"rerun: the run is over; still serving on {serving[0].url} -- press Ctrl-C to stop", file=sys.stderr)

        def _stop(signum, frame):
            raise KeyboardInterrupt

        previous = signal.signal(signal.SIGTERM, _stop)
        try:
            while True:
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
        finally:
            signal.signal(signal.SIGTERM, previous)
    for sink in sinks:
        if sink.serving:
            sink.stop_serving()
