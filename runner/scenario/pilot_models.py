"""The pilot models a scenario can switch on: their kinds, commands, measured signals, gains and units.

The loops themselves fly in :mod:`sortie.runner.flight.controllers`.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from sortie.runner.scenario.model import CHANNEL_TARGETS

ELEVATOR, AILERON, RUDDER, THROTTLE = (CHANNEL_TARGETS[c] for c in ("elevator", "aileron", "rudder", "throttle"))
PSI, R = "attitude/psi-deg", "velocities/r-rad_sec"
THETA, Q, H, HDOT = "attitude/theta-deg", "velocities/q-rad_sec", "position/h-sl-ft", "velocities/h-dot-fps"
PHI, P, VT = "attitude/phi-deg", "velocities/p-rad_sec", "velocities/vtrue-kts"
HAGL, DISTANCE, VG = "position/h-agl-ft", "position/distance-from-start-mag-mt", "velocities/vg-fps"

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
    # the pedals: rudder, and on sortie models with gear the nose wheel (a runway's centre line)
    "heading-hold": MappingProxyType({"kp": 0.1, "ki": 0.01, "kd": 0.3}),  # rudder per deg, deg s, deg/s
    "glide-path": MappingProxyType({
        "kp": 1.0, "ki": 0.2,  # sink-rate loop: deg of pitch per ft/s, per ft
        "pitch_kp": 0.15, "pitch_ki": 0.05, "pitch_kd": 0.15,  # inner loop, as pitch-attitude-hold
        "max_pitch_change_deg": 15.0,  # limit on the pitch command's change from its start value
        "glide_slope_deg": 3.0, "aim_distance_m": 3000.0, "height_gain": 0.2,  # approach (height_gain: 1/s)
        "flare_height_ft": 50.0, "touchdown_sink_fps": 2.0,  # flare
        "derotation_rate_deg_s": 2.0, "ground_pitch_deg": 0.0,  # after touchdown
        "gear_height_ft": 6.56,  # F-18: CG 2.0 m above the bottom of the uncompressed wheels
    }),
})
CONTROLLER_KINDS = tuple(DEFAULT_GAINS)
COMMANDS = MappingProxyType({
    "altitude-hold": ELEVATOR, "pitch-attitude-hold": ELEVATOR, "airspeed-hold": THROTTLE, "wings-level": AILERON,
    "heading-hold": RUDDER, "glide-path": ELEVATOR,
})
COMMAND_RANGES = MappingProxyType({ELEVATOR: (-1.0, 1.0), AILERON: (-1.0, 1.0), RUDDER: (-1.0, 1.0),
                                   THROTTLE: (0.0, 1.0)})
MEASURED = MappingProxyType({  # the properties each kind reads (the first is the held quantity)
    "altitude-hold": (H, HDOT, THETA, Q),
    "pitch-attitude-hold": (THETA, Q),
    "airspeed-hold": (VT,),
    "wings-level": (PHI, P),
    "heading-hold": (PSI, R),
    "glide-path": (HAGL, HDOT, THETA, Q, DISTANCE, VG),
})
TARGET_UNITS = MappingProxyType({
    "altitude-hold": "ft", "pitch-attitude-hold": "deg", "airspeed-hold": "kt", "wings-level": "deg",
    "heading-hold": "deg",
    "glide-path": "",  # takes no target: the path is in its gains
})
# Targets that do not default to the value at the start: wings-level holds the wings level.
DEFAULT_TARGETS = MappingProxyType({"wings-level": 0.0})
