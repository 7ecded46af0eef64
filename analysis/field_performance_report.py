"""A take-off or landing report as ``run.json`` holds it: the measured figures against the lab
manual's estimate (made by :mod:`sortie.runner.studies.field_performance`), written and read back.

Pure data, so the run record reads it without the study that makes it.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from sortie.analysis.field_performance import LandingEstimate, LandingPerformance, TakeoffEstimate, TakeoffPerformance
from sortie.io import jsonable
from sortie.schema import Reader, key_path

_TAKEOFF_RATIOS = ("ground_roll", "liftoff_speed", "ground_roll_at_simulated_liftoff_speed")
_LANDING_RATIOS = ("ground_roll", "touchdown_speed", "ground_roll_at_simulated_touchdown_speed")


@dataclass(frozen=True)
class AtSimulatedSpeed:
    """The manual's ground roll with the simulated lift-off (touchdown) speed in place of its own,
    S = W V^2 / (2 g F(0.7 V)), with the forces at 0.7 V (SI). The fields of the other kind are None."""

    speed_mps: float  # the simulated V_LO (V_T)
    average_speed_mps: float  # 0.7 V, where the forces were read
    thrust_n: float | None = None  # take-off
    reverse_thrust_n: float | None = None  # landing
    drag_n: float | None = None
    lift_n: float | None = None
    rolling_friction: float | None = None  # take-off
    braking_friction: float | None = None  # landing
    net_force_n: float | None = None  # take-off: T - D - mu_r (W - L)
    decelerating_force_n: float | None = None  # landing: T_R + D + mu_r (W - L)
    ground_roll_m: float | None = None

    def to_dict(self) -> dict:
        """The fields this kind has (those not None), NaN as None."""
        return jsonable({f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                         if getattr(self, f.name) is not None})


@dataclass(frozen=True)
class FieldPerformanceReport:
    """A take-off or landing measured from a run, against the manual's estimate (``run.json``'s
    ``field_performance``)."""

    kind: str  # "takeoff" or "landing"
    cl_max: float
    cl_max_source: str  # where cl_max came from, in words
    measured: TakeoffPerformance | LandingPerformance
    estimate: TakeoffEstimate | LandingEstimate  # at the manual's V_LO = 1.2 V_stall (V_T = 1.3 V_stall)
    estimate_at_simulated_speed: AtSimulatedSpeed
    ratios: Mapping[str, float]  # measured / estimated: ground roll, speed, ground roll at the simulated speed

    def to_dict(self) -> dict:
        return jsonable({"kind": self.kind, "cl_max": self.cl_max, "cl_max_source": self.cl_max_source,
                         "measured": self.measured, "estimate": self.estimate,
                         "estimate_at_simulated_speed": self.estimate_at_simulated_speed, "ratios": self.ratios})


@dataclass(frozen=True)
class FieldPerformanceFailure:
    """Why a run's take-off or landing could not be measured (no lift-off, no stop, ...)."""

    kind: str
    error: str

    def to_dict(self) -> dict:
        return {"kind": self.kind, "error": self.error}


_AT_SPEED_KEYS = tuple(f.name for f in dataclasses.fields(AtSimulatedSpeed))
_REPORT_KEYS = tuple(f.name for f in dataclasses.fields(FieldPerformanceReport))


