"""One scenario's flight, derived once: the model, its loaded JSBSim instance and property catalogue,
the checks against it, the logged signals, the surface maps and the store plans.

:func:`plan_flight` is the one place a scenario meets its aircraft before flying; the run, the
scenario check, the reference check, sweeps and linearization all start from its plan. The
aircraft's table (``model.toml``) is read at most once per plan.
"""

from __future__ import annotations

from collections.abc import Mapping
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field

import jsbsim

from sortie.aircraft import list_aircraft_tables, load_aircraft_table
from sortie.aircraft.table import CONTROL_SURFACES, AircraftTable, DeflectionMap
from sortie.errors import ScenarioError
from sortie.runner.flight.fdm import AircraftModel, create_fdm, resolve_aircraft, scenario_aircraft
from sortie.runner.flight.gear import check_field_performance, field_signals
from sortie.runner.flight.stores import StorePlan, plan_stores
from sortie.runner.flight.trim import THRUST_SCALE_PROPERTY
from sortie.runner.scenario.link import resolve_daveml_names, validate_properties
from sortie.runner.scenario.model import CHANNEL_TARGETS, TRIM_COMMANDS, Scenario


@dataclass(frozen=True)
class FlightPlan:
    """What flying ``scenario`` takes, checked against its aircraft; ``fdm`` is flown once."""

    scenario: Scenario
    model: AircraftModel
    fdm: jsbsim.FGFDMExec = field(repr=False, compare=False)  # loaded at the scenario's rate, not yet run
    catalogue: frozenset[str]
    signals: tuple[str, ...]  # logged, in this order (with the field-performance ones it needs)
    surface_maps: Mapping[str, DeflectionMap]  # by surface, when an input is in degrees
    store_plans: tuple[StorePlan, ...]
    wing_area_ft2: float  # metrics/Sw-sqft


def plan_flight(scenario: Scenario) -> FlightPlan:
    """Load the scenario's aircraft and check the scenario against it, without flying.

    Raises
    ------
    ScenarioError, ModelError
        What is wrong (an unknown property, an override or degree input the aircraft cannot take,
        a store station it does not have, no landing gear for ``[field_performance]``), naming
        the file, key and value.
    """
    model = scenario_aircraft(scenario)
    fdm = create_fdm(model, scenario.rate_hz)
    catalogue = frozenset(catalogue_of(fdm))
    scenario = resolve_daveml_names(scenario, catalogue)  # daveml:VARID -> its JSBSim property
    validate_properties(scenario, catalogue)
    check_overrides(model, scenario, catalogue)
    signals = logged_signals(scenario, catalogue)
    if scenario.field_performance is not None:
        check_field_performance(scenario, model)
        signals = tuple(dict.fromkeys(signals + field_signals(model)))
    needs_table = scenario.stores or any(s.unit == "deg" for s in scenario.inputs)
    table = aircraft_table_of(model) if needs_table else None
    return FlightPlan(scenario, model, fdm, catalogue, signals, surface_maps_of(model, scenario, table),
                      plan_stores(scenario, model, table), fdm["metrics/Sw-sqft"])


def aircraft_table_of(model: AircraftModel) -> AircraftTable | None:
    """The source table of a sortie-built aircraft (None for a stock JSBSim model)."""
    if model.origin != "sortie" or model.name not in list_aircraft_tables():
        return None
    return load_aircraft_table(model.name)


# Logged when a scenario gives no list: what the run plot and the mode analysis use. Where a
# group lists alternatives, the first the model has is taken.
DEFAULT_SIGNAL_CHOICES = (
    (CHANNEL_TARGETS["elevator"],), (TRIM_COMMANDS["elevator"],), (CHANNEL_TARGETS["aileron"],),
    (CHANNEL_TARGETS["rudder"],), (CHANNEL_TARGETS["throttle"],),
    ("fcs/elevator-pos-deg",), ("fcs/aileron-pos-deg", "fcs/aileron-pos-rad", "fcs/left-aileron-pos-deg"),
    ("fcs/rudder-pos-deg",),
    *((name,) for name in (
        "velocities/mach", "velocities/vt-fps", "aero/alpha-deg", "aero/beta-deg",
        "velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec",
        "attitude/phi-deg", "attitude/theta-deg", "attitude/psi-deg", "flight-path/gamma-deg",
        "position/h-sl-ft", "position/h-agl-ft",
        "position/distance-from-start-lat-mt", "position/distance-from-start-lon-mt",
    )),
)


def check_overrides(model: AircraftModel, scenario: Scenario, catalogue: AbstractSet[str]) -> None:
    """Thrust and mass overrides need what sortie-built aircraft carry (thrust scale, ballast)."""
    ic, where = scenario.initial, scenario.source_path or f"<scenario {scenario.name!r}>"
    supported = {"thrust_scale": THRUST_SCALE_PROPERTY in catalogue, "mass_scale": model.origin == "sortie"}
    for key, value in (("thrust_scale", ic.thrust_scale), ("mass_scale", ic.mass_scale)):
        if value != 1.0 and not supported[key]:
            raise ScenarioError(
                f"{where}: initial.{key}: value {value:g} is only supported on sortie-built aircraft "
                f"({', '.join(list_aircraft_tables())}), not on {model.origin} model {model.name}"
            )


def surface_maps_of(model: AircraftModel, scenario: Scenario, table: AircraftTable | None) -> dict[str, DeflectionMap]:
    """The command-to-deflection map of each surface, when an input is in degrees (from the aircraft's table)."""
    needs_deg = [s for s in scenario.inputs if s.unit == "deg"]
    if not needs_deg:
        return {}
    if table is None:
        raise ScenarioError(
            f"{scenario.source_path or scenario.name}: inputs[{needs_deg[0].name}] uses amplitude_deg, but "
            f"{model.name} is a stock JSBSim model whose command-to-deflection map sortie does not know; "
            f"use amplitude_norm (normalised command)"
        )
    return {surface: table.deflection_map(surface) for surface in CONTROL_SURFACES}


def logged_signals(scenario: Scenario, catalogue: AbstractSet[str]) -> tuple[str, ...]:
    """The scenario's signals: its list, else the defaults the model has and its extra ones."""
    if scenario.log.signals:
        return scenario.log.signals
    return tuple(dict.fromkeys(default_signals(catalogue) + scenario.log.extra_signals))


def default_signals(catalogue: AbstractSet[str]) -> tuple[str, ...]:
    """The default logged signals that the model has (the first of each group of alternatives)."""
    return tuple(next(name for name in group if name in catalogue)
                 for group in DEFAULT_SIGNAL_CHOICES if any(name in catalogue for name in group))


def aircraft_catalogue(aircraft: str) -> frozenset[str]:
    """The property catalogue of an aircraft by name, its model loaded (nothing flown).

    Raises
    ------
    ModelError
        No such aircraft, or JSBSim cannot load it.
    """
    return frozenset(catalogue_of(create_fdm(resolve_aircraft(aircraft))))


def catalogue_of(fdm) -> set[str]:
    """Names of every property of a loaded model."""
    return {entry.split(" ")[0] for entry in fdm.get_property_catalog()}
