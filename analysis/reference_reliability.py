"""Is the linearization a reliable reference? Two checks that use the linearizations only, never the fitted modes.

**Its rigid-body columns, differentiated again.** The runner differentiates each rigid-body rate with
respect to each rigid-body state itself (airspeed, angle of attack and sideslip, body rates: central
differences, each side settled until the rates stop changing: ``condition['redifferentiated_columns']``);
the model with those columns in place of JSBSim's gives each mode again. JSBSim's settling stops early,
which leaves the engine's thrust and the loop through a lift that depends on alphadot unconverged (the
stock c172p at 86.82 kt, 7200 ft: d(vt)/dt per ft/s -0.0585 against -0.0517, the phugoid zeta 0.0772
against 0.0651, the flight's 0.0658; the stock f15 at 13400 ft, mach 0.575: d(alphadot)/dq 1.064
against 1.000, the short period 2.81 rad/s against 2.72, the flight's 2.73). Where a mode quantity
moves by more than half the comparison's limit, JSBSim's Jacobian does not determine it; whatever it
moves by is a bound on the reference's own error, and goes into the comparison's bar.

**Smoothness in the trim point.**
A linearization is the Jacobian of a smooth model at the trim: linearized at the trim and at trims
a small step away (airspeed x (1 + s) for a few s of a few tenths of a percent), each mode quantity
moves along a straight line to within O(s^2). Where a quantity lies off the line through the
stepped trims by more than a share of the comparison's relative limit, the Jacobian is not the
derivative of a smooth model there. JSBSim's (``FGStateSpace``) re-initialises the model after each
state step of 1e-4: the propeller restarts at twice its idle rpm and ``FGPropulsion::GetSteadyState``
marches the engine until the thrust changes by less than 1e-4 lbf per step, and its settling stops
after two such passes (its test, the sum of all states unchanged to machine epsilon, is met at once):
the thrust is left unconverged by up to ~1e-4 lbf, an error of ~0.01 1/s in d(vt)/dt over its step
(and the rpm state's own step is lost: its column of A is ~0); on the stock c172p at 7200 ft its
phugoid zeta is 0.0772 at 86.82 kt and -0.249 at 86.84 kt
(docs/identification.md). The criterion uses only the linearizations, never the fitted modes.

Pure numerics on linear models and their :class:`~sortie.analysis.linear_modes.ModeSet` values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sortie.analysis.linear_model import LinearModel
from sortie.analysis.linear_modes import ModeSet, classify_modes

# the trim's airspeed steps, as shares of the airspeed (the stock c172p at 86.82 kt, 7200 ft: its
# phugoid zeta 0.0772 at the trim, -0.389 at -0.25 %, 0.0833 at +0.25 %, 0.0774 / 0.0770 at -/+ 0.5 %);
# a smooth model's departure from a straight line over them is O(step^2), ~1e-5 of the value
TRIM_STEP_FRACTIONS = (-0.005, -0.0025, 0.0025, 0.005)
# the comparison's relative limits [%] (ωn 5 %, ζ and time constants 10 %); a reference whose values
# lie off their line by more than half the limit can by its own error alone turn a difference of half
# the limit into one beyond it (the shipped c172p at 100 kt, 5000 ft: its phugoid zeta 4.3 % off)
LIMIT_PERCENT = {"omega_n_rad_s": 5.0, "zeta": 10.0, "time_constant_s": 10.0, "time_to_double_s": 10.0}
UNSMOOTH_SHARE_OF_LIMIT = 0.5
RIGID_BODY_PREFIXES = ("velocities/", "aero/", "attitude/", "position/")


@dataclass(frozen=True)
class ColumnCheck:
    """The reference's modes with its rigid-body columns differentiated again, against JSBSim's."""

    steps: dict[str, float]  # state -> the step it was differentiated over [its unit]
    # state -> state rate -> {"jsbsim": ..., "redifferentiated": ...} [rate's unit per state's unit],
    # the entries that differ from JSBSim's by more than 0.1 %
    moved: dict[str, dict[str, dict[str, float]]]
    # mode -> quantity -> (JSBSim's, with the re-differentiated columns)
    values: dict[str, dict[str, tuple[float, float]]]
    differences_percent: dict[str, float]  # "mode quantity" -> (re-differentiated - JSBSim's) / JSBSim's [%]
    unreliable: tuple[str, ...]  # "mode quantity" beyond UNSMOOTH_SHARE_OF_LIMIT of its limit
    missing: tuple[str, ...] = ()  # modes the re-differentiated model does not name

    def reliable(self, mode: str) -> bool:
        return _reliable(mode, self.unreliable, self.missing)

    def value(self, mode: str, quantity: str) -> float | None:
        """The quantity of the model with the re-differentiated columns (None where not compared)."""
        pair = self.values.get(mode, {}).get(quantity)
        return pair[1] if pair is not None else None

    def to_dict(self) -> dict:
        return {"steps": dict(self.steps), "moved": self.moved,
                "values": {m: {q: list(v) for q, v in qs.items()} for m, qs in self.values.items()},
                "differences_percent": dict(self.differences_percent), "unreliable": list(self.unreliable),
                "missing": list(self.missing), "share_of_limit": UNSMOOTH_SHARE_OF_LIMIT}


# an entry of A the re-differentiation moves by more than this share is listed as moved
MOVED_SHARE = 1e-3


def check_columns(model: LinearModel, modes: ModeSet) -> ColumnCheck | None:
    """``model`` (whose modes are ``modes``) with its rigid-body columns replaced, in the rigid-body rates,
    by the ones the runner differentiated again (``condition['redifferentiated_columns']``), and the modes
    that move by more than UNSMOOTH_SHARE_OF_LIMIT of their limit. None where the model carries no
    such columns."""
    record = model.condition.get("redifferentiated_columns")
    if not record:
        return None
    a = model.A.copy()
    moved = {}
    for state, column in record["columns"].items():
        if state not in model.state_names:
            continue
        k = model.state_index(state)
        rows = {model.state_index(row): value for row, value in column.items()
                if row in model.state_names and row.startswith(RIGID_BODY_PREFIXES)}
        # an entry is compared with its own size, or with the column's largest where it is nearly zero
        floor = MOVED_SHARE * max((abs(model.A[i, k]) for i in rows), default=0.0)
        for i, value in rows.items():
            if abs(value - model.A[i, k]) > max(MOVED_SHARE * abs(model.A[i, k]), floor):
                moved.setdefault(state, {})[model.state_names[i]] = {"jsbsim": float(model.A[i, k]),
                                                                     "redifferentiated": float(value)}
            a[i, k] = value
    again = classify_modes(LinearModel(a, model.B, model.C, model.D, model.state_names, model.input_names,
                                       model.output_names, model.condition))
    values, differences, unreliable, missing = {}, {}, [], []
    for mode in modes.modes:
        name = str(mode.name)
        if name.startswith("other"):
            continue
        other = _named(again, name)
        if other is None:
            missing.append(name)
            continue
        for quantity, limit in LIMIT_PERCENT.items():
            pair = (getattr(mode, quantity), getattr(other, quantity))
            if any(v is None or not math.isfinite(v) for v in pair) or pair[0] == 0:
                continue
            values.setdefault(name, {})[quantity] = pair
            difference = 100.0 * (pair[1] - pair[0]) / abs(pair[0])
            differences[f"{name} {quantity}"] = difference
            if abs(difference) > UNSMOOTH_SHARE_OF_LIMIT * limit:
                unreliable.append(f"{name} {quantity}")
    return ColumnCheck(dict(record["steps"]), moved, values, differences, tuple(unreliable), tuple(missing))


def describe_column(check: ColumnCheck) -> str:
    """A note naming the modes the re-differentiated columns move beyond half their limit ('' where none)."""
    if not check.unreliable and not check.missing:
        return ""
    listed = []
    for key in check.unreliable:
        mode, quantity = key.rsplit(" ", 1)
        before, after = check.values[mode][quantity]
        listed.append(f"{key} {before:.4g} -> {after:.4g} ({check.differences_percent[key]:+.1f} %)")
    listed += [f"{name} (absent)" for name in check.missing]
    moved = ", ".join(f"d({row})/d({state}) {v['jsbsim']:.4g} -> {v['redifferentiated']:.4g}"
                      for state, rows in check.moved.items() for row, v in rows.items())
    return (f"JSBSim's linearization does not determine {'; '.join(listed)}: with its rigid-body columns "
            f"differentiated again (central differences, each side settled until the rates stop changing; "
            f"{moved or 'no entry moved by 0.1 %'}) the mode moves beyond half the comparison's limit "
            f"(docs/identification.md): reference not reliable")


@dataclass(frozen=True)
class SmoothnessCheck:
    """The reference's modes at the trim and at trims a small step away, and the quantities that are
    not smooth in the trim."""

    step: str  # what was stepped, e.g. "velocities/vt-fps"
    fractions: tuple[float, ...]  # the steps, as shares of it (0: the trim itself)
    values: dict[str, dict[str, list[float]]]  # mode -> quantity -> value at each step
    # "mode quantity" -> the largest departure of a value from the straight line fitted through all
    # of them [% of the trim's value]
    kinks_percent: dict[str, float]
    unsmooth: tuple[str, ...]  # "mode quantity" beyond UNSMOOTH_SHARE_OF_LIMIT of its limit
    missing: tuple[str, ...] = field(default=())  # the trim's modes a stepped linearization does not name
    # "mode quantity" -> the slope of that line: the quantity's change per unit share of the stepped quantity
    slopes: dict[str, float] = field(default_factory=dict)

    def reliable(self, mode: str) -> bool:
        """Whether the reference's ``mode`` is smooth in the trim: every quantity within the share of
        its limit, and the mode named at every step."""
        return _reliable(mode, self.unsmooth, self.missing)

    def shift(self, mode: str, quantity: str, fraction: float | None) -> float | None:
        """What the quantity moves by where the stepped quantity is ``fraction`` (a share) off the trim's,
        along the line through the stepped trims (None where not checked)."""
        slope = self.slopes.get(f"{mode} {quantity}")
        return slope * fraction if slope is not None and fraction is not None else None

    def to_dict(self) -> dict:
        return {"step": self.step, "fractions": list(self.fractions), "values": self.values,
                "kinks_percent": dict(self.kinks_percent), "unsmooth": list(self.unsmooth),
                "missing": list(self.missing), "share_of_limit": UNSMOOTH_SHARE_OF_LIMIT, "slopes": dict(self.slopes)}


def check_smoothness(at_trim: ModeSet, stepped: dict[float, ModeSet], step: str) -> SmoothnessCheck:
    """Each named mode quantity of ``at_trim`` against the straight line fitted (least squares) through
    its values at the trim and at each stepped trim (share of the stepped quantity -> its modes): the
    largest departure, as a share of the trim's value, beyond UNSMOOTH_SHARE_OF_LIMIT of the quantity's
    relative limit flags it; a mode a stepped linearization does not name is ``missing``."""
    fractions = (0.0, *stepped)
    values, kinks, unsmooth, missing, slopes = {}, {}, [], [], {}
    for mode in at_trim.modes:
        name = str(mode.name)
        if name.startswith("other"):
            continue
        found = [mode, *(_named(s, name) for s in stepped.values())]
        if any(m is None for m in found):
            missing.append(name)
            continue
        for quantity, limit in LIMIT_PERCENT.items():
            series = [getattr(m, quantity) for m in found]
            if any(v is None or not math.isfinite(v) for v in series) or series[0] == 0:
                continue
            values.setdefault(name, {})[quantity] = series
            coefficients = np.polyfit(fractions, series, 1)
            line = np.polyval(coefficients, fractions)
            kink = 100.0 * float(np.max(np.abs(np.asarray(series) - line))) / abs(series[0])
            kinks[f"{name} {quantity}"] = kink
            slopes[f"{name} {quantity}"] = float(coefficients[0])
            if kink > UNSMOOTH_SHARE_OF_LIMIT * limit:
                unsmooth.append(f"{name} {quantity}")
    return SmoothnessCheck(step, fractions, values, kinks, tuple(unsmooth), tuple(missing), slopes)


def describe_unsmooth(check: SmoothnessCheck) -> str:
    """A note naming the modes whose linearization is not smooth in the trim point ('' where none)."""
    if not check.unsmooth and not check.missing:
        return ""
    listed = [f"{key} (off the line through the stepped trims by {check.kinks_percent[key]:.2g} %)"
              for key in check.unsmooth] + [f"{name} (absent at a stepped trim)" for name in check.missing]
    steps = ", ".join(f"{100 * f:+g} %" for f in check.fractions[1:])
    return (f"the linearization is not smooth in the trim point: linearized again with {check.step} stepped "
            f"{steps}, {'; '.join(listed)}; a smooth model moves along a line over such steps, so these "
            f"references do not resolve the mode to the comparison's limit (JSBSim re-settles the engine after "
            f"each state step of its Jacobian: docs/identification.md): reference not reliable")


def _reliable(mode: str, flagged: tuple[str, ...], missing: tuple[str, ...]) -> bool:
    """A mode is reliable where it is named throughout and none of its "mode quantity" keys is flagged."""
    return mode not in missing and not any(key.startswith(f"{mode} ") for key in flagged)


def _named(modes: ModeSet, name: str):
    return next(iter(modes.all_by_name(name)), None)
