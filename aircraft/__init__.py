"""Aircraft models: source-table files, the builder that turns them into JSBSim XML, and the XML."""

from sortie.aircraft.builder import (
    BALLAST_WEIGHT_PROPERTY,
    build_aircraft,
    render_aircraft_files,
)
from sortie.aircraft.table import (
    AIRCRAFT_DIR,
    AircraftTable,
    list_aircraft_tables,
    load_aircraft_table,
)

__all__ = [
    "AIRCRAFT_DIR", "BALLAST_WEIGHT_PROPERTY", "AircraftTable", "build_aircraft", "list_aircraft_tables",
    "load_aircraft_table", "render_aircraft_files",
]
