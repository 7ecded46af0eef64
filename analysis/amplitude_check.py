"""The flight-test linearity check: the same manoeuvre flown again at a smaller amplitude, and from
the two fits each mode quantity's amplitude bias to first order.

With q = q0 + k·a over the amplitude a, the fits at a and at s·a give the bias of the fit at a,
b = k·a = (q(a) − q(s·a)) / (1 − s), and the small-amplitude value q0 = q(a) − b (at s = 1/2:
b = 2·(q(a) − q(a/2)), q0 = 2·q(a/2) − q(a)). That is the error a pole shift following the
amplitude causes, which no residual of one trace shows (docs/identification.md, error bars).
The error of q(a) is b plus the error of q0, so the bar is hypot(AMPLITUDE_BAR_FACTOR·|b|, the
noise part of q0, the structure floor): q0's noise from both fits' noise parts (at s = 1/2:
hypot(noise(a), 2·noise(a/2))); the structure floor is the single-trace structure bound's part
that does not scale with the amplitude, split as q is (2·structure(a/2) − structure(a), at least
0): an unmodelled lag or engine state leaves a residual of the same relative size at every
amplitude, a nonlinearity one that shrinks with it, and b has taken the place of the latter.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from sortie.analysis.identification import ModeEstimate, ModeFit
from sortie.analysis.mode_comparison import ModeComparison

HALF = 0.5  # the check's amplitude scale
# The amplitude part of the bar is AMPLITUDE_BAR_FACTOR·|b|. An error growing as a^p gives
# b = 2·(1 − 2^-p)·error: the first-order bias understates an error that grows slower than the
# amplitude (the F-18 short period's ωn: +1.49 % at 2°, +1.15 % at 1°, b = 0.68 %, p ≈ 0.37) and
# overstates a faster one. 2.4 covers p >= 0.34 and stays within 3x for p <= 1.5 (tuned on the
# F-18 elevator-pulse series; docs/identification.md has the figures)
AMPLITUDE_BAR_FACTOR = 2.4

QUANTITIES = (  # (quantity, its standard error on ModeFit)
    ("omega_n_rad_s", "omega_n_std_rad_s"),
    ("zeta", "zeta_std"),
    ("time_constant_s", "time_constant_std_s"),
    ("time_to_double_s", "time_to_double_std_s"),
)


@dataclass(frozen=True)
class AmplitudeBias:
    """One mode quantity fitted at the amplitude flown and at the check's smaller one."""

    mode: str
    quantity: str
    fitted: float  # q(a)
    fitted_smaller: float | None  # q(s·a); None: the mode is flagged, not excited or changed kind there
    bias: float | None  # b = (q(a) − q(s·a)) / (1 − s), the amplitude's part of q(a) to first order
    small_amplitude_value: float | None  # q0 = q(a) − b
    noise_std: float  # the fit's noise part of the bar at a
    structure_std: float  # the single-trace structure bound at a (structure_std), replaced by the amplitude part
    small_amplitude_noise_std: float | None  # the noise part of q0, from both fits' noise parts
    structure_floor_std: float | None  # the part of structure_std that does not scale with the amplitude
    amplitude_std: float | None  # AMPLITUDE_BAR_FACTOR·|b|
    # hypot(small_amplitude_noise_std, amplitude_std, structure_floor_std): the bar with the check; None: no bias
    bar_std: float | None
    note: str = ""  # why there is no bias


@dataclass(frozen=True)
class AmplitudeCheck:
    """Every unflagged mode quantity of a run against the same run at ``scale`` times its inputs."""

    scale: float
    rows: tuple[AmplitudeBias, ...]
    bar: str = (f"hypot(small_amplitude_noise_std, amplitude_std, structure_floor_std), amplitude_std = "
                f"{AMPLITUDE_BAR_FACTOR:g}·|bias|, small_amplitude_noise_std the noise part of q0 (both fits' "
                "noise parts), structure_floor_std the part of the single-trace structure bound (structure_std, "
                "kept) that does not shrink with the amplitude; where compared with the linearization the "
                "comparison adds response_gap in quadrature")

    def to_dict(self) -> dict:
        return {"scale": self.scale, "bar": self.bar, "rows": [asdict(r) for r in self.rows]}

    def row(self, mode: str, quantity: str) -> AmplitudeBias:
        for row in self.rows:
            if row.mode == mode and row.quantity == quantity:
                return row
        raise KeyError(f"no {quantity} of '{mode}' in the amplitude check")


