"""The frame-rate check: the same flight simulated again at twice the frame rate, and from the two
fits each mode quantity's discretisation bias to first order.

The trace is the simulation as flown, a discrete system: JSBSim's control system reads the state
one frame old (``run()`` integrates before the models) and a first-order integrator errs by O(dt);
the linearization is of the continuous model and has neither. Where the trace's mode differs from
the continuous one by c·dt^p, the fits at dt and dt/2 give b = 2·(q(dt) − q(dt/2)) = 2·(1 − 2^-p)·c·dt^p:
the error itself for p = 1 (the frame delay's order: the stock A320's yaw-damped Dutch roll ζ is
−1.11, −0.58, −0.31, −0.17 % off at 240, 480, 960, 1920 Hz), more than it for any p > 1. |b| is a
difference between the simulation and the reference, not an error of the fit: it goes into the bar
the difference is measured in (``comparison_std``) in quadrature, and the fit's own bar stays.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from sortie.analysis.amplitude_check import QUANTITIES, same_mode
from sortie.analysis.identification import ModeEstimate
from sortie.analysis.mode_comparison import ModeComparison

FINER = 2.0  # the check's frame-rate factor


@dataclass(frozen=True)
class FrameRateBias:
    """One mode quantity fitted at the run's frame rate and at twice it."""

    mode: str
    quantity: str
    fitted: float  # q(dt)
    fitted_finer: float | None  # q(dt/2); None: the mode is flagged, not excited or changed kind there
    bias: float | None  # b = 2·(q(dt) − q(dt/2)), the frame rate's part of q(dt) to first order
    continuous_value: float | None  # q(dt) − b, the zero-step limit to first order
    note: str = ""  # why there is no bias


@dataclass(frozen=True)
class FrameRateCheck:
    """Every unflagged mode quantity of a run against the same run at ``finer_rate_hz``."""

    rate_hz: float
    finer_rate_hz: float
    rows: tuple[FrameRateBias, ...]
    bar: str = ("comparison_std = hypot(the comparison's bar without the check, |bias|): the frame rate's part "
                "is the simulation's difference from the continuous linearization, not an error of the fit "
                "(fitted_std unchanged)")

    def to_dict(self) -> dict:
        return {"rate_hz": self.rate_hz, "finer_rate_hz": self.finer_rate_hz, "bar": self.bar,
                "rows": [asdict(r) for r in self.rows]}

    def row(self, mode: str, quantity: str) -> FrameRateBias:
        for row in self.rows:
            if row.mode == mode and row.quantity == quantity:
                return row
        raise KeyError(f"no {quantity} of '{mode}' in the frame-rate check")


def check_frame_rate(estimates: list[ModeEstimate], finer: list[ModeEstimate], rate_hz: float) -> FrameRateCheck:
    """The frame-rate bias of each unflagged mode quantity in ``estimates`` (flown at ``rate_hz``),
    from ``finer``: the same flight at FINER times the rate, identified the same way."""
    where = f"at {FINER * rate_hz:g} Hz"
    rows = []
    for estimate in estimates:
        for mode in estimate.modes:
            if mode.flags or not mode.excited:
                continue
            other, why = same_mode(finer, estimate.axis, mode, where)
            for quantity, std_attribute in QUANTITIES:
                value = getattr(mode, quantity)
                if value is None or getattr(mode, std_attribute) is None:
                    continue
                finer_value = getattr(other, quantity) if other is not None else None
                if finer_value is None:
                    note = why or f"the {mode.name} changes stability {where}"
                    rows.append(FrameRateBias(mode.name, quantity, value, None, None, None, note))
                    continue
                bias = (value - finer_value) / (1.0 - 1.0 / FINER)
                rows.append(FrameRateBias(mode.name, quantity, value, finer_value, bias, value - bias))
    return FrameRateCheck(rate_hz, FINER * rate_hz, tuple(rows))


def apply_frame_rate_check(comparison: ModeComparison, check: FrameRateCheck) -> ModeComparison:
    """The comparison with each checked row's ``comparison_std`` widened by |bias| in quadrature and its
    ``difference_in_std`` measured in that; rows without a bias or a bar keep theirs, and a note says which."""
    biases = {(r.mode, r.quantity): r for r in check.rows}
    rows = []
    for row in comparison.rows:
        checked = biases.get((row.mode, row.quantity))
        bar = row.comparison_std if row.comparison_std is not None else row.fitted_std
        if checked is None or checked.bias is None or bar is None:
            rows.append(row)
            continue
        rows.append(row.measured_in(math.hypot(bar, checked.bias)))
    unchecked = [f"{r.mode} {r.quantity} ({r.note})" for r in check.rows if r.bias is None]
    notes = (f"frame-rate check: no bias for {', '.join(unchecked)}; those rows keep their bar",
             ) if unchecked else ()
    return comparison.rebarred(tuple(rows), notes)
