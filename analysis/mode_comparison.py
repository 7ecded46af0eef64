"""Identified modes side by side with a linear model's, with the differences."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

from sortie.analysis.identification import ModeEstimate, ModeFit
from sortie.analysis.linear_modes import ModeSet
from sortie.analysis.mode_names import ModeName
from sortie.analysis.reference_reliability import ColumnCheck, SmoothnessCheck

# (quantity, ModeFit attribute, its standard error)
BEYOND_THREE_STD = "differences beyond three standard errors"  # the note that lists them begins so
_QUANTITIES = (
    ("omega_n_rad_s", "omega_n_rad_s", "omega_n_std_rad_s"),
    ("zeta", "zeta", "zeta_std"),
    ("time_constant_s", "time_constant_s", "time_constant_std_s"),
    ("time_to_double_s", "time_to_double_s", "time_to_double_std_s"),
)


# the linear model's response, fitted as the trace was, shows the linearization's eigenvalue when
# it lands this close to it [%] (the shipped cases: within 0.1 %)
RESPONSE_AGREES_PERCENT = {"omega_n_rad_s": 5.0, "zeta": 10.0, "time_constant_s": 10.0, "time_to_double_s": 10.0}

# A fit learns a decaying mode's rate from t e^(sigma t) (its response's sensitivity to sigma): the share of
# that information within x time constants of the input is 1 - e^(-2x) (1 + 2x + 2x^2), 99 % at x = 4.2.
# Past that the mode's response is over, and where the aircraft leaves its trim later the mode was
# flown about the trim.
RESPONSE_TIME_CONSTANTS = 4.2


@dataclass(frozen=True)
class ModeDifference:
    """One quantity of one mode: fitted (with standard error), linearized, difference."""

    mode: ModeName
    quantity: str
    fitted: float
    fitted_std: float | None
    linearized: float | None
    difference_percent: float | None
    difference_in_std: float | None  # |fitted - compared_value| / comparison_std
    output_set_spread: float | None = None  # largest change with one output left out of the fit
    flags: tuple[str, ...] = ()  # why the model does not support the mode (then no standard error)
    # the linear model's own response to the trace's inputs, fitted as the trace was: the fit's own
    # error on this manoeuvre is (linear_response_fitted - linearized)
    linear_response_fitted: float | None = None
    reference_describes_flight: bool | None = None  # None: not checked (no trace replay)
    # what the differences are taken against: "linearization" (its eigenvalue), or "linear response
    # fitted" where the linearization's own response to this input, fitted as the trace was, does
    # not show its eigenvalue (beyond RESPONSE_AGREES): the manoeuvre shows another pole there
    compared_with: str = "linearization"
    # |linear_response_fitted - linearized|: what the fit gets wrong on the linear model's own response
    # to these inputs, a structure error of the fit (in the bar whichever the row is compared with)
    response_gap: float | None = None
    # whether the linearization is smooth in its trim point for this mode (None: not checked); False:
    # linearized again at stepped trims the mode jumps (:mod:`sortie.analysis.reference_reliability`),
    # so the reference does not resolve it: "reference not reliable", whatever the difference
    reference_reliable: bool | None = None
    # the quantity of the reference with its rigid-body columns differentiated again (None: not checked)
    redifferentiated: float | None = None
    # the standard error the difference is measured in (difference_in_std's denominator): fitted_std
    # with the fit's own error on the linear response (and that fit's bar), the reference's own
    # (|redifferentiated - linearized|) and |drift_shift| added
    comparison_std: float | None = None
    # what the reference moves by at the condition the flight drifted to without inputs (its mean
    # departure times the slope through the stepped trims; None: no baseline or no smoothness check)
    drift_shift: float | None = None
    # whether the flight without inputs leaves the trim while this mode's response lasts (its input's start
    # plus RESPONSE_TIME_CONSTANTS of its decay; an undamped or growing mode: the record): then the
    # reference does not describe the condition it was flown about (None: no reference check)
    left_the_trim: bool | None = None

    @property
    def compared_value(self) -> float | None:
        """The value the difference is taken against (``compared_with``'s)."""
        return self.linearized if self.compared_with == "linearization" else self.linear_response_fitted

    def measured_in(self, bar: float, **changes) -> ModeDifference:
        """The row with its difference measured in ``bar`` (``comparison_std``), and ``changes``."""
        reference = self.compared_value
        in_std = abs(self.fitted - reference) / bar if reference is not None and bar else None
        return replace(self, comparison_std=bar, difference_in_std=in_std, **changes)


@dataclass(frozen=True)
class ModeComparison:
    """Every comparable quantity of the identified modes against the linear model's."""

    rows: tuple[ModeDifference, ...]
    notes: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"rows": [asdict(r) for r in self.rows], "notes": list(self.notes)}

    def row(self, mode: str, quantity: str) -> ModeDifference:
        for row in self.rows:
            if row.mode == mode and row.quantity == quantity:
                return row
        raise KeyError(f"no {quantity} of '{mode}' in the comparison")

    def rebarred(self, rows: tuple[ModeDifference, ...], notes: tuple[str, ...] = ()) -> ModeComparison:
        """The comparison with ``rows`` whose bars a check changed: the note on differences beyond three
        standard errors said again from them, and ``notes`` added."""
        kept = tuple(n for n in self.notes if not n.startswith(BEYOND_THREE_STD))
        beyond = _beyond_note(rows)
        return ModeComparison(rows, kept + notes + ((beyond,) if beyond else ()))


