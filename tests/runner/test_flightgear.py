"""FlightGear output: JSBSim's own FGNetFDM packets during ``sortie run --flightgear``, and
``sortie replay``'s packets of the recorded trace, both caught on a loopback UDP socket, decoded
and compared with the trace (position and attitude) and with each other (latitude, longitude,
Euler rates)."""

from __future__ import annotations

import math
import socket
from pathlib import Path

import numpy as np
import pytest

from sortie.runner.cli import main
from sortie.runner.record.trace_writer import read_trace
from sortie.runner.viz.fgnetfdm import FG_NET_FDM_VERSION, PACKET_BYTES, decode_fdm, encode_fdm
from sortie.units import FT

pytestmark = pytest.mark.jsbsim  # the module's run flies a JSBSim model

SCENARIO = """\
[scenario]
name = "fg-loop"
description = "a short aileron doublet away from the equator, for the FlightGear tests"
aircraft = "f18"
duration_s = 1.5
rate_hz = 60.0

[initial]
altitude_ft = 5000.0
mach = 0.3
latitude_deg = 37.6
longitude_deg = -122.4
heading_deg = 30.0

[log]
rate_hz = 60.0  # FlightGear output at the log rate: here every step
add = ["velocities/vc-kts", "velocities/h-dot-fps", "velocities/v-north-fps", "velocities/v-east-fps",
       "velocities/v-down-fps", "accelerations/a-pilot-x-ft_sec2", "accelerations/a-pilot-y-ft_sec2",
       "accelerations/a-pilot-z-ft_sec2"]  # beyond the default signals: replay sends them when logged

[[inputs]]
channel = "aileron"
shape = "doublet"
start_s = 0.2
duration_s = 1.0
amplitude_norm = 0.2
"""
WGS84_SEMIMAJOR_M = 6378137.0
FLOAT32_RAD = 1e-6  # attitude is a float in the packet: ~1e-7 relative to angles of order 1 rad


class Listener:
    """A loopback UDP socket that keeps what arrives; :meth:`packets` takes what has arrived."""

    def __init__(self) -> None:
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.socket.bind(("127.0.0.1", 0))
        self.port = self.socket.getsockname()[1]

    def packets(self) -> list[bytes]:
        """Every datagram queued: on loopback a sent datagram is queued before sendto returns."""
        self.socket.setblocking(False)
        received = []
        while True:
            try:
                received.append(self.socket.recv(65536))
            except BlockingIOError:
                return received


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """The scenario flown once with --flightgear: (run folder, trace, JSBSim's decoded packets)."""
    folder = tmp_path_factory.mktemp("flightgear")
    path = folder / "fg-loop.toml"
    path.write_text(SCENARIO, encoding="utf-8")
    listener = Listener()
    status = main(["run", str(path), "--out", str(folder / "runs"), "--no-plot", "--quiet",
                   "--flightgear", f"127.0.0.1:{listener.port}"])
    assert status == 0
    packets = listener.packets()
    assert packets and all(len(p) == PACKET_BYTES for p in packets), {len(p) for p in packets}
    run_dir = folder / "runs" / "fg-loop"
    return run_dir, read_trace(run_dir), [decode_fdm(p) for p in packets]


def field(packets: list[dict], name: str) -> np.ndarray:
    return np.array([p[name] for p in packets])


def assert_matches_trace(packets: list[dict], trace) -> None:
    """Altitude [m] and attitude [rad] of each packet are those of the trace row it stands for."""
    np.testing.assert_allclose(field(packets, "altitude"), trace["position/h-sl-ft"].to_numpy() * FT,
                               rtol=0, atol=1e-6)  # a double in the packet
    np.testing.assert_allclose(field(packets, "agl"), trace["position/h-agl-ft"].to_numpy() * FT,
                               rtol=1e-6)  # a float
    for name in ("phi", "theta", "psi"):
        np.testing.assert_allclose(field(packets, name), np.radians(trace[f"attitude/{name}-deg"].to_numpy()),
                                   rtol=0, atol=FLOAT32_RAD, err_msg=name)


