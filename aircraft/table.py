"""Read and validate an aircraft's source-table file (``aircraft/<name>/model.toml``)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sortie.aircraft.expressions import formula_symbols, formula_to_xml
from sortie.errors import ModelError
from sortie.schema import MISSING, Reader, key_path, read_toml
from sortie.units import XML_LENGTH_UNITS

AIRCRAFT_DIR = Path(__file__).resolve().parent
TABLE_FILE_NAME = "model.toml"
AXES = ("DRAG", "SIDE", "LIFT", "ROLL", "PITCH", "YAW")
CONTROL_SURFACES = ("elevator", "aileron", "rudder")
LENGTH_UNITS_M = {"M": 1.0, "FT": 0.3048, "IN": 0.0254}  # reference_points.unit -> metres

_TOP_KEYS = {
    "aircraft": True, "provenance": True, "metrics": True, "mass": True, "reference_points": True,
    "propulsion": False, "controls": False, "symbols": True, "coefficients": True,
    "ground_reactions": False, "store_stations": False, "alpha_tables": False, "parameters": False,
}
_QUANTITY_KEYS = {"value": True, "unit": True, "source": False}
_SECTION_KEYS = {
    "aircraft": {"name": True, "title": True, "description": True, "alpha_limits_deg": False,
                 "alpha_limits_reason": False},
    "provenance": {"source": True, "tables": True, "decoding": True, "uncertain": False, "assumptions": False,
                   "authors": False, "date": False},
    "metrics": {"wing_area": True, "wing_span": True, "chord": True},
    "mass": {"mass": True, "ixx": True, "iyy": True, "izz": True, "ixz": True},
    "reference_points": {"unit": True, "cg": True, "aero_reference": True, "eyepoint": True},
    "propulsion": {"law": True, "max_thrust": True, "thrust_coefficient": True, "location": True, "reverser": False},
}
_SURFACE_KEYS = {
    "command": True, "trim": True, "position": True, "deflection_at_full_command_deg": True,
    "limits_deg": True, "rate_limit_deg_s": True, "source": True, "convention": True, "differential": False,
}
_THROTTLE_KEYS = {"command": True, "convention": True}
_SYMBOL_KEYS = {"property": True, "unit": True}
_DIFFERENTIAL_KEYS = {
    "command": True, "left_position": True, "right_position": True, "deflection_at_full_command_deg": True,
    "source": True, "convention": True,
}
_ALPHA_TABLE_KEYS = {
    "source": True, "repository": False, "commit": False, "path": False, "caveat": False, "units": True,
    "interpolation": True, "alpha_deg": True, "columns": True,
}
INTERPOLATIONS = ("linear",)  # JSBSim's <table>: linear between breakpoints, the end values held beyond
ALPHA_TABLE_PROPERTY = "aero/table/{name}"
_PARAMETER_KEYS = {"property": True, "value": True, "unit": True, "source": True}
_COEFFICIENT_KEYS = {
    "name": True, "property": True, "description": True, "source": True, "axis": False,
    "formula": False, "alpha_deg": False, "piecewise_in": False, "branches": False,
}
_BRANCH_KEYS = {"alpha_deg": True, "formula": True}
_GEAR_KEYS = {
    "source": True, "wheelbase": True, "wheel_track": True, "cg_height": True, "static_compression": True,
    "nose_load_fraction": True, "damping_ratio": True, "static_friction": True, "dynamic_friction": True,
    "rolling_friction": True, "nose_max_steer_deg": True, "structure": False,
}
_GEAR_LENGTHS = ("wheelbase", "wheel_track", "cg_height", "static_compression")
_STRUCTURE_KEYS = {"name": True, "location": True, "source": True}
_STATION_KEYS = {"name": True, "location": True, "source": True}
# Point mass 0 is the ballast (mass_scale); store station i (from 0) is point mass i + 1.
STORE_WEIGHT_PROPERTY = "inertia/pointmass-weight-lbs[{index}]"


@dataclass(frozen=True)
class StoreStation:
    """Where a store hangs: a point mass of the model, empty (0 lb) until a scenario loads it."""

    name: str
    location_m: tuple[float, float, float]  # structural frame (x aft, y right, z up) from the reference CG
    weight_property: str  # JSBSim property of its point-mass weight [lbs]


@dataclass(frozen=True)
class Branch:
    """One piece of a piecewise coefficient, valid for ``low <= x < high`` of its variable."""

    low: float
    high: float
    formula: str


@dataclass(frozen=True)
class Coefficient:
    """An aerodynamic coefficient (or helper signal) exactly as the source gives it."""

    name: str
    property: str
    description: str
    source: str
    axis: str | None
    formula: str | None
    piecewise_in: str | None
    branches: tuple[Branch, ...]
    alpha_range_deg: tuple[float, float] | None


@dataclass(frozen=True)
class AlphaTables:
    """Coefficients tabulated against angle of attack, one column per name, at shared breakpoints."""

    alpha_deg: tuple[float, ...]
    columns: dict[str, tuple[float, ...]]
    interpolation: str

    def property(self, name: str) -> str:
        """The JSBSim property holding the interpolated value of column ``name``."""
        return ALPHA_TABLE_PROPERTY.format(name=name)


@dataclass(frozen=True)
class DeflectionMap:
    """A surface's command-to-deflection map: linear on each side, command +-1 -> the given angles."""

    at_minus_one_deg: float
    at_plus_one_deg: float

    def to_deg(self, command: float) -> float:
        """Surface deflection [deg] for a normalised command."""
        return command * self.at_plus_one_deg if command >= 0 else -command * self.at_minus_one_deg

    def to_command(self, deflection_deg: float) -> float:
        """Normalised command for a surface deflection [deg]."""
        if deflection_deg * self.at_plus_one_deg >= 0:
            return deflection_deg / self.at_plus_one_deg
        return -deflection_deg / self.at_minus_one_deg


