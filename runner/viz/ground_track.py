"""North and east of the start from JSBSim's distances, which are unsigned.

``position/distance-from-start-lat-mt`` and ``-lon-mt`` are magnitudes: a turn to the west shows
as east. Their signs come from the integrated direction of flight (true airspeed along the
heading, times the cosine of the flight-path angle when it is logged), which needs no wind to be
right in sign; the magnitudes stay JSBSim's.
"""

from __future__ import annotations

import numpy as np

NORTH_M, EAST_M = "position/distance-from-start-lat-mt", "position/distance-from-start-lon-mt"
AIRSPEED_FPS, HEADING_DEG, GAMMA_DEG = "velocities/vt-fps", "attitude/psi-deg", "flight-path/gamma-deg"


class TrackSigner:
    """Signs the unsigned distances block after block (a whole trace, or a live stream)."""

    def __init__(self) -> None:
        self.travelled = np.zeros(2)  # north, east integrated to the last row seen [ft]
        self.last: np.ndarray | None = None  # time [s], v_north, v_east [ft/s] of that row
        self.signs = np.ones(2)  # at that row

    def signed(self, time_s, north_m, east_m, airspeed_fps, heading_deg, gamma_deg=None
               ) -> tuple[np.ndarray, np.ndarray]:
        """North and east [m] of these rows, in time order after the rows seen before."""
        time_s = np.asarray(time_s, dtype=np.float64)
        if time_s.size == 0:
            return np.asarray(north_m, dtype=np.float64), np.asarray(east_m, dtype=np.float64)
        horizontal_fps = np.asarray(airspeed_fps, dtype=np.float64)
        if gamma_deg is not None:
            horizontal_fps = horizontal_fps * np.cos(np.radians(np.asarray(gamma_deg, dtype=np.float64)))
        psi = np.radians(np.asarray(heading_deg, dtype=np.float64))
        rows = np.column_stack([time_s, horizontal_fps * np.cos(psi), horizontal_fps * np.sin(psi)])
        if self.last is not None:
            rows = np.vstack([self.last, rows])
        steps = 0.5 * (rows[1:, 1:] + rows[:-1, 1:]) * np.diff(rows[:, 0])[:, None]
        travelled = self.travelled + np.cumsum(steps, axis=0)
        if self.last is None:  # the first row is the start
            travelled = np.vstack([np.zeros((1, 2)), travelled])
        signs = np.where(travelled < 0.0, -1.0, 1.0)
        self.travelled, self.last, self.signs = travelled[-1], rows[-1], signs[-1]
        return (np.asarray(north_m, dtype=np.float64) * signs[:, 0],
                np.asarray(east_m, dtype=np.float64) * signs[:, 1])
