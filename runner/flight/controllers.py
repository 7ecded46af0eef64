"""Pilot-model controllers: small PI(D) loops a scenario switches on with ``[[controllers]]``.

Each controller adds its command on top of the value its command property had when it started
(the trimmed command), clipped to the command's range, and updates once per integration step:

==========================  ===========================  ========================  ==================
kind                        holds                        writes                    target unit
==========================  ===========================  ========================  ==================
``altitude-hold``           ``position/h-sl-ft``         ``fcs/elevator-cmd-norm``  ft
``pitch-attitude-hold``     ``attitude/theta-deg``       ``fcs/elevator-cmd-norm``  deg
``airspeed-hold``           ``velocities/vtrue-kts``     ``fcs/throttle-cmd-norm``  kt (true airspeed)
``wings-level``             ``attitude/phi-deg``         ``fcs/aileron-cmd-norm``   deg (bank angle)
``heading-hold``            ``attitude/psi-deg``         ``fcs/rudder-cmd-norm``    deg (true heading)
``glide-path``              wheel height on a glide path  ``fcs/elevator-cmd-norm``  (none: see below)
==========================  ===========================  ========================  ==================

``glide-path`` flies a landing in three phases, all through the same pitch-attitude inner loop:

1. approach: a straight glide path of ``glide_slope_deg`` down to the runway at
   ``aim_distance_m`` along the ground from the start (``position/distance-from-start-mag-mt``);
   it commands the sink rate of the path plus ``height_gain`` times the height error;
2. flare, once the wheels are ``flare_height_ft`` above the runway: an exponential flare, sink
   rate = wheel height / tau + ``touchdown_sink_fps``, tau continuing the approach's sink rate;
3. derotation, from the first wheel contact: the pitch attitude is lowered at
   ``derotation_rate_deg_s`` to ``ground_pitch_deg``;
4. roll-out, from then on: the elevator command is back at its start value (stick neutral).

The wheel height is ``position/h-agl-ft`` minus ``gear_height_ft`` (the CG's height above the
wheels' bottom, the uncompressed gear); the sink-rate loop commands pitch attitude changes
(``kp`` deg per ft/s, ``ki`` deg per ft), limited to ``max_pitch_change_deg``.

Gains are positive numbers; the sign of each channel is applied here (sortie's conventions:
elevator command > 0 is stick forward, nose down; aileron command > 0 is stick right; throttle
0..1). The integrators have anti-windup: an integrator is held while the output it feeds is
saturated and its error would drive it further into saturation.

Only property nodes are used (``get_double_value`` / ``set_double_value``), so the classes run on
anything that offers ``get_property_manager().get_node(name)``.
"""

from __future__ import annotations

import math

from sortie.runner.scenario.model import Controller
from sortie.runner.scenario.pilot_models import (
    COMMAND_RANGES,
    COMMANDS,
    DEFAULT_TARGETS,
    MEASURED,
)
from sortie.units import FT

# times 1/FT rather than divided by FT: the last bit the landing references were flown with
_FT_PER_M = 1.0 / FT