def compare_modes(estimates: list[ModeEstimate], linear: ModeSet | None,
                  response_estimates: list[ModeEstimate] | None = None,
                  describes_flight: bool | None = None,
                  smoothness: SmoothnessCheck | None = None,
                  column: ColumnCheck | None = None, drift_share: float | None = None,
                  departs_at_s: float | None = None) -> ModeComparison:
    """Fitted modes against the linearization's modes of the same names.

    A fitted value more than three of its standard errors from the linearized one is a real
    difference, not estimation noise; the notes say what usually causes it.

    Parameters
    ----------
    response_estimates
        The linear model's response to the trace's inputs, identified as the trace was
        (:mod:`sortie.analysis.linear_replay`): each row then shows it beside the linearization, and
        is compared with it where it does not show the linearization's eigenvalue.
    describes_flight
        Whether the linear model, flown with the trace's inputs, reproduces the trace; False
        marks every row's reference as not describing the flight (its differences are the
        linearization's, not the fit's).
    smoothness, column
        The linearization at stepped trims, and with its rigid-body columns differentiated again
        (:mod:`sortie.analysis.reference_reliability`): a mode either finds unreliable has
        ``reference_reliable`` False (decided from the linearizations alone, not from the fitted modes);
        what the second moves a quantity by is in its bar.
    drift_share
        The flight without inputs' mean departure from the trim in what ``smoothness`` stepped (a share):
        the quantity moves by that times the slope through the stepped trims, which goes into the bar.
    departs_at_s
        When the flight without inputs leaves the trim (the reference check's; None: it does not, or
        no baseline companion was checked, where ``describes_flight`` is None): a mode whose response
        lasts past then (:func:`response_ends_s`) has ``left_the_trim`` and no reference that describes it.
    """
    rows, notes = [], []
    for estimate in estimates:
        for fitted in estimate.modes:
            reference = _linear_mode(linear, fitted.name)
            outlasts_trim = (departs_at_s is not None and response_ends_s(estimate, fitted) > departs_at_s
                             if describes_flight is not None else None)
            describes = describes_flight and not outlasts_trim if describes_flight is not None else None
            for quantity, attribute, std_attribute in _QUANTITIES:
                value = getattr(fitted, attribute)
                if value is None:
                    continue
                std = getattr(fitted, std_attribute)
                linearized = getattr(reference, attribute) if reference is not None else None
                response, response_std = _response_fitted(response_estimates, estimate.axis, fitted.name, attribute,
                                                          std_attribute)
                other, against = _reference_value(quantity, linearized, response)
                percent = 100.0 * (value - other) / other if other else None
                gap = abs(response - linearized) if response is not None and linearized is not None else None
                # the fit's own error on the linear model's response is a bound the fit of the trace may also
                # carry (the stock F-15's short period, -2.3 %), whichever it is compared with; against that
                # fitted response two estimates are compared, and its own bar counts too (the c172p's spiral,
                # survey seed 37: 57.7 +- 1.3 s against a fitted response of 65.5 +- 2.1 s whose eigenvalue is
                # 55.5 s: the fit misses by 10 s on exact linear data, where its bars said 2)
                spread = response_std if against != "linearization" else None
                # the reference's own error is at least what differentiating its columns again moves it by
                # (the stock f15's short-period zeta: 0.8568 against 0.8416, where the fit's bar is 0.0035);
                # the fitted response is the linear model's too, so it carries the same error
                again = column.value(str(fitted.name), attribute) if column is not None else None
                unsure = abs(again - linearized) if again is not None and linearized is not None else None
                # the aircraft drifting without inputs flies the pulse about another condition (the stock 737 at
                # 28000 ft, survey seed 71: airspeed -0.58 % over 200 s, the phugoid omega_n +0.24 % off the trim's)
                drifted = smoothness.shift(str(fitted.name), attribute, drift_share) if smoothness is not None else None
                bar = math.hypot(std, gap or 0.0, spread or 0.0, unsure or 0.0, drifted or 0.0) if std else None
                in_std = abs(value - other) / bar if other is not None and bar else None
                flags = fitted.flags or _response_refuses(response_estimates, estimate.axis, fitted.name)
                if flags and not fitted.flags:
                    std, in_std, bar = None, None, None  # a flagged row keeps no error bar
                checks = [c for c in (smoothness, column) if c is not None]
                reliable = None if not checks or reference is None else all(
                    c.reliable(str(fitted.name)) for c in checks)
                rows.append(ModeDifference(fitted.name, quantity, value, std, linearized, percent, in_std,
                                           _spread(fitted, quantity), flags, response, describes,
                                           against, gap, reliable, again, bar, drifted, outlasts_trim))
    moved = [f"{r.mode} {r.quantity}" for r in rows if r.compared_with != "linearization"]
    if moved:
        notes.append(f"the linear model's own response to these inputs, fitted as the trace was, does not show the "
                     f"linearization's eigenvalue for {', '.join(moved)} (another pole dominates it in this manoeuvre, "
                     f"e.g. a control-system filter): those rows are compared with that fitted response")
    flagged = {r.mode: r.flags for r in rows if r.flags}
    for mode, flags in flagged.items():
        notes.append(f"{mode} flagged, no error bars: {'; '.join(flags)}")
    left = list(dict.fromkeys(str(r.mode) for r in rows if r.left_the_trim))
    if left and describes_flight:
        notes.append(f"{', '.join(left)}: the response lasts past {departs_at_s:.3g} s, where the flight without "
                     f"inputs leaves the trim (the reference check says by how much and why): flown about another "
                     f"condition than the linearization's, compared with no reference")
    if describes_flight is False:
        notes.append("the linear model does not describe this flight (the reference check says why: its replay, or "
                     "the flight without inputs leaving the trim): its modes are not the flight's, and a difference "
                     "from them is the linearization's, not the fit's")
    unreliable = list(dict.fromkeys(str(r.mode) for r in rows if r.reference_reliable is False))
    if unreliable:
        notes.append(f"reference not reliable for {', '.join(unreliable)}: JSBSim's linearization does not determine "
                     f"it (not smooth in the trim point, or moved by its rigid-body columns differentiated again: see "
                     f"smoothness and redifferentiated_columns), so a difference from it is not the fit's")
    beyond = _beyond_note(rows)
    notes += [beyond] if beyond else []
    if linear is None:
        notes.append("no linear model to compare with")
    return ModeComparison(rows=tuple(rows), notes=tuple(notes))


