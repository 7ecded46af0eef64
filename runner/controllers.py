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
==========================  ===========================  ========================  ==================

Gains are positive numbers; the sign of each channel is applied here (sortie's conventions:
elevator command > 0 is stick forward, nose down; aileron command > 0 is stick right; throttle
0..1). The integrators have anti-windup: an integrator is held while the output it feeds is
saturated and its error would drive it further into saturation.

Only property nodes are used (``get_double_value`` / ``set_double_value``), so the classes run on
anything that offers ``get_property_manager().get_node(name)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # runner.scenario imports this module's tables
    from runner.scenario import Controller

ELEVATOR, AILERON, THROTTLE = "fcs/elevator-cmd-norm", "fcs/aileron-cmd-norm", "fcs/throttle-cmd-norm"
THETA, Q, H, HDOT = "attitude/theta-deg", "velocities/q-rad_sec", "position/h-sl-ft", "velocities/h-dot-fps"
PHI, P, VT = "attitude/phi-deg", "velocities/p-rad_sec", "velocities/vtrue-kts"
RAD_TO_DEG = 57.29577951308232

# kind -> gain name -> default (units in the comments; documented in docs/scenarios.md).
# Tuned on the F-18 low-alpha model at Mach 0.3, 5000 ft (scenarios/f18-elevator-pulse.toml's
# condition); tests/runner/test_controllers.py checks what they achieve there.
DEFAULT_GAINS: Mapping[str, Mapping[str, float]] = MappingProxyType({
    "altitude-hold": MappingProxyType({
        "kp": 0.2, "ki": 0.02, "kd": 0.4,  # outer loop: deg of pitch per ft, per ft s, per ft/s
        "pitch_kp": 0.15, "pitch_ki": 0.05, "pitch_kd": 0.15,  # inner loop, as pitch-attitude-hold
        "max_pitch_change_deg": 40.0,  # limit on the pitch command's change from its start value
    }),
    "pitch-attitude-hold": MappingProxyType({"kp": 0.15, "ki": 0.05, "kd": 0.15}),  # per deg, deg s, deg/s
    "airspeed-hold": MappingProxyType({"kp": 0.1, "ki": 0.02}),  # throttle per kt, per kt s
    "wings-level": MappingProxyType({"kp": 0.05, "ki": 0.0, "kd": 0.05}),  # aileron per deg, deg s, deg/s
})
CONTROLLER_KINDS = tuple(DEFAULT_GAINS)
COMMANDS = MappingProxyType({
    "altitude-hold": ELEVATOR, "pitch-attitude-hold": ELEVATOR, "airspeed-hold": THROTTLE, "wings-level": AILERON,
})
COMMAND_RANGES = MappingProxyType({ELEVATOR: (-1.0, 1.0), AILERON: (-1.0, 1.0), THROTTLE: (0.0, 1.0)})
MEASURED = MappingProxyType({  # the properties each kind reads (the first is the held quantity)
    "altitude-hold": (H, HDOT, THETA, Q),
    "pitch-attitude-hold": (THETA, Q),
    "airspeed-hold": (VT,),
    "wings-level": (PHI, P),
})
TARGET_UNITS = MappingProxyType({
    "altitude-hold": "ft", "pitch-attitude-hold": "deg", "airspeed-hold": "kt", "wings-level": "deg",
})
# Targets that do not default to the value at the start: wings-level holds the wings level.
DEFAULT_TARGETS = MappingProxyType({"wings-level": 0.0})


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
        self.target = spec.target
        self.base = 0.0

    def update(self, t: float, dt: float) -> bool:
        """Write the command for time ``t`` [s] (step ``dt`` [s]); return whether it is running."""
        if self.start_s is None or t < self.start_s - 1e-9:
            return False
        if not self.started:
            self._start()
        self.command.set_double_value(_clip(self.base + self._offset(dt), self.low, self.high))
        return True

    def _start(self) -> None:
        self.started = True
        self.base = self.command.get_double_value()
        if self.target is None:
            self.target = DEFAULT_TARGETS.get(self.spec.kind, self.reads[0]())
        g = self.spec.gains
        # the loops' output limits: the room between the start command and the command range
        room = (self.low - self.base, self.high - self.base)
        kind = self.spec.kind
        if kind in ("pitch-attitude-hold", "altitude-hold"):
            prefix = "pitch_" if kind == "altitude-hold" else ""
            # elevator: stick aft (< 0) raises the nose, so the loop runs on -command
            self.pitch = _PI(g[prefix + "kp"], g[prefix + "ki"], g[prefix + "kd"], -room[1], -room[0])
        if kind == "altitude-hold":
            self.theta0 = self.reads[2]()
            limit = g["max_pitch_change_deg"]
            self.altitude = _PI(g["kp"], g["ki"], g["kd"], -limit, limit)
        elif kind == "airspeed-hold":
            self.speed = _PI(g["kp"], g["ki"], 0.0, *room)
        elif kind == "wings-level":
            self.roll = _PI(g["kp"], g["ki"], g["kd"], *room)

    def _offset(self, dt: float) -> float:
        kind, read = self.spec.kind, self.reads
        if kind == "pitch-attitude-hold":
            return -self.pitch.output(self.target - read[0](), read[1]() * RAD_TO_DEG, dt)
        if kind == "altitude-hold":
            h, hdot, theta, q = (r() for r in read)
            # the outer integral is held while the elevator is saturated (it can give no more)
            theta_cmd = self.theta0 + self.altitude.output(self.target - h, hdot, dt, hold=self.pitch.saturated)
            return -self.pitch.output(theta_cmd - theta, q * RAD_TO_DEG, dt)
        if kind == "airspeed-hold":
            return self.speed.output(self.target - read[0](), 0.0, dt)
        return self.roll.output(self.target - read[0](), read[1]() * RAD_TO_DEG, dt)