@dataclass(frozen=True)
class AircraftTable:
    """The validated contents of one aircraft's ``model.toml``."""

    name: str
    path: Path
    data: dict[str, Any]
    coefficients: tuple[Coefficient, ...]
    alpha_tables: AlphaTables | None = None

    @property
    def directory(self) -> Path:
        return self.path.parent

    def deflection_map(self, surface: str) -> DeflectionMap:
        """The pilot-command to deflection map of "elevator", "aileron" or "rudder" (a table with [controls])."""
        return DeflectionMap(*self.data["controls"][surface]["deflection_at_full_command_deg"])

    def store_stations(self) -> tuple[StoreStation, ...]:
        """The model's store stations, in point-mass order (none if the table has no stations)."""
        to_m = XML_LENGTH_UNITS[self.data["reference_points"]["unit"]]
        return tuple(
            StoreStation(entry["name"], tuple(to_m * float(v) for v in entry["location"]),
                         STORE_WEIGHT_PROPERTY.format(index=i + 1))
            for i, entry in enumerate(self.data.get("store_stations", ()))
        )

    def symbol_properties(self) -> dict[str, str]:
        """Symbol -> JSBSim property, coefficient names included (they may be used by later ones)."""
        symbols = {name: entry["property"] for name, entry in self.data["symbols"].items()}
        if self.alpha_tables is not None:
            symbols.update({name: self.alpha_tables.property(name) for name in self.alpha_tables.columns})
        symbols.update({name: entry["property"] for name, entry in self.data.get("parameters", {}).items()})
        symbols.update({c.name: c.property for c in self.coefficients})
        return symbols


def list_aircraft_tables() -> list[str]:
    """Names of the aircraft described by a table file in ``aircraft/``."""
    return sorted(p.parent.name for p in AIRCRAFT_DIR.glob(f"*/{TABLE_FILE_NAME}"))


