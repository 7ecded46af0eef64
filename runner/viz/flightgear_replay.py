"""A recorded run sent to FlightGear: one FGNetFDM packet per trace row, at real time or N times it.

What a run's trace holds of what FGNetFDM carries (docs/flightgear.md): position (latitude and
longitude from the scenario's start point and ``position/distance-from-start-{lat,lon}-mt``,
altitude, height above ground), attitude, angle of attack and sideslip, Euler rates (from the body
rates and the attitude) and the pilot's normalised commands in place of the surface positions.
Not in a trace, so sent as 0: calibrated airspeed, climb rate, NED velocities, pilot
accelerations (each sent when the scenario logs it), engine, fuel and gear states.
"""

from __future__ import annotations

import math
import socket
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from sortie.errors import AnalysisError
from sortie.runner.record.run_record import read_run_record
from sortie.runner.record.trace_writer import read_trace
from sortie.runner.viz.fgnetfdm import encode_fdm
from sortie.trace import TIME_COLUMN
from sortie.units import FT

# FGNetFDM field -> the trace column it is made of, and the factor to its unit.
_DIRECT = {
    "altitude": ("position/h-sl-ft", FT), "agl": ("position/h-agl-ft", FT),
    "phi": ("attitude/phi-deg", math.pi / 180), "theta": ("attitude/theta-deg", math.pi / 180),
    "psi": ("attitude/psi-deg", math.pi / 180), "alpha": ("aero/alpha-deg", math.pi / 180),
    "beta": ("aero/beta-deg", math.pi / 180), "slip_deg": ("aero/beta-deg", 1.0),
    "elevator": ("fcs/elevator-cmd-norm", 1.0), "elevator_trim_tab": ("fcs/pitch-trim-cmd-norm", 1.0),
    "left_aileron": ("fcs/aileron-cmd-norm", 1.0), "right_aileron": ("fcs/aileron-cmd-norm", 1.0),
    "rudder": ("fcs/rudder-cmd-norm", 1.0),
    # not in the default signals: sent when a scenario logs them ([log] add), in JSBSim's own output's units
    "vcas": ("velocities/vc-kts", 1.0), "climb_rate": ("velocities/h-dot-fps", 1.0),
    "v_north": ("velocities/v-north-fps", 1.0), "v_east": ("velocities/v-east-fps", 1.0),
    "v_down": ("velocities/v-down-fps", 1.0), "A_X_pilot": ("accelerations/a-pilot-x-ft_sec2", 1.0),
    "A_Y_pilot": ("accelerations/a-pilot-y-ft_sec2", 1.0), "A_Z_pilot": ("accelerations/a-pilot-z-ft_sec2", 1.0),
}
REQUIRED_COLUMNS = ("position/h-sl-ft", "attitude/phi-deg", "attitude/theta-deg", "attitude/psi-deg",
                    "position/distance-from-start-lat-mt", "position/distance-from-start-lon-mt")
_RATES = ("velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec")


