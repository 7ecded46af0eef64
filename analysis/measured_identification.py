"""Modes from measured data: a history sortie did not fly, with sensor noise, biases, a clock offset and gaps.

:func:`identify_measured_modes` puts the history on a fixed step (:func:`sortie.analysis.measured_trace.regularise_trace`),
fits each axis whose inputs moved (:mod:`sortie.analysis.identification`), optionally with the
outputs' time offset against the inputs (:mod:`sortie.analysis.time_offset`), and gives error bars
from the residual.

Error bars. The fit's standard errors hold two parts: the Cramér–Rao bound corrected for coloured
residuals (Morelli & Klein), and a bound on the bias of a model-structure error as large as the
residual's non-white part. On a simulation without noise the second is all there is; on measured
data the residual's colour is mostly the sensors' (and the air's), which the first part already
accounts for, so counting it again as model error widened the error bars about 17-fold in the
coverage test (tests/analysis/test_measured_identification.py). ``error_bars="residual"`` (the
default here) keeps the first part only; ``"with-structure"`` keeps both, as for a run.
Output biases need no option: the fit solves a constant per output.

Weights. Measured data are fitted with each output weighted by 1 / its own standard deviation
(``weighting="signal"``), not by the residual of the pass before as a run is: where the model's
structure is not exact the poles depend on the weights, and residual weights move with the noise
level, so the noisy fit would converge elsewhere than the noise-free one (docs/measured-data.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import pandas as pd

from sortie.analysis.control_inputs import PILOT, axis_moved
from sortie.analysis.identification import LATERAL, LONGITUDINAL, ModeEstimate, ModeFit, identify_modes
from sortie.analysis.measured_trace import DEFAULT_MAX_GAP_S, RegularTrace, regularise_trace
from sortie.analysis.time_offset import DEFAULT_MAX_OFFSET_S, STD_FIELDS, TimeOffset, identify_with_time_offset
from sortie.errors import AnalysisError

ERROR_BARS = ("residual", "with-structure")


@dataclass(frozen=True)
class MeasuredModes:
    """Each axis's modes from a measured history, its time offsets, and what was done to the history."""

    estimates: tuple[ModeEstimate, ...]
    time_offsets: dict[str, TimeOffset]  # axis -> offset, where one was estimated
    notes: tuple[str, ...]
    regular: RegularTrace  # the history as fitted: on a fixed step, gaps bridged


def identify_measured_modes(trace: pd.DataFrame, axis: str = "auto", inputs: str = PILOT, time_offset: bool = False,
                            max_offset_s: float = DEFAULT_MAX_OFFSET_S, error_bars: str = "residual",
                            max_gap_s: float = DEFAULT_MAX_GAP_S, label: str = "measured", *,
                            weighting: str = "signal") -> MeasuredModes:
    """The modes of a measured history.

    Parameters
    ----------
    trace
        ``time_s`` and signals named by JSBSim property; uneven steps and NaN allowed (see
        :func:`~sortie.analysis.measured_trace.regularise_trace`).
    axis, inputs
        As for :func:`sortie.analysis.identification.identify_modes`.
    time_offset
        Estimate the outputs' time offset against the inputs (searched in ±``max_offset_s`` [s]).
    error_bars
        "residual": the Cramér–Rao bound corrected for coloured residuals; "with-structure":
        plus the model-structure bound (as for a run).
    max_gap_s
        The longest gap bridged by interpolation [s].
    weighting
        The output weights of the fit (:func:`~sortie.analysis.identification.identify_axis`): "signal"
        (default: each output by 1 / its standard deviation, fixed by the data) or "residual" (as for a run).
    label
        Names the history in messages.

    Raises
    ------
    AnalysisError
        An unknown ``error_bars``, or as regularise_trace, identify_modes and identify_with_time_offset.
    """
    if error_bars not in ERROR_BARS:
        raise AnalysisError(f"error_bars {error_bars!r}; expected one of {', '.join(ERROR_BARS)}")
    regular = regularise_trace(trace, max_gap_s, label)
    offsets = {}
    if time_offset:
        axes = [name for name, spec in (("longitudinal", LONGITUDINAL), ("lateral", LATERAL))
                if axis_moved(regular.trace, spec["inputs"], inputs)] if axis == "auto" else [axis]
        if not axes:
            raise AnalysisError("no control surface moved in this trace: nothing excites a mode")
        estimates = []
        for name in axes:
            estimate, offsets[name] = identify_with_time_offset(regular.trace, name, inputs, max_offset_s,
                                                                weighting=weighting)
            estimates.append(estimate)
    else:
        estimates = identify_modes(regular.trace, axis, inputs=inputs, weighting=weighting)
    if error_bars == "residual":
        estimates = [residual_error_bars(e) for e in estimates]
    return MeasuredModes(tuple(estimates), offsets, regular.notes, regular)


def residual_error_bars(estimate: ModeEstimate) -> ModeEstimate:
    """``estimate`` with each standard error reduced to its noise part (the model-structure part taken out)."""
    modes = tuple(_without_structure(m) for m in estimate.modes)
    return replace(estimate, modes=modes, standard_errors=(
        "Cramér–Rao bound corrected for coloured residuals (Morelli & Klein), from the residual; the "
        "model-structure bound is left out (measured data: the residual's colour is the sensors')"))


def _without_structure(mode: ModeFit) -> ModeFit:
    changes = {}
    for value_field, std_field in STD_FIELDS.items():
        std, structure = getattr(mode, std_field), mode.structure_std.get(value_field)
        if std is not None and structure is not None:
            changes[std_field] = math.sqrt(max(std**2 - structure**2, 0.0))
    return replace(mode, structure_std={}, **changes)
