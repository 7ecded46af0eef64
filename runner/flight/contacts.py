"""A model's ground contact points (wheels and structure), read from its JSBSim XML."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from sortie.runner.flight.fdm import AircraftModel
from sortie.units import FT, XML_LENGTH_UNITS


@dataclass(frozen=True)
class Contact:
    """A ground contact point (JSBSim ``<contact>``), numbered as JSBSim numbers them."""

    name: str
    kind: str  # "BOGEY" (a wheel) or "STRUCTURE"
    index: int  # unit number: gear/unit[index] or contact/unit[index]
    location_ft: tuple[float, float, float]  # structural frame (x aft, y right, z up), uncompressed
    reach_ft: float  # distance from the CG [ft]
    rolling_friction: float
    static_friction: float

    @property
    def wow_property(self) -> str:
        """The property that is 1 while the point touches the ground."""
        return f"{'gear' if self.kind == 'BOGEY' else 'contact'}/unit[{self.index}]/WOW"


def model_contacts(model: AircraftModel) -> tuple[Contact, ...]:
    """The contact points of a model's XML, in JSBSim's order."""
    root = ET.parse(model.xml_path).getroot()
    cg = root.find("mass_balance/location[@name='CG']")
    cg_ft = _location_ft(cg) if cg is not None else (0.0, 0.0, 0.0)
    contacts = []
    for index, contact in enumerate(root.findall("ground_reactions/contact")):
        xyz_ft = _location_ft(contact.find("location"))
        contacts.append(Contact(
            name=contact.get("name", f"unit {index}"), kind=contact.get("type", "BOGEY").upper(), index=index,
            location_ft=xyz_ft, reach_ft=math.dist(xyz_ft, cg_ft),
            rolling_friction=float(contact.findtext("rolling_friction", "0")),
            static_friction=float(contact.findtext("static_friction", "0")),
        ))
    return tuple(contacts)


def _location_ft(element: ET.Element) -> tuple[float, float, float]:
    factor = XML_LENGTH_UNITS[element.get("unit", "IN").upper()] / FT
    return tuple(float(element.findtext(axis, "0")) * factor for axis in "xyz")