def load_aircraft_table(name_or_path: str | Path) -> AircraftTable:
    """Load and validate a table file given by aircraft name or by path.

    Raises
    ------
    ModelError
        The file is missing, is not TOML, or has an unknown, missing or ill-typed key.
    """
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = AIRCRAFT_DIR / str(name_or_path) / TABLE_FILE_NAME
    if not os.path.isfile(path):  # False, too, for a name no file can have
        raise ModelError(
            f"{path}: no aircraft table file; aircraft with tables: {', '.join(list_aircraft_tables())}"
        )
    _, data = read_toml(path, ModelError, "aircraft table file")
    reader = Reader(str(path), ModelError)
    reader.table(data, "", _TOP_KEYS, "the aircraft table file")
    for section, keys in _SECTION_KEYS.items():
        if section in data or _TOP_KEYS[section]:
            reader.table(data[section], section, keys, f"[{section}]")
    if "alpha_limits_deg" in data["aircraft"]:
        low, high = _pair(reader, data["aircraft"], "alpha_limits_deg", "aircraft")
        if not low < high:
            raise reader.bad_value("aircraft.alpha_limits_deg", data["aircraft"]["alpha_limits_deg"],
                                   "is not increasing", "[low, high], low < high")
        reader.string(data["aircraft"], "alpha_limits_reason", "aircraft")
    for section in ("metrics", "mass"):
        for quantity in data[section]:
            _quantity(reader, data[section], quantity, section)
    reader.choice(data["reference_points"], "unit", "reference_points", LENGTH_UNITS_M)
    for point in ("cg", "aero_reference", "eyepoint"):
        _vector(reader, data["reference_points"][point], f"reference_points.{point}")
    if "propulsion" in data:  # a glider, a store or a test body has none
        _quantity(reader, data["propulsion"], "max_thrust", "propulsion")
        reader.number(data["propulsion"], "thrust_coefficient", "propulsion")
        _vector(reader, data["propulsion"]["location"], "propulsion.location")
    if "controls" in data:
        _check_controls(reader, data["controls"])
    parameters = reader.mapping(data.get("parameters", {}), "parameters",
                                "a table of name = { property, value, unit, source }")
    for name, entry in parameters.items():
        where = key_path("parameters", name)
        reader.table(entry, where, _PARAMETER_KEYS, "a parameter")
        reader.number(entry, "value", where)
        if name in data["symbols"]:
            raise reader.fail(where, f"{name!r} is also a symbol; expected a parameter name not in [symbols]")
    if "ground_reactions" in data:
        _check_gear(reader, data["ground_reactions"])
    for i, station in enumerate(reader.array(data, "store_stations", "")):
        reader.table(station, f"store_stations[{i}]", _STATION_KEYS, "[[store_stations]]")
        _vector(reader, station["location"], f"store_stations[{i}].location")
    for symbol, entry in reader.mapping(data["symbols"], "symbols", "a table of symbol = { property, unit }").items():
        reader.table(entry, key_path("symbols", symbol), _SYMBOL_KEYS, "a symbol")

    alpha_tables = _parse_alpha_tables(reader, data["alpha_tables"]) if "alpha_tables" in data else None
    coefficients = tuple(_parse_coefficient(reader, c, i)
                         for i, c in enumerate(reader.array(data, "coefficients", "", MISSING)))
    table = AircraftTable(name=reader.string(data["aircraft"], "name", "aircraft"), path=path, data=data,
                          coefficients=coefficients, alpha_tables=alpha_tables)
    if table.name != path.parent.name:
        raise reader.bad_value("aircraft.name", table.name, f"differs from the folder {path.parent.name!r}",
                               "the folder's name")
    _check_formula_symbols(table)
    return table


def _quantity(reader: Reader, table: dict[str, Any], key: str, where: str, **bounds: Any) -> float:
    """A ``{ value, unit, source }`` table; returns its value."""
    where = key_path(where, key)
    entry = reader.table(table[key], where, _QUANTITY_KEYS, "a quantity")
    reader.string(entry, "unit", where)
    return reader.number(entry, "value", where, **bounds)


