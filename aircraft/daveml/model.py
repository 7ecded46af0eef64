"""What a DAVE-ML (ANSI/AIAA S-119) file defines, as read: variables, breakpoints, tables, functions, checks."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Variable:
    """A ``variableDef``: a signal of the model in the file's own unit."""

    var_id: str
    name: str
    units: str
    description: str
    initial_value: float | None
    min_value: float | None  # the file's limits on the variable's value (minValue, maxValue)
    max_value: float | None
    is_input: bool
    is_output: bool
    calculation: ET.Element | None  # the MathML ``<math>`` element, when the variable is calculated


@dataclass(frozen=True)
class GriddedTable:
    """A ``griddedTableDef``: values on the grid of its breakpoint sets, the last varying fastest."""

    table_id: str
    breakpoint_ids: tuple[str, ...]
    values: tuple[float, ...]


@dataclass(frozen=True)
class IndependentVar:
    """An ``independentVarRef``: a table input and the limits the file puts on it."""

    var_id: str
    min_value: float | None
    max_value: float | None


@dataclass(frozen=True)
class TableFunction:
    """A ``function``: its output variable is a table of its inputs."""

    name: str
    inputs: tuple[IndependentVar, ...]
    output: str
    table: GriddedTable


@dataclass(frozen=True)
class CheckSignal:
    """One signal of a ``staticShot``: a value in a unit, with the tolerance for outputs."""

    name: str
    units: str
    value: float
    tolerance: float | None


@dataclass(frozen=True)
class CheckCase:
    """A ``staticShot`` of ``checkData``: inputs and the outputs the model must give."""

    name: str
    inputs: tuple[CheckSignal, ...]
    outputs: tuple[CheckSignal, ...]


@dataclass(frozen=True)
class DaveModel:
    """Everything a DAVE-ML file defines, keyed as in the file."""

    path: Path
    title: str
    description: str
    file_version: str
    variables: dict[str, Variable]  # varID -> variable, in file order
    breakpoints: dict[str, tuple[float, ...]]  # bpID -> values
    functions: tuple[TableFunction, ...]
    checks: tuple[CheckCase, ...] = field(default=())

    def by_name(self, name: str) -> Variable:
        """The variable whose ``name`` (or, failing that, ``varID``) is ``name``."""
        for variable in self.variables.values():
            if variable.name == name:
                return variable
        if name in self.variables:
            return self.variables[name]
        from sortie.errors import DaveMLError

        raise DaveMLError(f"{self.path}: no variable named {name!r}")

    @property
    def function_outputs(self) -> dict[str, TableFunction]:
        """varID -> the table function that computes it."""
        return {function.output: function for function in self.functions}
