"""A time offset between a measured history's inputs and outputs, estimated with the modes.

Flight-test inputs and outputs often come from different recorders, or a sensor reports late:
the outputs are stamped ``offset_s`` later than they happened relative to the inputs. An
output-error fit that does not know this reads the delay as dynamics. :func:`identify_with_time_offset`
estimates the offset as one more parameter of the output-error fit
(:func:`sortie.analysis.identification.identify_axis`), by profiling: for each trial offset (a
grid of sample steps, refined by a parabola) the
inputs (the ``fcs/`` columns) are delayed by it (linear interpolation, the first sample held
before the start) and the modes fitted; the offset minimises the maximum-likelihood cost of
unknown per-output noise variances, sum over outputs of log(residual variance). Its standard error
is from the cost's curvature, and it widens the modes' error bars by the modes' sensitivity to
the offset (law of total variance: var m = var(m | offset) + (dm/d offset)^2 var(offset)).

Output biases (a constant offset on each measured output, a sensor's zero error) need no option:
the fit solves a constant per output with its residues, so a bias moves no mode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from sortie.analysis.control_inputs import PILOT
from sortie.analysis.identification import ModeEstimate, ModeFit, identify_axis
from sortie.errors import AnalysisError
from sortie.trace import TIME_COLUMN

INPUT_PREFIX = "fcs/"  # the columns that are inputs (pilot commands and surface positions); the others are outputs
DEFAULT_MAX_OFFSET_S = 0.25
# the offset is searched on a grid of sample steps (coarser where that would take more than this many
# steps), then refined by the parabola through the best point and its neighbours: the cost can be
# jagged between neighbouring steps, and a local search from a coarse grid stopped in a dip two
# samples off on the stock rudder_kick script (whose fit is ill-conditioned: docs/measured-data.md)
MAX_GRID_STEPS = 40
STD_FIELDS = {  # a mode's quantity -> its standard error's field
    "omega_n_rad_s": "omega_n_std_rad_s", "zeta": "zeta_std", "time_constant_s": "time_constant_std_s",
    "time_to_double_s": "time_to_double_std_s"}


@dataclass(frozen=True)
class TimeOffset:
    """The outputs' delay against the inputs, as estimated."""

    offset_s: float  # an output stamped t was measured at t - offset_s, on the inputs' clock [s]
    std_s: float  # its standard error [s]
    searched_s: tuple[float, float]  # the interval searched [s]
    evaluations: int  # fits of the modes the search took

    def to_dict(self) -> dict:
        return {"offset_s": self.offset_s, "std_s": self.std_s, "searched_s": list(self.searched_s),
                "evaluations": self.evaluations}


def delay_inputs(trace: pd.DataFrame, offset_s: float) -> pd.DataFrame:
    """``trace`` with its input columns (``fcs/``) delayed by ``offset_s`` [s] (the first sample held before the start)."""
    time_s = trace[TIME_COLUMN].to_numpy(dtype=float)
    shifted = trace.copy()
    for column in trace.columns:
        if column.startswith(INPUT_PREFIX):
            shifted[column] = np.interp(time_s - offset_s, time_s, trace[column].to_numpy(dtype=float))
    return shifted


def identify_with_time_offset(trace: pd.DataFrame, axis: str, inputs: str = PILOT,
                              max_offset_s: float = DEFAULT_MAX_OFFSET_S, *,
                              weighting: str = "residual") -> tuple[ModeEstimate, TimeOffset]:
    """The modes of one axis and the outputs' time offset against the inputs, fitted together.

    Parameters
    ----------
    trace
        A uniformly sampled trace (:func:`sortie.analysis.measured_trace.regularise_trace`).
    axis, inputs, weighting
        As for :func:`sortie.analysis.identification.identify_axis`.
    max_offset_s
        The offset is searched in [-max_offset_s, max_offset_s] [s].

    Returns
    -------
    (ModeEstimate, TimeOffset)
        The fit at the estimated offset, its error bars widened by the offset's uncertainty.

    Raises
    ------
    AnalysisError
        ``max_offset_s`` not positive, the best offset at the edge of the interval searched, or as
        :func:`~sortie.analysis.identification.identify_axis`.
    """
    if not max_offset_s > 0:
        raise AnalysisError(f"max_offset_s {max_offset_s!r}; expected a positive time [s]")
    time_s = trace[TIME_COLUMN].to_numpy(dtype=float)
    dt = float(np.median(np.diff(time_s)))
    fits: dict[float, ModeEstimate] = {}

    def fit(offset_s: float) -> ModeEstimate:
        if offset_s not in fits:
            fits[offset_s] = identify_axis(delay_inputs(trace, offset_s), axis, inputs, weighting=weighting)
        return fits[offset_s]

    def cost(offset_s: float) -> float:
        return float(sum(math.log(rms**2) for rms in fit(offset_s).residual_rms.values() if rms > 0))

    step = max(dt, 2 * max_offset_s / MAX_GRID_STEPS)
    reach = math.floor(max_offset_s / step + 1e-9)
    grid = step * np.arange(-reach, reach + 1)
    if len(grid) < 3:
        raise AnalysisError(f"max_offset_s {max_offset_s!r}; expected at least the sample step ({dt:.4g} s)")
    with threadpool_limits(limits=1, user_api="blas"):  # as identify_modes: tall, thin matrices
        costs = [cost(float(t)) for t in grid]
        best = int(np.argmin(costs))
        if best in (0, len(grid) - 1):
            raise AnalysisError(f"{axis}: the best time offset is at the edge of the {max_offset_s:g} s searched "
                                f"({grid[best]:+.3g} s); expected an offset inside it (search further)")
        low, middle, high = costs[best - 1:best + 2]
        if not low - 2 * middle + high > 0:
            raise AnalysisError(f"{axis}: the fit does not change with the time offset about {grid[best]:+.3g} s: "
                                f"the data do not determine it; expected a response to an input that moved")
        curvature = (low - 2 * middle + high) / step**2
        offset = float(grid[best] - step * (high - low) / (2 * (low - 2 * middle + high)))  # the parabola's vertex
        estimate = fit(offset)
    samples = round((estimate.window_s[1] - estimate.window_s[0]) / dt) + 1
    # the log-likelihood is -(N/2) * cost: the offset's variance is 1 / (N/2 * curvature)
    std = math.sqrt(2.0 / (samples * curvature))
    before, after = fits[float(grid[best - 1])], fits[float(grid[best + 1])]
    modes = tuple(_widened(mode, before.mode(mode.name), after.mode(mode.name), step, std) for mode in estimate.modes)
    note = (f"time offset of the outputs against the inputs estimated: {offset:+.4g} ± {std:.2g} s "
            f"(searched ±{max_offset_s:g} s in {step:.3g}-s steps); the error bars include its uncertainty")
    result = replace(estimate, modes=modes, diagnostics=estimate.diagnostics + (note,))
    return result, TimeOffset(offset, std, (-max_offset_s, max_offset_s), len(fits))


def _widened(mode: ModeFit, low: ModeFit, high: ModeFit, h: float, offset_std: float) -> ModeFit:
    """The mode with each standard error widened by its sensitivity to the offset times the offset's standard error."""
    changes = {}
    for value_field, std_field in STD_FIELDS.items():
        std = getattr(mode, std_field)
        if std is None or getattr(low, value_field) is None or getattr(high, value_field) is None:
            continue
        slope = (getattr(high, value_field) - getattr(low, value_field)) / (2 * h)
        changes[std_field] = math.hypot(std, slope * offset_std)
    return replace(mode, **changes)