def check_amplitude(estimates: list[ModeEstimate], smaller: list[ModeEstimate], scale: float = HALF) -> AmplitudeCheck:
    """The amplitude bias of each unflagged mode quantity in ``estimates`` (fitted at amplitude a),
    from ``smaller``: the same manoeuvre at ``scale``·a, identified the same way."""
    if not 0.0 < scale < 1.0:
        raise ValueError(f"amplitude check scale {scale!r}: expected between 0 and 1")
    rows = []
    for estimate in estimates:
        for mode in estimate.modes:
            if mode.flags or not mode.excited:
                continue
            other, why = same_mode(smaller, estimate.axis, mode, "at the smaller amplitude")
            for quantity, std_attribute in QUANTITIES:
                value, std = getattr(mode, quantity), getattr(mode, std_attribute)
                if value is None or std is None:
                    continue
                structure = mode.structure_std.get(quantity, 0.0)
                noise = _noise_std(mode, quantity, std)
                half = getattr(other, quantity) if other is not None else None
                note = why if other is None else ("" if half is not None else
                                                  f"the {mode.name} changes stability at {scale:g} of the amplitude")
                if half is None:
                    rows.append(AmplitudeBias(mode.name, quantity, value, None, None, None, noise, structure,
                                              None, None, None, None, note))
                    continue
                bias = (value - half) / (1.0 - scale)
                # q0 = (q(s·a) − s·q(a)) / (1 − s): its noise from both fits' (independent) noise parts
                half_noise = _noise_std(other, quantity, getattr(other, std_attribute))
                q0_noise = math.hypot(scale * noise, half_noise) / (1.0 - scale)
                # structure(a) = floor + (the nonlinearity's part, proportional to a), split as q is
                floor = max((other.structure_std.get(quantity, 0.0) - scale * structure) / (1.0 - scale), 0.0)
                amplitude_std = AMPLITUDE_BAR_FACTOR * abs(bias)
                rows.append(AmplitudeBias(mode.name, quantity, value, half, bias, value - bias, noise, structure,
                                          q0_noise, floor, amplitude_std, math.hypot(q0_noise, amplitude_std, floor)))
    return AmplitudeCheck(scale, tuple(rows))


def apply_amplitude_check(comparison: ModeComparison, check: AmplitudeCheck) -> ModeComparison:
    """The comparison with each checked row's bar (``fitted_std``) the check's, and its
    ``comparison_std`` and ``difference_in_std`` with that bar in place of the single-trace one (what
    the row's comparison added to it, response_gap and a fitted response's own bar, stays); rows
    without a bias keep theirs."""
    biases = {(r.mode, r.quantity): r for r in check.rows}
    rows = []
    for row in comparison.rows:
        checked = biases.get((row.mode, row.quantity))
        if checked is None or checked.bar_std is None or row.fitted_std is None:
            rows.append(row)
            continue
        added_sq = max((row.comparison_std or row.fitted_std) ** 2 - row.fitted_std**2, 0.0)
        rows.append(row.measured_in(math.sqrt(checked.bar_std**2 + added_sq), fitted_std=checked.bar_std))
    unchecked = [f"{r.mode} {r.quantity} ({r.note})" for r in check.rows if r.bias is None]
    notes = (f"amplitude check: no bias for {', '.join(unchecked)}; those rows keep the single-trace bar",
             ) if unchecked else ()
    return comparison.rebarred(tuple(rows), notes)


def _noise_std(mode: ModeFit, quantity: str, std: float) -> float:
    """The noise part of a quantity's standard error (the total without its structure part)."""
    return math.sqrt(max(std**2 - mode.structure_std.get(quantity, 0.0) ** 2, 0.0))


def same_mode(others: list[ModeEstimate], axis: str, mode: ModeFit, where: str) -> tuple[ModeFit | None, str]:
    """The same mode in another flight's fit (``where`` names that flight in the reason), or why
    there is none to take a bias from."""
    for estimate in others:
        if estimate.axis != axis:
            continue
        for other in estimate.modes:
            if other.name == mode.name:
                if other.flags:
                    return None, f"flagged {where}: {other.flags[0]}"
                if not other.excited:
                    return None, f"not excited {where}"
                return other, ""
        return None, f"not found {where}"
    return None, f"no {axis} fit {where}"