def _vector(reader: Reader, value: Any, where: str) -> tuple[float, ...]:
    return reader.numbers(value, where, 3, "[x, y, z]")


def _pair(reader: Reader, table: dict[str, Any], key: str, where: str) -> tuple[float, float]:
    return reader.numbers(table[key], key_path(where, key), 2, "[low, high]")


def _check_controls(reader: Reader, controls: Any) -> None:
    reader.table(controls, "controls", {**dict.fromkeys(CONTROL_SURFACES, True), "throttle": True}, "[controls]")
    for surface in CONTROL_SURFACES:
        where = f"controls.{surface}"
        entry = reader.table(controls[surface], where, _SURFACE_KEYS, f"[controls.{surface}]")
        position = reader.string(entry, "position", where)
        if not position.endswith(("-deg", "-rad")):
            raise reader.bad_value(f"{where}.position", position, "must end in -deg or -rad (its unit)",
                                   "a JSBSim property such as 'fcs/elevator-pos-deg'")
        low, high = _pair(reader, entry, "limits_deg", where)
        _pair(reader, entry, "deflection_at_full_command_deg", where)
        if not low < 0.0 < high:
            raise reader.bad_value(f"{where}.limits_deg", entry["limits_deg"], "does not bracket 0",
                                   "[low, high] with low < 0 < high")
        reader.number(entry, "rate_limit_deg_s", where, low=0.0, low_open=True)
        if "differential" in entry:
            _check_differential(reader, entry["differential"], f"{where}.differential")
    reader.table(controls["throttle"], "controls.throttle", _THROTTLE_KEYS, "[controls.throttle]")


def _check_differential(reader: Reader, entry: Any, where: str) -> None:
    """A differential command splitting one surface into left and right actuators."""
    reader.table(entry, where, _DIFFERENTIAL_KEYS, "a differential command")
    for key in ("command", "left_position", "right_position"):
        reader.string(entry, key, where)
    for key in ("left_position", "right_position"):
        if not entry[key].endswith("-deg"):
            raise reader.bad_value(key_path(where, key), entry[key], "must end in -deg",
                                   "a JSBSim property in degrees such as 'fcs/left-stabilator-pos-deg'")
    low, high = _pair(reader, entry, "deflection_at_full_command_deg", where)
    if not low < 0.0 < high:
        raise reader.bad_value(f"{where}.deflection_at_full_command_deg", entry["deflection_at_full_command_deg"],
                               "does not bracket 0", "[at -1, at +1] with at -1 < 0 < at +1")


def _parse_alpha_tables(reader: Reader, entry: Any) -> AlphaTables:
    where = "alpha_tables"
    reader.table(entry, where, _ALPHA_TABLE_KEYS, "[alpha_tables]")
    for key in ("source", "units"):
        reader.string(entry, key, where)
    interpolation = reader.choice(entry, "interpolation", where, INTERPOLATIONS)
    alpha = tuple(reader.as_number(v, f"{where}.alpha_deg[{i}]")
                  for i, v in enumerate(reader.array(entry, "alpha_deg", where, MISSING)))
    if len(alpha) < 2 or any(b <= a for a, b in zip(alpha, alpha[1:])):
        raise reader.bad_value(f"{where}.alpha_deg", entry["alpha_deg"], "is not increasing",
                               "at least two increasing breakpoints [deg]")
    columns = {}
    for name, values in reader.mapping(entry["columns"], f"{where}.columns").items():
        column_where = key_path(f"{where}.columns", name)
        values = reader.as_array(values, column_where)
        if len(values) != len(alpha):
            raise reader.bad_value(column_where, values, f"has {len(values)} values",
                                   f"one per breakpoint of alpha_deg ({len(alpha)})")
        columns[name] = tuple(reader.as_number(v, f"{column_where}[{i}]") for i, v in enumerate(values))
    return AlphaTables(alpha_deg=alpha, columns=columns, interpolation=interpolation)


