"""Read and validate an aircraft's source-table file (``aircraft/<name>/model.toml``)."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sortie.aircraft.expressions import formula_symbols, formula_to_xml
from sortie.errors import ModelError
from sortie.units import XML_LENGTH_UNITS

AIRCRAFT_DIR = Path(__file__).resolve().parent
TABLE_FILE_NAME = "model.toml"
AXES = ("DRAG", "SIDE", "LIFT", "ROLL", "PITCH", "YAW")
CONTROL_SURFACES = ("elevator", "aileron", "rudder")

_TOP_KEYS = {
    "aircraft": True, "provenance": True, "metrics": True, "mass": True, "reference_points": True,
    "propulsion": True, "controls": True, "symbols": True, "coefficients": True,
    "ground_reactions": False, "store_stations": False,
}
_QUANTITY_KEYS = {"value": True, "unit": True, "source": False}
_SECTION_KEYS = {
    "aircraft": {"name": True, "title": True, "description": True},
    "provenance": {"source": True, "tables": True, "decoding": True, "uncertain": False, "assumptions": False},
    "metrics": {"wing_area": True, "wing_span": True, "chord": True},
    "mass": {"mass": True, "ixx": True, "iyy": True, "izz": True, "ixz": True},
    "reference_points": {"unit": True, "cg": True, "aero_reference": True, "eyepoint": True},
    "propulsion": {"law": True, "max_thrust": True, "thrust_coefficient": True, "location": True, "reverser": False},
}
_SURFACE_KEYS = {
    "command": True, "trim": True, "position": True, "deflection_at_full_command_deg": True,
    "limits_deg": True, "rate_limit_deg_s": True, "source": True, "convention": True,
}
_THROTTLE_KEYS = {"command": True, "convention": True}
_SYMBOL_KEYS = {"property": True, "unit": True}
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

    @property
    def directory(self) -> Path:
        return self.path.parent

    def deflection_map(self, surface: str) -> DeflectionMap:
        """The pilot-command to deflection map of "elevator", "aileron" or "rudder"."""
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
    if not path.is_file():
        raise ModelError(
            f"{path}: no aircraft table file; aircraft with tables: {', '.join(list_aircraft_tables())}"
        )
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{path}: not valid TOML ({exc})") from None

    _check_keys(data, _TOP_KEYS, f"{path}")
    for section, keys in _SECTION_KEYS.items():
        _check_keys(data[section], keys, f"{path}: [{section}]")
    for key in ("metrics", "mass"):
        for quantity, entry in data[key].items():
            _check_keys(entry, _QUANTITY_KEYS, f"{path}: {key}.{quantity}")
            _check_number(entry["value"], f"{path}: {key}.{quantity}.value")
    _check_keys(data["propulsion"]["max_thrust"], _QUANTITY_KEYS, f"{path}: propulsion.max_thrust")
    for point in ("cg", "aero_reference", "eyepoint"):
        _check_vector(data["reference_points"][point], f"{path}: reference_points.{point}")
    _check_vector(data["propulsion"]["location"], f"{path}: propulsion.location")
    _check_controls(data["controls"], path)
    if "ground_reactions" in data:
        _check_gear(data["ground_reactions"], path)
    for i, station in enumerate(data.get("store_stations", ())):
        _check_keys(station, _STATION_KEYS, f"{path}: store_stations[{i}]")
        _check_vector(station["location"], f"{path}: store_stations[{i}].location")
    for symbol, entry in data["symbols"].items():
        _check_keys(entry, _SYMBOL_KEYS, f"{path}: symbols.{symbol}")

    coefficients = tuple(_parse_coefficient(c, i, path) for i, c in enumerate(data["coefficients"]))
    table = AircraftTable(name=data["aircraft"]["name"], path=path, data=data, coefficients=coefficients)
    if table.name != path.parent.name:
        raise ModelError(f"{path}: aircraft.name is {table.name!r} but the folder is {path.parent.name!r}")
    _check_formula_symbols(table)
    return table


def _check_controls(controls: dict[str, Any], path: Path) -> None:
    _check_keys(controls, {**{s: True for s in CONTROL_SURFACES}, "throttle": True}, f"{path}: [controls]")
    for surface in CONTROL_SURFACES:
        where = f"{path}: controls.{surface}"
        entry = controls[surface]
        _check_keys(entry, _SURFACE_KEYS, where)
        if not entry["position"].endswith(("-deg", "-rad")):
            raise ModelError(f"{where}.position: {entry['position']!r} must end in -deg or -rad (its unit)")
        low, high = _check_pair(entry["limits_deg"], f"{where}.limits_deg")
        _check_pair(entry["deflection_at_full_command_deg"], f"{where}.deflection_at_full_command_deg")
        if not low < 0.0 < high:
            raise ModelError(f"{where}.limits_deg: {entry['limits_deg']} must bracket 0")
        if _check_number(entry["rate_limit_deg_s"], f"{where}.rate_limit_deg_s") <= 0:
            raise ModelError(f"{where}.rate_limit_deg_s: {entry['rate_limit_deg_s']} must be positive")
    _check_keys(controls["throttle"], _THROTTLE_KEYS, f"{path}: controls.throttle")


def _check_gear(gear: dict[str, Any], path: Path) -> None:
    where = f"{path}: ground_reactions"
    _check_keys(gear, _GEAR_KEYS, where)
    for key in _GEAR_LENGTHS:
        _check_keys(gear[key], _QUANTITY_KEYS, f"{where}.{key}")
        if gear[key]["unit"] != "M" or _check_number(gear[key]["value"], f"{where}.{key}.value") <= 0:
            raise ModelError(f"{where}.{key}: expected a positive length in M, got {gear[key]!r}")
    for key in ("nose_load_fraction", "damping_ratio", "static_friction", "dynamic_friction",
                "rolling_friction", "nose_max_steer_deg"):
        if _check_number(gear[key], f"{where}.{key}") < 0:
            raise ModelError(f"{where}.{key}: {gear[key]!r} must not be negative")
    if not 0.0 < gear["nose_load_fraction"] < 1.0:
        raise ModelError(f"{where}.nose_load_fraction: {gear['nose_load_fraction']!r} must lie in (0, 1)")
    for i, point in enumerate(gear.get("structure", ())):
        _check_keys(point, _STRUCTURE_KEYS, f"{where}.structure[{i}]")
        _check_vector(point["location"], f"{where}.structure[{i}].location")


def _parse_coefficient(entry: dict[str, Any], index: int, path: Path) -> Coefficient:
    where = f"{path}: coefficients[{index}]"
    _check_keys(entry, _COEFFICIENT_KEYS, where)
    where = f"{path}: coefficients[{index}] ({entry['name']})"
    axis = entry.get("axis")
    if axis is not None and axis not in AXES:
        raise ModelError(f"{where}.axis: {axis!r} is not one of {', '.join(AXES)}")
    has_formula, has_branches = "formula" in entry, "branches" in entry
    if has_formula == has_branches:
        raise ModelError(f"{where}: give exactly one of 'formula' or 'branches'")
    branches: tuple[Branch, ...] = ()
    if has_branches:
        if entry.get("piecewise_in") != "alpha":
            raise ModelError(f"{where}.piecewise_in: {entry.get('piecewise_in')!r}; expected 'alpha'")
        branches = tuple(_parse_branch(b, f"{where}.branches[{i}]") for i, b in enumerate(entry["branches"]))
        for before, after in zip(branches, branches[1:]):
            if before.high != after.low:
                raise ModelError(f"{where}.branches: ranges {before.low}..{before.high} and {after.low}..{after.high} do not meet")
        alpha_range = (branches[0].low, branches[-1].high)
    elif "piecewise_in" in entry:
        raise ModelError(f"{where}.piecewise_in: only allowed with 'branches'")
    else:
        alpha_range = _check_pair(entry["alpha_deg"], f"{where}.alpha_deg") if "alpha_deg" in entry else None
    return Coefficient(
        name=entry["name"], property=entry["property"], description=entry["description"],
        source=entry["source"], axis=axis, formula=entry.get("formula"),
        piecewise_in=entry.get("piecewise_in"), branches=branches, alpha_range_deg=alpha_range,
    )


def _parse_branch(entry: dict[str, Any], where: str) -> Branch:
    _check_keys(entry, _BRANCH_KEYS, where)
    low, high = _check_pair(entry["alpha_deg"], f"{where}.alpha_deg")
    if not low < high:
        raise ModelError(f"{where}.alpha_deg: {entry['alpha_deg']} must be increasing")
    return Branch(low=low, high=high, formula=entry["formula"])


def _check_formula_symbols(table: AircraftTable) -> None:
    known = set(table.data["symbols"]) | {"alpha"}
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


def _check_keys(entry: Any, keys: dict[str, bool], where: str) -> None:
    """Reject a non-table, unknown keys and missing required keys (``keys``: name -> required)."""
    if not isinstance(entry, dict):
        raise ModelError(f"{where}: expected a table, got {entry!r}")
    unknown = sorted(set(entry) - set(keys))
    if unknown:
        raise ModelError(f"{where}: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(keys)}")
    missing = [k for k, required in keys.items() if required and k not in entry]
    if missing:
        raise ModelError(f"{where}: missing key(s) {', '.join(missing)}")


def _check_number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ModelError(f"{where}: expected a number, got {value!r}")
    return float(value)


def _check_pair(value: Any, where: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ModelError(f"{where}: expected [low, high], got {value!r}")
    return _check_number(value[0], where), _check_number(value[1], where)


def _check_vector(value: Any, where: str) -> None:
    if not isinstance(value, list) or len(value) != 3:
        raise ModelError(f"{where}: expected [x, y, z], got {value!r}")
    for component in value:
        _check_number(component, where)