def response_ends_s(estimate: ModeEstimate, mode: ModeFit) -> float:
    """When ``mode``'s response to the input is over [s, the trace's time]: RESPONSE_TIME_CONSTANTS of its
    decay after the input's first move; never (inf) for a mode that does not decay."""
    start = estimate.input_start_s if estimate.input_start_s is not None else estimate.window_s[0]
    return start + RESPONSE_TIME_CONSTANTS / -mode.eigenvalue_real if mode.eigenvalue_real < 0 else math.inf


def _beyond_note(rows: list[ModeDifference] | tuple[ModeDifference, ...]) -> str | None:
    """The note on the differences beyond three standard errors (a reliable reference that describes the flight)."""
    real = [r for r in rows if r.difference_in_std is not None and r.difference_in_std > 3.0
            and r.reference_reliable is not False and r.reference_describes_flight is not False]
    if not real:
        return None
    listed = ", ".join(f"{r.mode} {r.quantity} {r.difference_percent:+.2f} %" for r in real)
    return (f"{BEYOND_THREE_STD}: {listed}. The linearization is JSBSim's finite-difference Jacobian of the "
            f"continuous model at the trim point; the fit sees the simulation as flown: discretised by its "
            f"integrators and frame rate, and the nonlinear aircraft over the manoeuvre's amplitude (and the trim "
            f"drifting, e.g. altitude in a phugoid). --rate-check and --amplitude-check measure the first two; "
            f"fourth-order integrators or a baseline run show the others.")