def _check_gear(reader: Reader, gear: Any) -> None:
    where = "ground_reactions"
    reader.table(gear, where, _GEAR_KEYS, "[ground_reactions]")
    for key in _GEAR_LENGTHS:
        _quantity(reader, gear, key, where, low=0.0, low_open=True)
        reader.choice(gear[key], "unit", key_path(where, key), ("M",))
    for key in ("damping_ratio", "static_friction", "dynamic_friction", "rolling_friction", "nose_max_steer_deg"):
        reader.number(gear, key, where, low=0.0)
    reader.number(gear, "nose_load_fraction", where, low=0.0, high=1.0, low_open=True, high_open=True)
    for i, point in enumerate(reader.array(gear, "structure", where)):
        reader.table(point, f"{where}.structure[{i}]", _STRUCTURE_KEYS, "[[ground_reactions.structure]]")
        _vector(reader, point["location"], f"{where}.structure[{i}].location")


def _parse_coefficient(reader: Reader, entry: Any, index: int) -> Coefficient:
    where = f"coefficients[{index}]"
    reader.table(entry, where, _COEFFICIENT_KEYS, "[[coefficients]]")
    where = f"coefficients[{index}] ({reader.string(entry, 'name', where)})"
    axis = reader.choice(entry, "axis", where, AXES, None)
    shape = reader.exactly_one(entry, ("formula", "branches"), where)
    branches: tuple[Branch, ...] = ()
    if shape == "branches":
        reader.choice(entry, "piecewise_in", where, ("alpha",))
        branches = tuple(_parse_branch(reader, b, f"{where}.branches[{i}]")
                         for i, b in enumerate(reader.array(entry, "branches", where)))
        for before, after in zip(branches, branches[1:]):
            if before.high != after.low:
                raise reader.fail(f"{where}.branches", f"ranges {before.low}..{before.high} and "
                                                       f"{after.low}..{after.high} do not meet")
        alpha_range = (branches[0].low, branches[-1].high) if branches else None
    elif "piecewise_in" in entry:
        raise reader.fail(f"{where}.piecewise_in", "only allowed with 'branches'")
    else:
        reader.string(entry, "formula", where)
        alpha_range = _pair(reader, entry, "alpha_deg", where) if "alpha_deg" in entry else None
    return Coefficient(
        name=entry["name"], property=reader.string(entry, "property", where),
        description=reader.string(entry, "description", where), source=reader.string(entry, "source", where),
        axis=axis, formula=entry.get("formula"), piecewise_in=entry.get("piecewise_in"), branches=branches,
        alpha_range_deg=alpha_range,
    )


def _parse_branch(reader: Reader, entry: Any, where: str) -> Branch:
    reader.table(entry, where, _BRANCH_KEYS, "a branch")
    low, high = _pair(reader, entry, "alpha_deg", where)
    if not low < high:
        raise reader.bad_value(f"{where}.alpha_deg", entry["alpha_deg"], "is not increasing", "[low, high], low < high")
    return Branch(low=low, high=high, formula=reader.string(entry, "formula", where))


def _check_formula_symbols(table: AircraftTable) -> None:
    known = (set(table.data["symbols"]) | set(table.data.get("parameters", {})) | {"alpha"}
             | set(table.alpha_tables.columns if table.alpha_tables else ()))
    for coefficient in table.coefficients:
        formulas = [coefficient.formula] if coefficient.formula else [b.formula for b in coefficient.branches]
        for formula in formulas:
            unknown = formula_symbols(formula, where=f"{table.path}: {coefficient.name}") - known
            if unknown:
                raise ModelError(
                    f"{table.path}: coefficient {coefficient.name}: formula {formula!r} uses "
                    f"{', '.join(sorted(unknown))}, not defined in [symbols] or by an earlier coefficient"
                )
            formula_to_xml(formula, {name: name for name in known}, where=f"{table.path}: {coefficient.name}")
        known.add(coefficient.name)
