"""Steady rolls in JSBSim: the pseudo-steady-state roll-coupling model's right-hand side.

The model (constant airspeed, gravity and thrust neglected, the thesis's and the PSS studies'
assumptions): states x = (alpha [rad], beta [rad], p, q, r [rad/s]), controls
u = (delta_a, delta_e, delta_r) surface deflections [rad]. JSBSim evaluates the aerodynamic
forces and moments at a frozen state (``run_ic`` at the state; the actuators initialise at their
commands, so no actuator lag), and this module forms

    alpha' = q - tan(beta) (p cos(alpha) + r sin(alpha)) + (-X sin(alpha) + Z cos(alpha)) / (m V cos(beta))
    beta'  = p sin(alpha) - r cos(alpha) + (-X cos(alpha) sin(beta) + Y cos(beta) - Z sin(alpha) sin(beta)) / (m V)
    J w'   = M - w x (J w)                                        (body axes, Ixz included)

with X, Y, Z the aerodynamic body-axis forces and M the aerodynamic moments. The numerics (steady
rolls, eigenvalues, critical roll rates, continuation) live in ``sortie.analysis.roll_coupling`` and
``sortie.analysis.continuation``; this module only supplies f(x, u) and a reference condition.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from sortie.aircraft import load_aircraft_table
from sortie.errors import AnalysisError, ModelError
from sortie.io import jsonable
from sortie.runner.flight.fdm import create_fdm, resolve_aircraft
from sortie.runner.scenario.model import CHANNEL_TARGETS, TRIM_COMMANDS, Scenario
from sortie.units import FT, G0

if TYPE_CHECKING:  # the numerics (and matplotlib with them) are imported where they are used
    from sortie.analysis.continuation import Branch
    from sortie.analysis.roll_coupling import RollJump, SteadyRollSweep

STATE_NAMES = ("alpha_rad", "beta_rad", "p_rad_s", "q_rad_s", "r_rad_s")
CONTROL_NAMES = ("aileron_rad", "elevator_rad", "rudder_rad")
_COMMANDS = {surface: CHANNEL_TARGETS[surface] for surface in ("aileron", "elevator", "rudder")}  # the order of u
_MAX_SETTLE = 400


class SteadyRollModel:
    """f(x, u) of the pseudo-steady-state roll-coupling equations, evaluated by JSBSim.

    Parameters
    ----------
    aircraft
        A sortie aircraft (its command-to-deflection maps are needed): "pss" or "f18".
    altitude_ft
        Altitude [ft] (sets the density).
    vt_fps
        True airspeed [ft/s], held constant.
    """

    def __init__(self, aircraft: str, altitude_ft: float, vt_fps: float):
        model = resolve_aircraft(aircraft)
        if model.origin != "sortie":
            raise ModelError(f"{aircraft}: steady rolls need a sortie aircraft (its surface maps); "
                             f"known: pss, f18")
        table = load_aircraft_table(model.name)
        self.aircraft = model.name
        self.altitude_ft = float(altitude_ft)
        self.vt_fps = float(vt_fps)
        self._maps = {surface: table.deflection_map(surface) for surface in _COMMANDS}
        self._positions = {surface: table.data["controls"][surface]["position"] for surface in _COMMANDS}
        self._limits = {surface: tuple(math.radians(v) for v in sorted(table.data["controls"][surface]["limits_deg"]))
                        for surface in _COMMANDS}
        self.fdm = create_fdm(model)
        fdm = self.fdm
        fdm["ic/h-sl-ft"] = self.altitude_ft
        fdm["ic/vt-fps"] = self.vt_fps
        for prop in TRIM_COMMANDS.values():
            fdm[prop] = 0.0
        fdm.run_ic()
        self.mass_slug = fdm["inertia/mass-slugs"]
        ixx, iyy, izz = (fdm[f"inertia/i{a}{a}-slugs_ft2"] for a in "xyz")
        ixz = fdm["inertia/ixz-slugs_ft2"]
        self.inertia = np.array([[ixx, 0.0, -ixz], [0.0, iyy, 0.0], [-ixz, 0.0, izz]])
        self._inertia_inv = np.linalg.inv(self.inertia)
        self.mach = fdm["velocities/mach"]
        self.qbar_psf = fdm["aero/qbar-psf"]
        self.evaluations = 0

    @property
    def control_limits_rad(self) -> dict[str, tuple[float, float]]:
        return dict(self._limits)

    def _position_rad(self, surface: str) -> float:
        prop = self._positions[surface]
        value = self.fdm[prop]
        return math.radians(value) if prop.endswith("-deg") else value

    def derivatives(self, x, u) -> np.ndarray:
        """(alpha', beta', p', q', r') [rad/s, rad/s²] at state ``x`` and surface deflections ``u`` [rad].

        Raises
        ------
        AnalysisError
            A deflection is outside the surface's limits (the model would clip it silently).
        """
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u))):
            raise AnalysisError(f"{self.aircraft}: non-finite state {list(x)} or controls {list(u)}")
        alpha, beta, p, q, r = (float(v) for v in x)
        if abs(alpha) > 1.4 or abs(beta) > 1.4:  # JSBSim's IC is not usable near +-90 deg
            raise AnalysisError(f"{self.aircraft}: alpha {alpha:.3f} rad or beta {beta:.3f} rad out of range")
        fdm = self.fdm
        for (surface, prop), value in zip(_COMMANDS.items(), u):
            low, high = self._limits[surface]
            if not low - 1e-9 <= value <= high + 1e-9:
                raise AnalysisError(f"{self.aircraft}: {surface} {math.degrees(value):.2f} deg outside its limits "
                                    f"{math.degrees(low):.1f}..{math.degrees(high):.1f} deg")
            fdm[prop] = self._maps[surface].to_command(math.degrees(value))
        fdm["ic/vt-fps"] = self.vt_fps
        fdm["ic/alpha-rad"] = alpha
        fdm["ic/beta-rad"] = beta
        fdm["ic/p-rad_sec"] = p
        fdm["ic/q-rad_sec"] = q
        fdm["ic/r-rad_sec"] = r
        for _ in range(_MAX_SETTLE):  # rate-limited actuators move one step per run: settle them
            fdm.run_ic()
            if all(abs(self._position_rad(surface) - value) < 1e-12 for surface, value in zip(_COMMANDS, u)):
                break
        else:
            raise AnalysisError(f"{self.aircraft}: surfaces did not reach {list(u)} rad")
        self.evaluations += 1
        X, Y, Z = (fdm[f"forces/fb{a}-aero-lbs"] for a in "xyz")
        moments = np.array([fdm[f"moments/{a}-aero-lbsft"] for a in "lmn"])
        m, V = self.mass_slug, self.vt_fps
        sa, ca, sb, cb = math.sin(alpha), math.cos(alpha), math.sin(beta), math.cos(beta)
        alpha_dot = q - math.tan(beta) * (p * ca + r * sa) + (-X * sa + Z * ca) / (m * V * cb)
        beta_dot = p * sa - r * ca + (-X * ca * sb + Y * cb - Z * sa * sb) / (m * V)
        w = np.array([p, q, r])
        w_dot = self._inertia_inv @ (moments - np.cross(w, self.inertia @ w))
        return np.array([alpha_dot, beta_dot, *w_dot])


@dataclass(frozen=True)
class ReferenceCondition:
    """The p = 0 equilibrium of the gravity-free model that stands for 1-g flight.

    The elevator is the one that holds ``alpha_rad`` with q = g/V (lift = weight, the steady pull
    of gravity-free flight equivalent to 1 g): that elevator is then held through the rolls.
    """

    aircraft: str
    altitude_ft: float
    vt_fps: float
    mach: float
    alpha_rad: float
    q_rad_s: float
    elevator_rad: float

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def reference_at_alpha(aircraft: str, altitude_ft: float, alpha_deg: float) -> tuple[SteadyRollModel, ReferenceCondition]:
    """The airspeed and elevator at which the aircraft flies at ``alpha_deg`` with lift = weight.

    Raises
    ------
    AnalysisError
        No such airspeed (the lift curve does not reach the weight at this alpha).
    """
    from sortie.analysis.continuation import correct_equilibrium

    alpha = math.radians(alpha_deg)
    model = SteadyRollModel(aircraft, altitude_ft, 500.0)

    def residual(z, _):
        model.vt_fps = 1000.0 * z[0]
        d = model.derivatives([alpha, 0, 0, G0 / FT / model.vt_fps, 0], [0, z[1], 0])
        return np.array([d[0], d[3]])

    try:
        v_k, de = correct_equilibrium(residual, np.array([0.5, 0.0]), 0.0, tol=1e-11)
    except AnalysisError as exc:
        raise AnalysisError(f"{aircraft}: no 1-g condition at alpha {alpha_deg} deg, {altitude_ft} ft: {exc}") from None
    model = SteadyRollModel(aircraft, altitude_ft, 1000.0 * v_k)
    return model, ReferenceCondition(model.aircraft, altitude_ft, model.vt_fps, model.mach, alpha,
                                     G0 / FT / model.vt_fps, float(de))


def reference_at_speed(aircraft: str, altitude_ft: float, vt_fps: float) -> tuple[SteadyRollModel, ReferenceCondition]:
    """The alpha and elevator with lift = weight at a given airspeed [ft/s]."""
    model = SteadyRollModel(aircraft, altitude_ft, vt_fps)
    q = G0 / FT / vt_fps
    from sortie.analysis.continuation import correct_equilibrium

    def residual(z, _):
        d = model.derivatives([z[0], 0, 0, q, 0], [0, z[1], 0])
        return np.array([d[0], d[3]])

    alpha, de = correct_equilibrium(residual, np.array([0.05, 0.0]), 0.0, tol=1e-11)
    return model, ReferenceCondition(model.aircraft, altitude_ft, vt_fps, model.mach, float(alpha), q, float(de))


def reference_from_scenario(scenario: Scenario) -> tuple[SteadyRollModel, ReferenceCondition]:
    """The reference condition at the scenario's altitude and airspeed (Mach or true airspeed)."""
    ic = scenario.initial
    probe = SteadyRollModel(scenario.aircraft, ic.altitude_ft, 500.0)
    if ic.mach is not None:
        vt = ic.mach * probe.fdm["atmosphere/a-fps"]
    else:
        vt = ic.vt_fps
    return reference_at_speed(scenario.aircraft, ic.altitude_ft, vt)


# --- studies: the JSBSim model + the numerics of analysis.roll_coupling ---------------------------

DEFAULT_ALTITUDE_FT = {"pss": 25000.0, "f18": 10000.0}
DEFAULT_ALPHAS_DEG = {"pss": (2.0, 4.0, 6.0, 8.0, 10.0), "f18": (0.0, 5.0, 10.0, 15.0, 20.0, 25.0)}
P_MAX_RAD_S = 7.0  # the thesis scans 0..7 rad/s


@dataclass(frozen=True)
class SteadyRollStudy:
    """Critical roll rate per angle of attack, body vs velocity axis (the thesis's Table 4.2 layout)."""

    aircraft: str
    references: tuple[ReferenceCondition, ...]
    sweeps: tuple[Mapping[str, SteadyRollSweep], ...]  # per reference: the sweep of each axis
    axes: tuple[str, ...]

    def _rows(self) -> list[dict]:
        rows = []
        for ref, by_axis in zip(self.references, self.sweeps):
            row = {"alpha_deg": math.degrees(ref.alpha_rad), "mach": ref.mach, "vt_fps": ref.vt_fps,
                   "altitude_ft": ref.altitude_ft, "elevator_deg": math.degrees(ref.elevator_rad)}
            for axis in self.axes:
                sweep = by_axis[axis]
                row[f"critical_p_{axis}_rad_s"] = sweep.critical_p_rad_s
                row[f"{axis}_note"] = sweep.stopped
            rows.append(row)
        return rows

    def to_pandas(self) -> pd.DataFrame:
        """One row per reference condition: its alpha, Mach, airspeed, altitude, elevator and, per
        axis, the critical roll rate (NaN: stable throughout) and why the sweep stopped early."""
        return pd.DataFrame(self._rows())

    def to_dict(self) -> dict:
        return jsonable({"aircraft": self.aircraft, "axes": self.axes, "table": self._rows(),
                         "references": self.references, "sweeps": self.sweeps})


def steady_roll_study(aircraft: str, alphas_deg=None, altitude_ft: float | None = None,
                      axes: tuple[str, ...] = ("body", "velocity"), p_max: float = P_MAX_RAD_S,
                      references: list[tuple[SteadyRollModel, ReferenceCondition]] | None = None) -> SteadyRollStudy:
    """Steady rolls 0..``p_max`` [rad/s] for each angle of attack (1-g airspeed at ``altitude_ft``).

    ``references`` (model, condition) pairs replace the alpha series (e.g. one from a scenario).
    """
    from sortie.analysis.roll_coupling import sweep_steady_rolls

    if references is None:
        alt = altitude_ft if altitude_ft is not None else DEFAULT_ALTITUDE_FT.get(aircraft, 25000.0)
        alphas = alphas_deg if alphas_deg is not None else DEFAULT_ALPHAS_DEG.get(aircraft, (2.0, 4.0, 6.0, 8.0, 10.0))
        references = [reference_at_alpha(aircraft, alt, a) for a in alphas]
    sweeps = [{axis: sweep_steady_rolls(model.derivatives, axis, p_max, ref.elevator_rad, ref.alpha_rad, ref.q_rad_s)
               for axis in axes} for model, ref in references]
    return SteadyRollStudy(aircraft=references[0][1].aircraft, references=tuple(r for _, r in references),
                           sweeps=tuple(MappingProxyType(by_axis) for by_axis in sweeps), axes=tuple(axes))


@dataclass(frozen=True)
class RollContinuationStudy:
    """Steady free-roll branches of roll rate against aileron, with folds, Hopf points and jumps."""

    reference: ReferenceCondition
    branches: tuple[Branch, ...]
    jumps: tuple[RollJump, ...]

    def to_dict(self) -> dict:
        return jsonable({"reference": self.reference, "branches": self.branches, "jumps": self.jumps})

    def predicted_roll_rate(self, aileron_rad: float) -> list[float]:
        """Stable steady roll rates [rad/s] at this aileron [rad], from every branch."""
        rates = []
        for b in self.branches:
            for k in range(len(b.params) - 1):
                lo, hi = b.params[k], b.params[k + 1]
                if (lo - aileron_rad) * (hi - aileron_rad) <= 0 and b.stable[k] and b.stable[k + 1] and hi != lo:
                    w = (aileron_rad - lo) / (hi - lo)
                    rates.append(float(b.states[k, 2] + w * (b.states[k + 1, 2] - b.states[k, 2])))
        return sorted(rates)


def roll_continuation_study(aircraft: str = "pss", altitude_ft: float = 25000.0, mach: float = 0.6,
                            aileron_max_deg: float = 6.0) -> RollContinuationStudy:
    """Steady roll rate against aileron (stick right) at ``mach``, ``altitude_ft``, elevator at 1-g trim."""
    from sortie.analysis.roll_coupling import continue_roll_rate, find_jumps

    probe = SteadyRollModel(aircraft, altitude_ft, 500.0)
    model, ref = reference_at_speed(aircraft, altitude_ft, mach * probe.fdm["atmosphere/a-fps"])
    branches = continue_roll_rate(model.derivatives, ref.elevator_rad, ref.alpha_rad, ref.q_rad_s,
                                  math.radians(aileron_max_deg))
    return RollContinuationStudy(reference=ref, branches=tuple(branches), jumps=find_jumps(branches))