@dataclass(frozen=True)
class Ellipsoid:
    """The planet's shape [m]: JSBSim's relative positions are arcs on it from the start point."""

    semimajor_m: float
    semiminor_m: float

    def radii_m(self, latitude_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The meridian and prime-vertical radii of curvature at ``latitude_rad``."""
        e2 = 1.0 - (self.semiminor_m / self.semimajor_m) ** 2
        w = np.sqrt(1.0 - e2 * np.sin(latitude_rad) ** 2)
        return self.semimajor_m * (1.0 - e2) / w ** 3, self.semimajor_m / w


def trace_packets(trace: pd.DataFrame, start_latitude_deg: float, start_longitude_deg: float,
                  ellipsoid: Ellipsoid) -> list[dict[str, float]]:
    """The FGNetFDM fields of every row of ``trace``, in order.

    Raises
    ------
    AnalysisError
        The trace lacks a column position or attitude needs (:data:`REQUIRED_COLUMNS`).
    """
    missing = [c for c in REQUIRED_COLUMNS if c not in trace.columns]
    if missing:
        raise AnalysisError(f"the trace has no {', '.join(missing)}; expected sortie's default signals "
                            "(position and attitude) to send to FlightGear")
    lat0 = math.radians(start_latitude_deg)
    meridian_m, _ = ellipsoid.radii_m(np.array(lat0))
    latitude = lat0 + trace["position/distance-from-start-lat-mt"].to_numpy() / meridian_m
    _, normal_m = ellipsoid.radii_m(latitude)
    longitude = math.radians(start_longitude_deg) + (
        trace["position/distance-from-start-lon-mt"].to_numpy() / (normal_m * np.cos(latitude)))
    columns: dict[str, np.ndarray] = {"latitude": latitude, "longitude": longitude}
    for field, (column, factor) in _DIRECT.items():
        if column in trace.columns:
            columns[field] = trace[column].to_numpy() * factor
    if all(c in trace.columns for c in _RATES):
        columns.update(euler_rates(*(trace[c].to_numpy() for c in _RATES), columns["phi"], columns["theta"]))
    names = list(columns)
    return [dict(zip(names, map(float, row))) for row in zip(*columns.values())]


def euler_rates(p: np.ndarray, q: np.ndarray, r: np.ndarray, phi: np.ndarray, theta: np.ndarray
                ) -> Mapping[str, np.ndarray]:
    """Roll, pitch and yaw rates [rad/s] of the Euler angles from body rates [rad/s] and attitude [rad]."""
    sin_phi, cos_phi = np.sin(phi), np.cos(phi)
    return {"phidot": p + (q * sin_phi + r * cos_phi) * np.tan(theta), "thetadot": q * cos_phi - r * sin_phi,
            "psidot": (q * sin_phi + r * cos_phi) / np.cos(theta)}


def replay_to_flightgear(run_dir: Path | str, host: str, port: int, speed: float, ellipsoid: Ellipsoid,
                         on_packet: Callable[[int, int], None] | None = None) -> int:
    """Send a run's trace to FlightGear at ``host:port`` (UDP), ``speed`` times real time; returns the packet count.

    Parameters
    ----------
    run_dir
        A run folder (``trace.parquet`` and ``run.json`` of a scenario run).
    speed
        How many times faster than simulated time [-]: 1 is real time.
    ellipsoid
        The planet the run flew over (its scenario's ``[planet]``).
    on_packet
        Called after each packet with (packets sent, packets in all).

    Raises
    ------
    AnalysisError
        The run is not a scenario run (a JSBSim script's record has no start position) or its
        trace lacks position or attitude.
    OSError
        ``host`` cannot be resolved or the packets cannot be sent.
    """
    run_dir = Path(run_dir)
    record = read_run_record(run_dir)
    initial = record.scenario.get("initial") if isinstance(record.scenario, dict) else None
    if not isinstance(initial, dict) or "latitude_deg" not in initial:
        raise AnalysisError(f"{run_dir}: run.json has no scenario start position (initial.latitude_deg); "
                            "expected the run of a scenario file")
    trace = read_trace(run_dir)
    packets = trace_packets(trace, initial["latitude_deg"], initial.get("longitude_deg", 0.0), ellipsoid)
    times_s = trace[TIME_COLUMN].to_numpy()
    family, _, _, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)[0]
    with socket.socket(family, socket.SOCK_DGRAM) as sender:
        for index, data in enumerate(_paced(packets, times_s, speed)):
            sender.sendto(data, address)
            if on_packet is not None:
                on_packet(index + 1, len(packets))
    return len(packets)


def _paced(packets: list[dict[str, float]], times_s: np.ndarray, speed: float) -> Iterator[bytes]:
    """Each packet, encoded, when its row's time has come (wall clock ``speed`` times sim time)."""
    started = time.monotonic()
    for fields, time_s in zip(packets, times_s):
        due = started + (time_s - times_s[0]) / speed
        wait = due - time.monotonic()
        if wait > 0:
            time.sleep(wait)  # pacing the sender, as FlightGear expects packets at the flight's rate
        yield encode_fdm(fields)
