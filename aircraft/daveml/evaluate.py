"""Evaluate a DAVE-ML model's calculated and constant variables in Python.

The builder needs some outputs as numbers in the JSBSim file (mass properties, reference
lengths); tables are not evaluated here (they are left to JSBSim).
"""

from __future__ import annotations

from collections.abc import Mapping

from sortie.aircraft.daveml.mathml import evaluate_mathml, mathml_symbols
from sortie.aircraft.daveml.model import DaveModel
from sortie.errors import DaveMLError


def evaluate_variables(model: DaveModel, inputs: Mapping[str, float], wanted: list[str]) -> dict[str, float]:
    """Values of ``wanted`` varIDs for the given input values (varID -> value; others at their initialValue)."""
    for var_id in inputs:
        if var_id not in model.variables or not model.variables[var_id].is_input:
            raise DaveMLError(f"{model.path}: {var_id!r} is not an input of the model")
    values = {var_id: _limited(model.variables[var_id], value) for var_id, value in inputs.items()}

    def value(var_id: str, chain: tuple[str, ...]) -> float:
        if var_id in values:
            return values[var_id]
        if var_id not in model.variables:
            raise DaveMLError(f"{model.path}: no variable {var_id!r}")
        if var_id in chain:
            raise DaveMLError(f"{model.path}: variables depend on each other in a loop: {' -> '.join(chain + (var_id,))}")
        variable = model.variables[var_id]
        where = f"{model.path}: variable {var_id!r}"
        if var_id in model.function_outputs:
            raise DaveMLError(f"{where}: is a table; the builder needs it as a number")
        if variable.calculation is not None:
            known = {s: value(s, chain + (var_id,)) for s in mathml_symbols(variable.calculation)}
            values[var_id] = evaluate_mathml(variable.calculation, known, where=where)
        elif variable.initial_value is not None:
            values[var_id] = variable.initial_value
        else:
            raise DaveMLError(f"{where}: has no value (no calculation nor initialValue)")
        values[var_id] = _limited(variable, values[var_id])
        return values[var_id]

    return {var_id: value(var_id, ()) for var_id in wanted}


def _limited(variable, value: float) -> float:
    """``value`` within the variable's minValue and maxValue."""
    if variable.min_value is not None:
        value = max(value, variable.min_value)
    if variable.max_value is not None:
        value = min(value, variable.max_value)
    return value
