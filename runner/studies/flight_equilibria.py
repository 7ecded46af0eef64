"""Steady flight at a fixed throttle, continued against elevator: the rigid-body equations in JSBSim.

The model (flat Earth, density and gravity frozen at one altitude, the book's Table 1.6 form):
states x = (V [100 ft/s], alpha, beta [rad], p, q, r [rad/s], phi, theta [rad]), the elevator
deflection [rad] the parameter, throttle, aileron and rudder held. JSBSim evaluates the
aerodynamic and propulsive forces and moments at a frozen state (``run_ic`` at the state; the
actuators settle at their commands, so no actuator lag); this module forms

    u' = r v - q w - g sin(theta) + X/m        (u, v, w) = V (cos a cos b, sin b, sin a cos b)
    v' = p w - r u + g cos(theta) sin(phi) + Y/m
    w' = q u - p v + g cos(theta) cos(phi) + Z/m
    J w' = M - w x (J w)
    phi' = p + (q sin(phi) + r cos(phi)) tan(theta),  theta' = q cos(phi) - r sin(phi)

and V', alpha', beta' from (u', v', w'). The heading and position do not enter, so steady climbs,
descents and turns (spins) are all equilibria. The numerics are
``sortie.analysis.continuation.continue_equilibria``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import tomli_w

from sortie.aircraft import load_aircraft_table
from sortie.errors import AnalysisError, ModelError
from sortie.io import jsonable
from sortie.runner.flight.fdm import create_fdm, resolve_aircraft
from sortie.runner.flight.trim import start_engines, trim_aircraft
from sortie.runner.scenario.model import CHANNEL_TARGETS, TRIM_COMMANDS

if TYPE_CHECKING:
    from sortie.analysis.continuation import Branch

STATE_NAMES = ("vt_100fps", "alpha_rad", "beta_rad", "p_rad_s", "q_rad_s", "r_rad_s", "phi_rad", "theta_rad")
SPEED_UNIT_FPS = 100.0  # V is carried in 100 ft/s, so that all states are of order one in the arclength
_MAX_SETTLE = 400
_HELD = {channel: CHANNEL_TARGETS[channel] for channel in ("aileron", "rudder")}


class FlightEquilibriumModel:
    """f(x, elevator) of the rigid-body equations at a fixed throttle, evaluated by JSBSim.

    Parameters
    ----------
    aircraft
        A sortie aircraft (its elevator map and limits are needed).
    altitude_ft
        Altitude [ft]: the density, gravity and thrust lapse of every evaluation.
    throttle_norm
        Throttle command eta, held.
    alpha_range_deg
        Angles of attack outside which evaluations are refused (default: the model's alpha limits).
    """

    def __init__(self, aircraft: str, altitude_ft: float, throttle_norm: float,
                 alpha_range_deg: tuple[float, float] | None = None):
        model = resolve_aircraft(aircraft)
        if model.origin != "sortie":
            raise ModelError(f"{aircraft}: equilibrium continuation needs a sortie aircraft (its elevator map)")
        table = load_aircraft_table(model.name)
        self.aircraft = model.name
        self.altitude_ft = float(altitude_ft)
        self.throttle_norm = float(throttle_norm)
        control = table.data["controls"]["elevator"]
        self._map = table.deflection_map("elevator")
        self._position = control["position"]
        self.elevator_limits_rad = tuple(math.radians(v) for v in sorted(control["limits_deg"]))
        self.fdm = fdm = create_fdm(model)
        fdm["ic/h-sl-ft"] = self.altitude_ft
        fdm["ic/vt-fps"] = 300.0
        for prop in (*TRIM_COMMANDS.values(), *_HELD.values()):
            fdm[prop] = 0.0
        fdm[CHANNEL_TARGETS["throttle"]] = self.throttle_norm
        start_engines(fdm)
        fdm.run_ic()
        limits = table.data["aircraft"].get("alpha_limits_deg")
        ranges = [c.alpha_range_deg for c in table.coefficients if c.axis and c.alpha_range_deg]
        default = tuple(limits) if limits else (min(r[0] for r in ranges), max(r[1] for r in ranges))
        self.alpha_range_rad = tuple(math.radians(v) for v in (alpha_range_deg or default))
        self.mass_slug = fdm["inertia/mass-slugs"]
        self.gravity_fps2 = fdm["accelerations/gravity-ft_sec2"]
        ixx, iyy, izz = (fdm[f"inertia/i{a}{a}-slugs_ft2"] for a in "xyz")
        ixz = fdm["inertia/ixz-slugs_ft2"]
        self.inertia = np.array([[ixx, 0.0, -ixz], [0.0, iyy, 0.0], [-ixz, 0.0, izz]])
        self._inertia_inv = np.linalg.inv(self.inertia)
        self.evaluations = 0

    def _elevator_rad(self) -> float:
        value = self.fdm[self._position]
        return math.radians(value) if self._position.endswith("-deg") else value

    def derivatives(self, x, elevator_rad: float) -> np.ndarray:
        """x' at state ``x`` (see STATE_NAMES) and elevator deflection [rad].

        Raises
        ------
        AnalysisError
            The elevator is outside its limits, or the state outside the model's alpha range.
        """
        if not (np.all(np.isfinite(x)) and math.isfinite(elevator_rad)):
            raise AnalysisError(f"{self.aircraft}: non-finite state {list(x)} or elevator {elevator_rad}")
        v100, alpha, beta, p, q, r, phi, theta = (float(v) for v in x)
        low, high = self.elevator_limits_rad
        if not low - 1e-9 <= elevator_rad <= high + 1e-9:
            raise AnalysisError(f"{self.aircraft}: elevator {math.degrees(elevator_rad):.2f} deg outside its limits")
        a_low, a_high = self.alpha_range_rad
        if not (a_low <= alpha <= a_high and abs(beta) < 1.0 and v100 > 0.3 and abs(theta) < 1.5):
            raise AnalysisError(f"{self.aircraft}: state {list(x)} outside the model's range")
        fdm = self.fdm
        fdm[CHANNEL_TARGETS["elevator"]] = self._map.to_command(math.degrees(elevator_rad))
        V = v100 * SPEED_UNIT_FPS
        for prop, value in (("ic/vt-fps", V), ("ic/alpha-rad", alpha), ("ic/beta-rad", beta), ("ic/p-rad_sec", p),
                            ("ic/q-rad_sec", q), ("ic/r-rad_sec", r), ("ic/phi-rad", phi), ("ic/theta-rad", theta)):
            fdm[prop] = value
        for _ in range(_MAX_SETTLE):
            fdm.run_ic()
            if abs(self._elevator_rad() - elevator_rad) < 1e-12:
                break
        else:
            raise AnalysisError(f"{self.aircraft}: elevator did not reach {elevator_rad} rad")
        self.evaluations += 1
        X, Y, Z = (fdm[f"forces/fb{a}-aero-lbs"] + fdm[f"forces/fb{a}-prop-lbs"] for a in "xyz")
        moments = np.array([fdm[f"moments/{a}-aero-lbsft"] + fdm[f"moments/{a}-prop-lbsft"] for a in "lmn"])
        m, g = self.mass_slug, self.gravity_fps2
        ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
        u, v, w = V * ca * cb, V * sb, V * sa * cb
        st, ct, sp, cp = math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)
        u_dot = r * v - q * w - g * st + X / m
        v_dot = p * w - r * u + g * ct * sp + Y / m
        w_dot = q * u - p * v + g * ct * cp + Z / m
        V_dot = (u * u_dot + v * v_dot + w * w_dot) / V
        alpha_dot = (u * w_dot - w * u_dot) / (u * u + w * w)
        beta_dot = (V * v_dot - v * V_dot) / (V * V * cb)
        omega = np.array([p, q, r])
        omega_dot = self._inertia_inv @ (moments - np.cross(omega, self.inertia @ omega))
        phi_dot = p + (q * sp + r * cp) * math.tan(theta)
        theta_dot = q * cp - r * sp
        return np.array([V_dot / SPEED_UNIT_FPS, alpha_dot, beta_dot, *omega_dot, phi_dot, theta_dot])


@dataclass(frozen=True)
class ElevatorContinuation:
    """Steady-flight equilibria against elevator at a fixed throttle, from a level trim."""

    aircraft: str
    altitude_ft: float
    throttle_norm: float
    start_mach: float
    start_elevator_rad: float
    branches: tuple[Branch, ...]  # from the start towards trailing edge up, then towards trailing edge down

    def to_dict(self) -> dict:
        return jsonable({"aircraft": self.aircraft, "altitude_ft": self.altitude_ft,
                         "throttle_norm": self.throttle_norm, "start_mach": self.start_mach,
                         "start_elevator_rad": self.start_elevator_rad, "branches": self.branches})

    def special_points(self) -> list[dict]:
        """Folds and Hopf points of every branch: kind, elevator [deg], alpha [deg], V [ft/s], omega."""
        points = []
        for branch in self.branches:
            for p, x in branch.folds:
                points.append(_point("fold", p, x, None))
            for (p, x), omega in zip(branch.hopfs, branch.hopf_frequencies):
                points.append(_point("hopf", p, x, omega))
        return sorted(points, key=lambda d: d["alpha_deg"])


def flight_path_angle_rad(x) -> float:
    """Climb angle [rad] of state ``x``: the vertical component of the velocity over its magnitude."""
    _, alpha, beta, _, _, _, phi, theta = (float(v) for v in x)
    sin_gamma = (math.cos(alpha) * math.cos(beta) * math.sin(theta)
                 - (math.sin(phi) * math.sin(beta) + math.cos(phi) * math.sin(alpha) * math.cos(beta)) * math.cos(theta))
    return math.asin(max(-1.0, min(1.0, sin_gamma)))


def _point(kind: str, elevator_rad: float, x: np.ndarray, omega: float | None) -> dict:
    return {"kind": kind, "elevator_deg": math.degrees(elevator_rad), "alpha_deg": math.degrees(x[1]),
            "beta_deg": math.degrees(x[2]), "vt_fps": float(x[0] * SPEED_UNIT_FPS),
            "gamma_deg": math.degrees(flight_path_angle_rad(x)), "omega_rad_s": omega}


def elevator_continuation_study(aircraft: str, mach: float, altitude_ft: float, step: float = 0.01,
                                max_steps: int = 1500) -> ElevatorContinuation:
    """Equilibria against elevator at the throttle of the level trim at ``mach``, ``altitude_ft``.

    The branch through the trim is traced both ways to the elevator's limits (or to where the
    model's data end).
    """
    from sortie.analysis.continuation import continue_equilibria

    trim = trim_aircraft(aircraft, mach, altitude_ft)
    throttle = trim.commands[CHANNEL_TARGETS["throttle"]]
    model = FlightEquilibriumModel(aircraft, altitude_ft, throttle)
    elevator = math.radians(trim.surfaces["fcs/elevator-pos-deg"])
    s = trim.state
    x0 = np.array([s["vt_fps"] / SPEED_UNIT_FPS, math.radians(s["alpha_deg"]), 0.0, 0.0, 0.0, 0.0, 0.0,
                   math.radians(s["theta_deg"])])
    branches = tuple(
        continue_equilibria(model.derivatives, x0, elevator, model.elevator_limits_rad, step=step,
                            max_steps=max_steps, direction=direction, max_step=2 * step, tol=1e-9,
                            state_names=STATE_NAMES, param_name="elevator_rad")
        for direction in (-1, 1))
    return ElevatorContinuation(model.aircraft, float(altitude_ft), throttle, float(mach), elevator, branches)


def equilibrium_scenario_text(aircraft: str, altitude_ft: float, throttle_norm: float, elevator_rad: float,
                              x, name: str, duration_s: float, description: str,
                              elevator_step_deg: float = 0.0, beta_offset_deg: float = 0.0,
                              alpha_offset_deg: float = 0.0) -> str:
    """A scenario file (TOML text) that starts at the equilibrium ``x`` and flies it untrimmed.

    The state is set in JSBSim's initial condition (attitude first, then the body velocities and
    rates), the elevator and throttle as commands; an optional elevator step at 1 s and small
    offsets of sideslip or angle of attack perturb it.
    """
    v100, alpha, beta, p, q, r, phi, theta = (float(v) for v in x)
    table = load_aircraft_table(aircraft)
    command = table.deflection_map("elevator").to_command(math.degrees(elevator_rad))
    V = v100 * SPEED_UNIT_FPS
    a, b = alpha + math.radians(alpha_offset_deg), beta + math.radians(beta_offset_deg)
    u, v, w = V * math.cos(a) * math.cos(b), V * math.sin(b), V * math.sin(a) * math.cos(b)
    properties = {"ic/phi-rad": phi, "ic/theta-rad": theta, "ic/u-fps": u, "ic/v-fps": v, "ic/w-fps": w,
                  "ic/p-rad_sec": p, "ic/q-rad_sec": q, "ic/r-rad_sec": r, CHANNEL_TARGETS["throttle"]: float(throttle_norm),
                  CHANNEL_TARGETS["elevator"]: float(command), TRIM_COMMANDS["elevator"]: 0.0}
    scenario = {
        "scenario": {"name": name, "description": description, "aircraft": aircraft, "duration_s": float(duration_s),
                     "trim": "none"},
        "initial": {"altitude_ft": float(altitude_ft), "vt_fps": V, "properties": properties},
    }
    if elevator_step_deg:
        scenario["inputs"] = [{"channel": "elevator", "shape": "step", "start_s": 1.0,
                               "amplitude_deg": float(elevator_step_deg)}]
    return tomli_w.dumps(scenario)
