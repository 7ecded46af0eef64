"""Flying-qualities levels (MIL-F-8785C / MIL-STD-1797A) of identified modes, with margins.

Each criterion reports the value, its standard error, the level it meets, and the margin to the
nearest level boundary in standard errors; a boundary within two standard errors makes the
level indeterminate. Tables: shared/reference/modes-and-flying-qualities.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from types import SimpleNamespace

import numpy as np
import pandas as pd

from sortie.analysis.identification import ModeEstimate
from sortie.analysis.mode_names import ModeName
from sortie.errors import AnalysisError
from sortie.trace import TIME_COLUMN, signal_values
from sortie.units import FT, G0

CLASSES = ("I", "II-C", "II-L", "III", "IV")
CATEGORIES = ("A", "B", "C")
INDETERMINATE_WITHIN_STD = 2.0

# Level -> (low, high) per category; ``None`` is open.
_SHORT_PERIOD_ZETA = {
    "A": ((0.35, 1.30), (0.25, 2.00), (0.15, None)),
    "B": ((0.30, 2.00), (0.20, 2.00), (0.15, None)),
    "C": ((0.35, 1.30), (0.25, 2.00), (0.15, None)),
}
_CAP = {  # [g^-1 s^-2]; Level 3 is anything outside Level 2
    "A": ((0.28, 3.6), (0.16, 10.0)),
    "B": ((0.085, 3.6), (0.038, 10.0)),
    "C": ((0.16, 3.6), (0.096, 10.0)),
}
_CAP_MIN_OMEGA = {"A": (1.0, 0.6)}  # category A also needs omega_sp >= these [rad/s]
_PHUGOID_ZETA_MIN = (0.04, 0.0)  # Levels 1, 2; Level 3: time to double >= 55 s
_PHUGOID_L3_DOUBLE_S = 55.0
_EQUIVALENT_DELAY_MAX_S = (0.10, 0.20, 0.25)  # MIL-STD-1797A: tau_theta and tau_p for Levels 1, 2, 3


def _dutch_roll_minimums(category: str, aircraft_class: str) -> tuple[tuple[float, float, float], ...]:
    """(zeta, zeta*omega_n [rad/s], omega_n [rad/s]) minimums for Levels 1, 2, 3."""
    if category == "A":
        level1 = (0.19, 0.35, 1.0) if aircraft_class in ("I", "IV") else (0.19, 0.35, 0.4)
    elif category == "B":
        level1 = (0.08, 0.15, 0.4)
    else:
        level1 = (0.08, 0.15, 1.0) if aircraft_class in ("I", "II-C", "IV") else (0.08, 0.10, 0.4)
    return level1, (0.02, 0.05, 0.4), (0.0, -math.inf, 0.4)


def _roll_time_constant_max(category: str, aircraft_class: str) -> tuple[float, float, float]:
    fast = (category == "A" and aircraft_class in ("I", "IV")) or (category == "C" and aircraft_class in ("I", "II-C", "IV"))
    return (1.0, 1.4, 10.0) if fast else (1.4, 3.0, 10.0)


def _spiral_double_min(category: str, aircraft_class: str) -> tuple[float, float, float]:
    return (12.0, 8.0, 4.0) if category == "A" and aircraft_class in ("I", "IV") else (20.0, 8.0, 4.0)


@dataclass(frozen=True)
class CriterionResult:
    """One criterion: value, standard error, level met (4 = worse than Level 3), margin."""

    criterion: str
    value: float
    std: float | None
    level: int
    boundaries: tuple[float, ...]
    margin_std: float | None  # distance to the nearest boundary [standard errors]
    determinate: bool
    note: str = ""


@dataclass(frozen=True)
class FlyingQualities:
    aircraft_class: str
    category: str
    criteria: tuple[CriterionResult, ...]

    def to_dict(self) -> dict:
        return asdict(self)

    def to_pandas(self) -> pd.DataFrame:
        return pd.DataFrame([asdict(c) for c in self.criteria]).set_index("criterion")

    def criterion(self, name: str) -> CriterionResult:
        for result in self.criteria:
            if result.criterion == name:
                return result
        raise KeyError(f"no criterion {name!r}")


def grade_flying_qualities(
    estimates: list[ModeEstimate],
    aircraft_class: str = "IV",
    category: str = "A",
    n_alpha_g_per_rad: tuple[float, float] | None = None,
) -> FlyingQualities:
    """Level of each criterion the identified (excited, unflagged) modes allow.

    Parameters
    ----------
    estimates
        Identified modes (one per axis).
    aircraft_class
        "I", "II-C", "II-L", "III" or "IV".
    category
        Flight-phase category "A", "B" or "C".
    n_alpha_g_per_rad
        Normal-load-factor slope n/alpha [g/rad] and its standard error, for CAP.
    """
    if aircraft_class not in CLASSES:
        raise AnalysisError(f"aircraft class {aircraft_class!r}; expected one of {', '.join(CLASSES)}")
    if category not in CATEGORIES:
        raise AnalysisError(f"flight-phase category {category!r}; expected one of {', '.join(CATEGORIES)}")
    modes = {m.name: m for e in estimates for m in e.modes if m.excited and not m.flags}
    results = []
    if (sp := modes.get(ModeName.SHORT_PERIOD)) is not None:
        results.append(_banded("short-period damping", sp.zeta, sp.zeta_std, _SHORT_PERIOD_ZETA[category]))
        if n_alpha_g_per_rad is not None:
            results.append(_cap(sp, n_alpha_g_per_rad, category))
    if (ph := modes.get(ModeName.PHUGOID)) is not None:
        results.append(_minimum("phugoid damping", ph.zeta, ph.zeta_std, _PHUGOID_ZETA_MIN + (-math.inf,),
                                note="Level 3: time to double >= 55 s" if ph.zeta < 0 else ""))
    if (dr := modes.get(ModeName.DUTCH_ROLL)) is not None:
        minimums = _dutch_roll_minimums(category, aircraft_class)
        zeta_wn = dr.zeta * dr.omega_n_rad_s
        zeta_wn_std = _product_std(dr.zeta, dr.zeta_std, dr.omega_n_rad_s, dr.omega_n_std_rad_s)
        results.append(_minimum("Dutch roll damping", dr.zeta, dr.zeta_std, tuple(m[0] for m in minimums)))
        results.append(_minimum("Dutch roll zeta*omega_n [rad/s]", zeta_wn, zeta_wn_std, tuple(m[1] for m in minimums)))
        results.append(_minimum("Dutch roll omega_n [rad/s]", dr.omega_n_rad_s, dr.omega_n_std_rad_s, tuple(m[2] for m in minimums)))
    if (roll := modes.get(ModeName.ROLL)) is not None and roll.time_constant_s is not None:
        results.append(_maximum("roll time constant [s]", roll.time_constant_s, roll.time_constant_std_s,
                                _roll_time_constant_max(category, aircraft_class)))
    if (spiral := modes.get(ModeName.SPIRAL)) is not None:
        if spiral.time_to_double_s is not None:
            results.append(_minimum("spiral time to double [s]", spiral.time_to_double_s, spiral.time_to_double_std_s,
                                    _spiral_double_min(category, aircraft_class)))
        else:
            results.append(CriterionResult("spiral time to double [s]", math.inf, None, 1, (), None, True,
                                           note=f"stable spiral (time constant {spiral.time_constant_s:.0f} s)"))
    return FlyingQualities(aircraft_class, category, tuple(results))


def grade_equivalent_systems(fits: Sequence, speed_m_s: float, aircraft_class: str = "IV",
                             category: str = "A") -> FlyingQualities:
    """MIL-STD-1797A levels of low-order equivalent systems (:mod:`sortie.analysis.loes`).

    Short period: zeta_sp, CAP = omega_sp^2 / (n/alpha) with n/alpha = V / (g T_theta2), and the
    equivalent time delay tau_theta. Roll: T_R and tau_p. Dutch roll: its damping and frequency
    minimums. No standard errors: the fits report their mismatch cost instead (in each note).
    """
    if aircraft_class not in CLASSES:
        raise AnalysisError(f"aircraft class {aircraft_class!r}; expected one of {', '.join(CLASSES)}")
    if category not in CATEGORIES:
        raise AnalysisError(f"flight-phase category {category!r}; expected one of {', '.join(CATEGORIES)}")
    results = []
    for fit in fits:
        cost = ", ".join(f"{k} {v:.1f}" for k, v in fit.mismatch_cost.items())
        note = f"LOES mismatch cost {cost}"
        p = fit.parameters
        if fit.name == ModeName.SHORT_PERIOD:
            omega, zeta = p["omega_sp_rad_s"], p["zeta_sp"]
            results.append(replace(_banded("LOES short-period damping", zeta, None, _SHORT_PERIOD_ZETA[category]), note=note))
            n_alpha = speed_m_s * p["inv_T_theta2"] / G0
            cap = _cap(SimpleNamespace(omega_n_rad_s=omega, omega_n_std_rad_s=None), (n_alpha, 0.0), category)
            results.append(CriterionResult("LOES CAP [1/(g s^2)]", cap.value, None, cap.level, cap.boundaries, None, True,
                                           note=f"{cap.note + '; ' if cap.note else ''}n/alpha {n_alpha:.3g} g/rad; {note}"))
            results.append(replace(_maximum("LOES pitch time delay tau_theta [s]", p["tau_theta_s"], None,
                                    _EQUIVALENT_DELAY_MAX_S), note=note))
        elif fit.name == ModeName.ROLL:
            results.append(replace(_maximum("LOES roll time constant [s]", 1.0 / p["inv_T_R"], None,
                                    _roll_time_constant_max(category, aircraft_class)), note=note))
            results.append(replace(_maximum("LOES roll time delay tau_p [s]", p["tau_p_s"], None,
                                    _EQUIVALENT_DELAY_MAX_S), note=note))
        elif fit.name == ModeName.DUTCH_ROLL:
            minimums = _dutch_roll_minimums(category, aircraft_class)
            zeta, omega = p["zeta_d"], p["omega_d_rad_s"]
            results.append(_minimum("LOES Dutch roll damping", zeta, None, tuple(m[0] for m in minimums), note))
            results.append(_minimum("LOES Dutch roll omega_n [rad/s]", omega, None, tuple(m[2] for m in minimums), note))
    return FlyingQualities(aircraft_class, category, tuple(results))


def estimate_n_alpha(trace: pd.DataFrame, window_s: float = 10.0) -> tuple[float, float]:
    """Normal-load-factor slope n/alpha [g/rad] and its standard error from a manoeuvre.

    Uses ``accelerations/Nz`` when logged; otherwise the load factor change along the flight
    path, dn = V/g (q - d(alpha)/dt). Regressed on alpha, the elevator and the relative speed
    change together over ``window_s`` after the input starts.
    """
    time_s = trace[TIME_COLUMN].to_numpy(dtype=float)
    alpha = signal_values(trace, "alpha", "rad")
    elevator = signal_values(trace, "elevator", "rad")
    start = int(np.argmax(np.abs(elevator - elevator[0]) > 1e-5))
    stop = start + int(window_s / np.median(np.diff(time_s)))
    speed_ft_s = signal_values(trace, "airspeed", "fps")
    if "accelerations/Nz" in trace.columns:
        dn = trace["accelerations/Nz"].to_numpy(dtype=float)
    else:
        q = signal_values(trace, "q", "rad_sec")
        dn = speed_ft_s * FT / G0 * (q - np.gradient(alpha, time_s))
    # the surface and the speed change lift too: regress on alpha, surface and speed together
    x = np.column_stack([alpha[start:stop] - alpha[0], elevator[start:stop] - elevator[0],
                         speed_ft_s[start:stop] / speed_ft_s[0] - 1.0, np.ones(stop - start)])
    y = dn[start:stop] - dn[0]
    if np.ptp(x[:, 0]) <= 0:
        raise AnalysisError("alpha does not change after the input: n/alpha cannot be estimated")
    coefficients, *_ = np.linalg.lstsq(x, y, rcond=None)
    residual = y - x @ coefficients
    covariance = np.linalg.pinv(x.T @ x) * np.sum(residual**2) / max(1, len(y) - x.shape[1])
    return float(coefficients[0]), float(math.sqrt(covariance[0, 0]))


def _cap(sp, n_alpha, category):
    n_alpha_value, n_alpha_std = n_alpha
    cap = sp.omega_n_rad_s**2 / n_alpha_value
    std = cap * math.hypot(2 * (sp.omega_n_std_rad_s or 0.0) / sp.omega_n_rad_s, n_alpha_std / n_alpha_value)
    result = _banded("CAP [1/(g s^2)]", cap, std, _CAP[category] + ((None, None),))
    minimum = _CAP_MIN_OMEGA.get(category)
    if minimum and result.level <= 2 and sp.omega_n_rad_s < minimum[result.level - 1]:
        level = 2 if sp.omega_n_rad_s >= minimum[1] else 3
        result = CriterionResult(result.criterion, cap, std, max(level, result.level), result.boundaries,
                                 result.margin_std, result.determinate,
                                 note=f"omega_sp {sp.omega_n_rad_s:.2f} rad/s below the category-A minimum")
    return result


def _banded(name, value, std, bands):
    """Level = first band containing the value (bands for Levels 1, 2, 3; None = open end)."""
    level = next((i + 1 for i, (low, high) in enumerate(bands)
                  if (low is None or value >= low) and (high is None or value <= high)), len(bands) + 1)
    boundaries = tuple(sorted({b for band in bands for b in band if b is not None}))
    return _with_margin(name, value, std, min(level, 4), boundaries)


def _minimum(name, value, std, minimums, note=""):
    level = next((i + 1 for i, m in enumerate(minimums) if value >= m), 4)
    return _with_margin(name, value, std, level, tuple(m for m in minimums if math.isfinite(m)), note)


def _maximum(name, value, std, maximums):
    level = next((i + 1 for i, m in enumerate(maximums) if value <= m), 4)
    return _with_margin(name, value, std, level, tuple(maximums))


def _with_margin(name, value, std, level, boundaries, note=""):
    if not boundaries or not std:
        return CriterionResult(name, value, std, level, boundaries, None, True, note)
    margin = min(abs(value - b) for b in boundaries) / std
    return CriterionResult(name, value, std, level, boundaries, margin, margin >= INDETERMINATE_WITHIN_STD, note)


def _product_std(a, a_std, b, b_std):
    if a_std is None or b_std is None:
        return None
    return math.hypot(a_std * b, b_std * a)
