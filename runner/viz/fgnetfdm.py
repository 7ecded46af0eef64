"""FlightGear's native FDM packet, ``FGNetFDM`` version 24: the layout JSBSim's ``net_fdm.hxx`` defines.

FlightGear's ``--native-fdm=socket,in,RATE,,PORT,udp`` reads these packets and draws the aircraft
where they say. ``sortie run --flightgear`` leaves sending them to JSBSim's own output
(``FGOutputFG``); ``sortie replay`` sends a recorded trace, so it encodes them here. Every field
is in network byte order (big-endian), with no padding (408 bytes).
"""

from __future__ import annotations

import struct
from collections.abc import Mapping

FG_NET_FDM_VERSION = 24
MAX_ENGINES, MAX_WHEELS, MAX_TANKS = 4, 3, 4

# (name, struct code, count) in the order of net_fdm.hxx; units as there: radians, metres,
# ft/s and ft/s^2, normalised surface positions.
_FIELDS = (
    ("version", "I", 1), ("padding", "I", 1),
    ("longitude", "d", 1), ("latitude", "d", 1), ("altitude", "d", 1),  # geodetic [rad] as named; ASL [m]
    ("agl", "f", 1), ("phi", "f", 1), ("theta", "f", 1), ("psi", "f", 1), ("alpha", "f", 1), ("beta", "f", 1),
    ("phidot", "f", 1), ("thetadot", "f", 1), ("psidot", "f", 1), ("vcas", "f", 1), ("climb_rate", "f", 1),
    ("v_north", "f", 1), ("v_east", "f", 1), ("v_down", "f", 1),
    ("v_wind_body_north", "f", 1), ("v_wind_body_east", "f", 1), ("v_wind_body_down", "f", 1),
    ("A_X_pilot", "f", 1), ("A_Y_pilot", "f", 1), ("A_Z_pilot", "f", 1),
    ("stall_warning", "f", 1), ("slip_deg", "f", 1),
    ("num_engines", "I", 1), ("eng_state", "I", MAX_ENGINES),
    *((name, "f", MAX_ENGINES) for name in ("rpm", "fuel_flow", "fuel_px", "egt", "cht", "mp_osi", "tit",
                                           "oil_temp", "oil_px")),
    ("num_tanks", "I", 1), ("fuel_quantity", "f", MAX_TANKS),
    ("num_wheels", "I", 1), ("wow", "I", MAX_WHEELS),
    ("gear_pos", "f", MAX_WHEELS), ("gear_steer", "f", MAX_WHEELS), ("gear_compression", "f", MAX_WHEELS),
    ("cur_time", "I", 1), ("warp", "i", 1), ("visibility", "f", 1),
    *((name, "f", 1) for name in ("elevator", "elevator_trim_tab", "left_flap", "right_flap", "left_aileron",
                                  "right_aileron", "rudder", "nose_wheel", "speedbrake", "spoilers")),
)
_STRUCT = struct.Struct(">" + "".join(f"{count}{code}" for _, code, count in _FIELDS))
PACKET_BYTES = _STRUCT.size
FIELD_NAMES = tuple(name for name, _, _ in _FIELDS)


def encode_fdm(values: Mapping[str, float | tuple]) -> bytes:
    """One packet: the given fields (an array field as a tuple of its length), every other one 0.

    Raises
    ------
    KeyError
        A name that is not a field of FGNetFDM.
    """
    unknown = set(values) - set(FIELD_NAMES)
    if unknown:
        raise KeyError(f"not FGNetFDM fields: {', '.join(sorted(unknown))}")
    flat: list[float | int] = []
    for name, code, count in _FIELDS:
        value = FG_NET_FDM_VERSION if name == "version" else values.get(name, (0,) * count if count > 1 else 0)
        items = tuple(value) if count > 1 else (value,)
        if len(items) != count:
            raise ValueError(f"FGNetFDM field {name}: {len(items)} values, expected {count}")
        flat.extend(int(v) if code in "Ii" else float(v) for v in items)
    return _STRUCT.pack(*flat)


def decode_fdm(packet: bytes) -> dict[str, float | tuple]:
    """A packet's fields by name (array fields as tuples).

    Raises
    ------
    ValueError
        The packet is not a version-24 FGNetFDM (its length or version differ).
    """
    if len(packet) != PACKET_BYTES:
        raise ValueError(f"an FGNetFDM packet has {PACKET_BYTES} bytes, this one {len(packet)}")
    flat = _STRUCT.unpack(packet)
    fields: dict[str, float | tuple] = {}
    at = 0
    for name, _, count in _FIELDS:
        fields[name] = flat[at] if count == 1 else tuple(flat[at:at + count])
        at += count
    if fields["version"] != FG_NET_FDM_VERSION:
        raise ValueError(f"FGNetFDM version {fields['version']}, expected {FG_NET_FDM_VERSION}")
    return fields
