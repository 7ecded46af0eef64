"""Evaluate a DAVE-ML file's ``checkData`` inside JSBSim, at frozen states (no time step).

JSBSim's function properties compute on read, so setting a case's inputs and reading its
outputs evaluates the generated functions exactly as a flight would, with nothing integrated.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path

import jsbsim

from sortie.aircraft.daveml.checks import CHECK_AIRCRAFT_NAME, check_setups, render_check_aircraft
from sortie.aircraft.daveml.model import DaveModel
from sortie.aircraft.daveml.reader import read_daveml
from sortie.errors import ModelError
from sortie.io import write_text
from sortie.runner.flight.fdm import AircraftModel, captured_native_output, create_fdm


@dataclass(frozen=True)
class CheckOutcome:
    """One checked output of one case."""

    case: str
    signal: str
    expected: float
    obtained: float
    tolerance: float

    @property
    def passed(self) -> bool:
        return abs(self.obtained - self.expected) <= self.tolerance

    def to_dict(self) -> dict:
        return {**asdict(self), "passed": self.passed}


@dataclass(frozen=True)
class CheckReport:
    """Every checked output of a file."""

    path: str
    outcomes: tuple[CheckOutcome, ...]

    @property
    def failures(self) -> tuple[CheckOutcome, ...]:
        return tuple(o for o in self.outcomes if not o.passed)

    def to_dict(self) -> dict:
        return {"path": self.path, "outcomes": [o.to_dict() for o in self.outcomes]}


def run_daveml_checks(model: DaveModel | str | Path, prefix: str = "model") -> CheckReport:
    """Evaluate every ``staticShot`` of a DAVE-ML model in JSBSim and compare with the file."""
    model = model if isinstance(model, DaveModel) else read_daveml(model)
    text, rendered = render_check_aircraft(model, prefix)
    outcomes = []
    with _loaded(model, text) as fdm:
        for setup in check_setups(model, rendered):
            for name, value in setup.inputs.items():
                fdm[name] = value
            for point in setup.outputs:
                outcomes.append(CheckOutcome(setup.case, point.signal, point.expected, fdm[point.property], point.tolerance))
    return CheckReport(path=str(model.path), outcomes=tuple(outcomes))


def evaluate_daveml(model: DaveModel | str | Path, points: list[dict[str, float]], outputs: list[str]) -> list[dict[str, float]]:
    """The ``outputs`` (varIDs) of a model evaluated in JSBSim at each point (input varID -> value, in the file's units).

    Inputs a point does not give are at their initial values (0 without one).
    """
    model = model if isinstance(model, DaveModel) else read_daveml(model)
    text, rendered = render_check_aircraft(model, "model")
    free = {var_id: model.variables[var_id].initial_value or 0.0 for var_id in rendered.input_properties}
    results = []
    with _loaded(model, text) as fdm:
        for point in points:
            unknown = set(point) - set(free)
            if unknown:
                raise ModelError(f"{model.path}: {', '.join(sorted(unknown))} are not free inputs of the model")
            for var_id, value in (free | point).items():
                fdm[rendered.input_properties[var_id]] = value
            results.append({var_id: fdm[rendered.properties[var_id]] for var_id in outputs})
    return results


@contextmanager
def _loaded(model: DaveModel, text: str) -> Iterator[jsbsim.FGFDMExec]:
    """A JSBSim instance of the model's check aircraft (in a temporary folder)."""
    with tempfile.TemporaryDirectory(prefix="sortie-daveml-") as folder:
        aircraft_dir = Path(folder) / CHECK_AIRCRAFT_NAME
        aircraft_dir.mkdir()
        xml_path = aircraft_dir / f"{CHECK_AIRCRAFT_NAME}.xml"
        write_text(xml_path, text)
        with captured_native_output():
            fdm = create_fdm(AircraftModel(CHECK_AIRCRAFT_NAME, xml_path, origin="derived"))
        yield fdm