def read_field_performance(data: Any, reader: Reader,
                           where: str) -> FieldPerformanceReport | FieldPerformanceFailure:
    """A report or failure back from its ``to_dict()`` (``run.json``'s ``field_performance``).

    Numbers stored as ``null`` are NaN again (None in the fields that may be None); failures are
    ``reader``'s errors naming ``where`` and the key.
    """
    reader.mapping(data, where, "a field performance report or failure")
    kind = reader.choice(data, "kind", where, ("takeoff", "landing"))
    if "error" in data:
        reader.table(data, where, {"kind": True, "error": True}, "a field performance failure")
        return FieldPerformanceFailure(kind, reader.string(data, "error", where, non_empty=False))
    reader.table(data, where, dict.fromkeys(_REPORT_KEYS, True), "a field performance report")
    takeoff = kind == "takeoff"
    ratios = reader.table(data["ratios"], key_path(where, "ratios"),
                          dict.fromkeys(_TAKEOFF_RATIOS if takeoff else _LANDING_RATIOS, True), "ratios")
    return FieldPerformanceReport(
        kind=kind, cl_max=_stored_value(float, data["cl_max"], reader, key_path(where, "cl_max")),
        cl_max_source=reader.string(data, "cl_max_source", where, non_empty=False),
        measured=_stored(TakeoffPerformance if takeoff else LandingPerformance, data["measured"], reader,
                         key_path(where, "measured")),
        estimate=_stored(TakeoffEstimate if takeoff else LandingEstimate, data["estimate"], reader,
                         key_path(where, "estimate")),
        estimate_at_simulated_speed=_stored(AtSimulatedSpeed, data["estimate_at_simulated_speed"], reader,
                                            key_path(where, "estimate_at_simulated_speed")),
        ratios={name: _stored_value(float, value, reader, key_path(where, f"ratios.{name}"))
                for name, value in ratios.items()})


def _stored(cls: type, data: Any, reader: Reader, where: str) -> Any:
    """A dataclass of numbers back from its stored dict, each field by its annotation."""
    hints = typing.get_type_hints(cls)
    keys = {f.name: f.default is dataclasses.MISSING for f in dataclasses.fields(cls)}
    reader.table(data, where, keys, where.rpartition(".")[2])
    return cls(**{name: _stored_value(hints[name], value, reader, key_path(where, name))
                  for name, value in data.items()})


def _stored_value(hint: Any, value: Any, reader: Reader, where: str) -> Any:
    if hint is float or hint == float | None:
        if value is None:  # NaN was stored as null; where a field may be None, null is None
            return math.nan if hint is float else None
        return reader.as_number(value, where)
    if hint is int or hint is bool:
        if type(value) is not hint:
            raise reader.bad_value(where, value, f"is not {'an integer' if hint is int else 'a boolean'}",
                                   "an integer" if hint is int else "true or false")
        return value
    if typing.get_origin(hint) is dict:  # obstacle height [ft] -> number; JSON keys are strings ("35.0")
        table = reader.mapping(value, where, "a table of obstacle heights [ft]")
        try:
            heights = [float(height) for height in table]
        except ValueError:
            raise reader.bad_value(where, list(table), "holds a key that is not a number",
                                   "obstacle heights [ft]") from None
        return {height: _stored_value(float, item, reader, key_path(where, key))
                for height, (key, item) in zip(heights, table.items())}
    if typing.get_origin(hint) is tuple:
        return tuple(_stored_value(float, item, reader, f"{where}[{i}]")
                     for i, item in enumerate(reader.as_array(value, where)))
    raise TypeError(f"{where}: no stored form for a {hint}")


def report_key_problem(kind: str, key: str) -> str:
    """What is wrong with a numeric key of a ``kind`` report (``measured.ground_roll_m``), or ""."""
    takeoff = kind == "takeoff"
    groups = {
        "measured": [f.name for f in dataclasses.fields(TakeoffPerformance if takeoff else LandingPerformance)],
        "estimate": [f.name for f in dataclasses.fields(TakeoffEstimate if takeoff else LandingEstimate)],
        "estimate_at_simulated_speed": list(_AT_SPEED_KEYS),
        "ratios": list(_TAKEOFF_RATIOS if takeoff else _LANDING_RATIOS),
    }
    group, _, rest = key.partition(".")
    if key == "cl_max":
        return ""
    if group not in groups:
        return f"no {group!r} in a {kind} report; expected cl_max or one of {', '.join(groups)} followed by a field"
    field, _, height = rest.partition(".")
    if field not in groups[group]:
        return f"no {field!r} in {group} of a {kind} report; expected one of {', '.join(groups[group])}"
    if field in ("distance_to_clear_m", "time_to_clear_s") and not height:
        return f"{group}.{field} needs an obstacle height, e.g. {group}.{field}.50.0"
    return ""
