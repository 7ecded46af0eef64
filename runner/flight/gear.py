"""What a take-off or landing run needs of a model's landing gear: its wheels, the tail-strike
angle, the signals the field-performance figures read, and the check that the model has them."""

from __future__ import annotations

import math

from sortie.errors import ScenarioError
from sortie.runner.flight.contacts import Contact, model_contacts
from sortie.runner.flight.fdm import AircraftModel
from sortie.runner.scenario.model import Scenario

FORCE_SIGNALS = ("forces/fbx-prop-lbs", "forces/fbx-external-lbs", "forces/fwx-aero-lbs", "forces/fwz-aero-lbs", "inertia/weight-lbs",
                 "atmosphere/rho-slugs_ft3", "fcs/left-brake-cmd-norm", "fcs/right-brake-cmd-norm")
MOTION_SIGNALS = ("position/distance-from-start-mag-mt", "velocities/vt-fps", "velocities/vg-fps")


def wheels(model: AircraftModel) -> tuple[Contact, ...]:
    """The model's wheels (BOGEY contacts), in JSBSim's order."""
    return tuple(c for c in model_contacts(model) if c.kind == "BOGEY")


def main_wheels(model: AircraftModel) -> tuple[Contact, ...]:
    """The wheels off the centre line (the main gear of a tricycle or a tail-dragger)."""
    return tuple(c for c in wheels(model) if abs(c.location_ft[1]) > 1e-6)


def unit_property(contact: Contact, leaf: str) -> str:
    """A wheel's property ``gear/unit[i]/<leaf>`` (JSBSim's catalogue names unit 0 without its index)."""
    index = f"[{contact.index}]" if contact.index else ""
    return f"gear/unit{index}/{leaf}"


def field_signals(model: AircraftModel) -> tuple[str, ...]:
    """What the measurement and the estimate read from the trace: wheel contact and height,
    distance and speeds, forces, weight, density and brakes."""
    units = wheels(model)
    return (tuple(unit_property(c, "WOW") for c in units) + tuple(unit_property(c, "AGL-ft") for c in units)
            + MOTION_SIGNALS + FORCE_SIGNALS)


def check_field_performance(scenario: Scenario, model: AircraftModel) -> None:
    """Fail before flying when the aircraft cannot give what ``[field_performance]`` needs.

    Raises
    ------
    ScenarioError
        No landing gear, or no ``cl_max`` and no tail-strike point to derive it from.
    """
    where = scenario.source_path or f"<scenario {scenario.name!r}>"
    if not main_wheels(model):
        raise ScenarioError(f"{where}: field_performance: aircraft {model.name} has no landing gear (no wheels off "
                            f"the centre line in {model.xml_path})")
    if scenario.field_performance.cl_max is None and tail_strike_alpha_deg(model) is None:
        raise ScenarioError(f"{where}: field_performance.cl_max: aircraft {model.name} has no structure point "
                            f"behind its main wheels to give a tail-strike angle; give cl_max")


def tail_strike_alpha_deg(model: AircraftModel) -> float | None:
    """The pitch angle at which a structure point behind the main wheels touches the runway with
    the main struts extended (on a level runway, the angle of attack at lift-off), or None."""
    mains = main_wheels(model)
    if not mains:
        return None
    x_main, z_main = max(c.location_ft[0] for c in mains), min(c.location_ft[2] for c in mains)
    angles = [math.degrees(math.atan2(c.location_ft[2] - z_main, c.location_ft[0] - x_main))
              for c in model_contacts(model) if c.kind == "STRUCTURE" and c.location_ft[0] > x_main]
    return min(angles) if angles else None
