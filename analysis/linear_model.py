"""A linear time-invariant model ``dx/dt = A x + B u``, ``y = C x + D u`` about a trim point.

Pure numpy: a model can come from JSBSim (``sortie.runner.flight.linearize``), from a fit to flight-test
traces, or be written by hand; the analysis code treats them all alike.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from sortie.errors import AnalysisError


class EigenDecomposition(NamedTuple):
    """Eigenvalues with right (columns) and left (rows) eigenvectors, ``left @ right = I``."""

    values: np.ndarray  # [1/s], shape (n,)
    right: np.ndarray  # shape (n, n), column i is the right eigenvector of values[i]
    left: np.ndarray  # shape (n, n), row i is the left eigenvector of values[i]


@dataclass(frozen=True, eq=False)
class LinearModel:
    """State-space matrices about an equilibrium, with the names of states, inputs and outputs.

    Names are JSBSim property names where the model comes from JSBSim (``aero/alpha-rad``,
    ``velocities/q-rad_sec``): they carry the units of the matrices' rows and columns.

    Parameters
    ----------
    A, B, C, D
        System, input, output and feedforward matrices, shapes (n, n), (n, m), (p, n), (p, m).
    state_names, input_names, output_names
        One name per state, input and output.
    condition
        What the model is linearised about and what produced it (trim state, aircraft,
        scenario name and hash, versions); JSON-serialisable.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    condition: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        names = {}
        for attr in ("state_names", "input_names", "output_names"):
            value = tuple(str(n) for n in getattr(self, attr))
            if len(set(value)) != len(value):
                raise AnalysisError(f"LinearModel: {attr} has repeated names: {value}")
            names[attr] = value
            object.__setattr__(self, attr, value)
        n, m, p = len(names["state_names"]), len(names["input_names"]), len(names["output_names"])
        for attr, shape in (("A", (n, n)), ("B", (n, m)), ("C", (p, n)), ("D", (p, m))):
            matrix = np.array(getattr(self, attr), dtype=float)
            if matrix.size == 0:
                matrix = matrix.reshape(shape)
            if matrix.shape != shape:
                raise AnalysisError(
                    f"LinearModel: matrix {attr} has shape {matrix.shape}; expected {shape} from "
                    f"{n} states, {m} inputs and {p} outputs"
                )
            if not np.all(np.isfinite(matrix)):
                raise AnalysisError(f"LinearModel: matrix {attr} has non-finite entries")
            matrix.setflags(write=False)
            object.__setattr__(self, attr, matrix)
        object.__setattr__(self, "condition", dict(self.condition))

    # -- views ----------------------------------------------------------------------------------

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    def state_index(self, name: str) -> int:
        """Index of a state by name.

        Raises
        ------
        KeyError
            No such state; the message lists the states.
        """
        try:
            return self.state_names.index(name)
        except ValueError:
            raise KeyError(f"no state {name!r}; states: {', '.join(self.state_names)}") from None

    def subsystem(self, states: Sequence[str]) -> LinearModel:
        """The model restricted to ``states`` (rows and columns of the others dropped).

        Exact when the dropped states do not feed back into the kept ones (kinematic
        integrators such as heading or position).
        """
        keep = [self.state_index(s) for s in states]
        return LinearModel(
            A=self.A[np.ix_(keep, keep)], B=self.B[keep, :], C=self.C[:, keep], D=self.D,
            state_names=tuple(states), input_names=self.input_names, output_names=self.output_names,
            condition=self.condition,
        )

    def eigen(self) -> EigenDecomposition:
        """Eigenvalues [1/s] and right and left eigenvectors of ``A``.

        Raises
        ------
        AnalysisError
            ``A`` is defective (repeated eigenvalues without independent eigenvectors), so
            eigenvectors, and participation factors built on them, are meaningless.
        """
        values, right = np.linalg.eig(self.A)
        condition_number = np.linalg.cond(right) if right.size else 1.0
        if not math.isfinite(condition_number) or condition_number > 1e12:
            raise AnalysisError(
                f"LinearModel: the system matrix is (nearly) defective (eigenvector condition number "
                f"{condition_number:.3g}); drop the kinematic integrator states before taking modes"
            )
        left = np.linalg.inv(right)
        return EigenDecomposition(values, right, left)

    # -- serialisation --------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Matrices as nested lists, names as lists, the condition as given: JSON-serialisable."""
        return {
            "state_names": list(self.state_names),
            "input_names": list(self.input_names),
            "output_names": list(self.output_names),
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "C": self.C.tolist(),
            "D": self.D.tolist(),
            "condition": self.condition,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> LinearModel:
        """The inverse of :meth:`to_dict`.

        Raises
        ------
        AnalysisError
            A key is missing or unknown, or the matrices do not match the names.
        """
        keys = ("state_names", "input_names", "output_names", "A", "B", "C", "D", "condition")
        missing = [k for k in keys if k not in data and k != "condition"]
        unknown = [k for k in data if k not in keys]
        if missing or unknown:
            raise AnalysisError(
                f"LinearModel.from_dict: missing keys {missing}, unknown keys {unknown}; valid keys: {', '.join(keys)}"
            )
        n, m, p = (len(data[k]) for k in ("state_names", "input_names", "output_names"))
        shapes = {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m)}
        matrices = {k: np.array(data[k], dtype=float).reshape(shapes[k]) if np.size(data[k]) == 0
                    else np.array(data[k], dtype=float) for k in shapes}
        return cls(
            **matrices,
            state_names=tuple(data["state_names"]),
            input_names=tuple(data["input_names"]),
            output_names=tuple(data["output_names"]),
            condition=dict(data.get("condition", {})),
        )