def _clip(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


class _PI:
    """u = kp e + ki integral(e) - kd rate, clipped to [low, high]; the integral is held while the
    output is saturated and e would push it further."""

    def __init__(self, kp: float, ki: float, kd: float, low: float, high: float) -> None:
        self.kp, self.ki, self.kd, self.low, self.high = kp, ki, kd, low, high
        self.integral = 0.0
        self.saturated = False  # whether the last output was clipped

    def output(self, error: float, rate: float, dt: float, hold: bool = False) -> float:
        """The output for ``error`` and the measured ``rate``; ``hold`` freezes the integral."""
        raw = self.kp * error + self.ki * self.integral - self.kd * rate
        self.saturated = not self.low <= raw <= self.high
        winding_up = (raw > self.high and error > 0.0) or (raw < self.low and error < 0.0)
        if self.ki and not (hold or winding_up):
            self.integral += error * dt
        return _clip(raw, self.low, self.high)


class ActiveController:
    """A scenario controller in the run: waits for its start, then updates every step.

    Parameters
    ----------
    spec
        The parsed ``[[controllers]]`` entry (kind, start, target, complete gains).
    fdm
        The JSBSim executive (only its property manager is used).
    """

    def __init__(self, spec: Controller, fdm) -> None:
        self.spec = spec
        self.start_s = spec.start_s
        manager = fdm.get_property_manager()
        self.command = manager.get_node(COMMANDS[spec.kind])
        self.reads = [manager.get_node(name).get_double_value for name in MEASURED[spec.kind]]
        self.low, self.high = COMMAND_RANGES[COMMANDS[spec.kind]]
        self.started = False
        self.stopped = False
        self.target = spec.target
        self.base = 0.0

    def update(self, t: float, dt: float) -> bool:
        """Write the command for time ``t`` [s] (step ``dt`` [s]); return whether it is running."""
        if self.stopped or self.start_s is None or t < self.start_s - 1e-9:
            return False
        if not self.started:
            self._start()
        self.command.set_double_value(_clip(self.base + self._offset(dt), self.low, self.high))
        return True

    def stop(self) -> None:
        """Stop for good: the command keeps its last value."""
        self.stopped = True

    def _start(self) -> None:
        self.started = True
        self.base = self.command.get_double_value()
        if self.target is None:
            self.target = DEFAULT_TARGETS.get(self.spec.kind, self.reads[0]())
        g = self.spec.gains
        # the loops' output limits: the room between the start command and the command range
        room = (self.low - self.base, self.high - self.base)
        kind = self.spec.kind
        if kind in ("pitch-attitude-hold", "altitude-hold", "glide-path"):
            prefix = "" if kind == "pitch-attitude-hold" else "pitch_"
            # elevator: stick aft (< 0) raises the nose, so the loop runs on -command
            self.pitch = _PI(g[prefix + "kp"], g[prefix + "ki"], g[prefix + "kd"], -room[1], -room[0])
        if kind == "altitude-hold":
            self.theta0 = self.reads[2]()
            limit = g["max_pitch_change_deg"]
            self.altitude = _PI(g["kp"], g["ki"], g["kd"], -limit, limit)
        elif kind == "glide-path":
            self.theta0 = self.reads[2]()
            limit = g["max_pitch_change_deg"]
            self.sink = _PI(g["kp"], g["ki"], 0.0, -limit, limit)
            self.phase, self.tau_s, self.derotation = "approach", None, None
        elif kind == "airspeed-hold":
            self.speed = _PI(g["kp"], g["ki"], 0.0, *room)
        elif kind == "wings-level":
            self.roll = _PI(g["kp"], g["ki"], g["kd"], *room)
        elif kind == "heading-hold":
            self.yaw = _PI(g["kp"], g["ki"], g["kd"], *room)

    def _glide_pitch_deg(self, dt: float) -> float | None:
        """The glide-path controller's pitch command [deg] for its phase (None: roll-out)."""
        g, read = self.spec.gains, self.reads
        wheel_ft = read[0]() - g["gear_height_ft"]
        theta = read[2]()
        if self.phase in ("approach", "flare") and wheel_ft <= 0.0:
            self.phase, self.derotation = "derotation", theta
        if self.phase == "derotation":
            self.derotation -= g["derotation_rate_deg_s"] * dt
            if self.derotation <= g["ground_pitch_deg"]:
                self.phase = "rollout"
            return self.derotation
        if self.phase == "rollout":
            return None
        slope = math.tan(math.radians(g["glide_slope_deg"]))
        path_sink_fps = read[5]() * slope
        if self.phase == "approach" and wheel_ft <= g["flare_height_ft"]:
            self.phase = "flare"
            self.tau_s = g["flare_height_ft"] / max(path_sink_fps - g["touchdown_sink_fps"], 1e-3)
        if self.phase == "flare":
            hdot_cmd = -(wheel_ft / self.tau_s + g["touchdown_sink_fps"])
        else:
            path_ft = (g["aim_distance_m"] - read[4]()) * _FT_PER_M * slope
            hdot_cmd = -path_sink_fps + g["height_gain"] * (path_ft - wheel_ft)
        # the sink-rate integral is held while the elevator is saturated
        return self.theta0 + self.sink.output(hdot_cmd - read[1](), 0.0, dt, hold=self.pitch.saturated)

    def _offset(self, dt: float) -> float:
        kind, read = self.spec.kind, self.reads
        if kind == "pitch-attitude-hold":
            return -self.pitch.output(self.target - read[0](), math.degrees(read[1]()), dt)
        if kind == "altitude-hold":
            h, hdot, theta, q = (r() for r in read)
            # the outer integral is held while the elevator is saturated (it can give no more)
            theta_cmd = self.theta0 + self.altitude.output(self.target - h, hdot, dt, hold=self.pitch.saturated)
            return -self.pitch.output(theta_cmd - theta, math.degrees(q), dt)
        if kind == "glide-path":
            pitch_deg = self._glide_pitch_deg(dt)
            if pitch_deg is None:
                return 0.0
            return -self.pitch.output(pitch_deg - read[2](), math.degrees(read[3]()), dt)
        if kind == "airspeed-hold":
            return self.speed.output(self.target - read[0](), 0.0, dt)
        if kind == "heading-hold":
            error_deg = (self.target - read[0]() + 180.0) % 360.0 - 180.0  # the short way round
            return self.yaw.output(error_deg, math.degrees(read[1]()), dt)
        return self.roll.output(self.target - read[0](), math.degrees(read[1]()), dt)
