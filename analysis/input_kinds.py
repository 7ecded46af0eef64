"""The test inputs of the linear toolkit's time responses (a light module: the CLI takes its choices here)."""

import enum


class InputKind(enum.Enum):
    """An input signal of :func:`sortie.analysis.transfer_functions.simulate_response`."""

    IMPULSE = "impulse"
    STEP = "step"
    RAMP = "ramp"
    DOUBLET = "doublet"
    IDEAL_DOUBLET = "ideal-doublet"