def _spread(fitted, quantity):
    """The output-set spread of a quantity (time constants and times to double from the eigenvalue's)."""
    spread = fitted.output_set_spread
    if quantity in spread:
        return spread[quantity]
    if "eigenvalue_real" in spread and fitted.eigenvalue_real:
        scale = 1.0 if quantity == "time_constant_s" else math.log(2)
        return scale * spread["eigenvalue_real"] / fitted.eigenvalue_real**2
    return None


def _reference_value(quantity, linearized, response):
    """The value a fitted quantity is compared with, and what it is."""
    if linearized is None or response is None or not linearized:
        return linearized, "linearization"
    if abs(response - linearized) / abs(linearized) * 100.0 <= RESPONSE_AGREES_PERCENT[quantity]:
        return linearized, "linearization"
    return response, "linear response fitted"


def _response_refuses(response_estimates, axis, name):
    """Why the mode is not determined by this manoeuvre where the linear model's own response, fitted
    as the trace was, does not give it (flagged, or not found): what the fit cannot recover from the
    model's response it cannot be trusted to recover from the flight. Empty where it does, or where
    that response was not fitted."""
    for estimate in response_estimates or ():
        if estimate.axis != axis:
            continue
        for mode in estimate.modes:
            if mode.name == name:
                if not mode.flags:
                    return ()
                return ((f"the linear model's own response to these inputs, fitted as the trace was, refuses the "
                        f"{name} ({mode.flags[0]}): this manoeuvre does not determine it"),)
        return (f"the linear model's own response to these inputs, fitted as the trace was, has no {name}",)
    return ()


def _response_fitted(response_estimates, axis, name, attribute, std_attribute):
    """The quantity as fitted to the linear model's response and its standard error ((None, None) where
    that fit lacks it or flags it)."""
    for estimate in response_estimates or ():
        if estimate.axis != axis:
            continue
        for mode in estimate.modes:
            if mode.name == name and not mode.flags:
                return getattr(mode, attribute), getattr(mode, std_attribute)
    return None, None


def _linear_mode(linear: ModeSet | None, name: str):
    if linear is None:
        return None
    try:
        return linear.by_name(name)
    except KeyError:
        return None