def test_jsbsim_sends_fgnetfdm_of_the_flight(flown) -> None:
    _, trace, packets = flown
    assert {p["version"] for p in packets} == {FG_NET_FDM_VERSION}
    # One packet per step: the first when the initial conditions run (before the trim), then one
    # after each step, the state of trace rows 1.. (row 0 is logged after the trim, before a step).
    assert len(packets) == len(trace)
    assert_matches_trace(packets[1:], trace.iloc[1:])
    assert np.ptp(field(packets, "phi")) > math.radians(1.0)  # the doublet rolls it: a changing state was compared


def test_replay_sends_the_trace(flown, capsys) -> None:
    run_dir, trace, jsbsim_packets = flown
    listener = Listener()
    assert main(["replay", str(run_dir), "--flightgear", f"127.0.0.1:{listener.port}", "--speed", "1000"]) == 0
    assert f"{len(trace)} packets to 127.0.0.1:{listener.port}" in capsys.readouterr().out
    packets = [decode_fdm(p) for p in listener.packets()]
    assert len(packets) == len(trace)
    assert_matches_trace(packets, trace)
    # Position rebuilt from the start point and the distances from it, against JSBSim's own
    # (0.01 m: the distances are arcs on the WGS-84 ellipsoid; 150 m flown here).
    ours, theirs = packets[1:], jsbsim_packets[1:]
    north_m = (field(ours, "latitude") - field(theirs, "latitude")) * WGS84_SEMIMAJOR_M
    east_m = (field(ours, "longitude") - field(theirs, "longitude")) * WGS84_SEMIMAJOR_M * math.cos(math.radians(37.6))
    assert np.max(np.abs(north_m)) < 0.01 and np.max(np.abs(east_m)) < 0.01, (north_m, east_m)
    assert np.hypot(*(np.ptp(field(theirs, k)) for k in ("latitude", "longitude"))) * WGS84_SEMIMAJOR_M > 100.0
    # Euler rates from body rates and attitude, against JSBSim's (both floats).
    for name in ("phidot", "thetadot", "psidot"):
        np.testing.assert_allclose(field(ours, name), field(theirs, name), rtol=0, atol=1e-5, err_msg=name)
    for name in ("alpha", "beta"):
        np.testing.assert_allclose(field(ours, name), field(theirs, name), rtol=0, atol=FLOAT32_RAD, err_msg=name)
    for name in ("vcas", "climb_rate", "v_north", "v_east", "v_down", "A_X_pilot", "A_Y_pilot", "A_Z_pilot"):
        np.testing.assert_allclose(field(ours, name), field(theirs, name), rtol=1e-6, atol=1e-5, err_msg=name)


def test_packet_layout_round_trips() -> None:
    packet = encode_fdm({"latitude": 0.65, "phi": -0.25, "wow": (1, 0, 1), "rudder": 0.5})
    assert len(packet) == PACKET_BYTES == 408  # net_fdm.hxx version 24, no padding
    assert packet[:4] == (24).to_bytes(4, "big")  # network byte order
    fields = decode_fdm(packet)
    assert (fields["latitude"], fields["phi"], fields["wow"], fields["rudder"]) == (0.65, -0.25, (1, 0, 1), 0.5)
    with pytest.raises(ValueError, match="408 bytes"):
        decode_fdm(packet[:-4])
    with pytest.raises(KeyError, match="speed"):
        encode_fdm({"speed": 1.0})


@pytest.mark.parametrize("argv", [["run", "x.toml", "--flightgear", "host:port"],
                                  ["run", "x.toml", "--flightgear", "127.0.0.1:70000"],
                                  ["replay", "nowhere", "--speed", "0"]], ids=["port not a number", "port too large",
                                                                               "speed zero"])
def test_bad_addresses_and_speeds_are_usage_errors(argv: list[str], capsys) -> None:
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert "expected" in capsys.readouterr().err


def test_replay_of_a_folder_without_a_run_is_bad_input(tmp_path: Path, capsys) -> None:
    assert main(["replay", str(tmp_path), "--flightgear", "127.0.0.1:5550"]) == 2
    assert "run.json" in capsys.readouterr().err
