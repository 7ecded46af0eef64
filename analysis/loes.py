"""Low-order equivalent systems (LOES) fitted to measured frequency responses.

MIL-STD-1797A (appendix A, 4.2.1.2 and 4.5.1.1) grades an aircraft whose response has more
dynamics than the classical modes (actuators, filters, a control system) by the low-order
transfer function that matches its frequency response best, with an equivalent time delay for
what the low order cannot hold. The mismatch cost is

    J = 20/n * sum over the n frequencies of [(gain_HOS - gain_LOES)^2 + 0.01745 (phase_HOS - phase_LOES)^2]

(gain in dB, phase in deg); J below about 10 is an excellent match, up to 100 acceptable
(Hodgkinson). Fits use the points whose coherence is at least 0.6 in the standard band
0.1-10 rad/s.

- Short period, the characteristic from q, n_z on it:
  q/dE = K_q (s + 1/T_theta2) e^(-tau_q s) / (s^2 + 2 zeta_sp omega_sp s + omega_sp^2),
  n_z/dE = K_n e^(-tau_n s) / (same).
- Roll (aileron), with the Dutch roll dipole:
  p/dA = K (s^2 + 2 zeta_phi omega_phi s + omega_phi^2) e^(-tau_p s) / ((s + 1/T_R)(s^2 + 2 zeta_d omega_d s + omega_d^2)).
- Dutch roll (rudder): beta/dR = K (s + b) e^(-tau_beta s) / ((s + 1/T_R)(s^2 + 2 zeta_d omega_d s + omega_d^2)).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from sortie.analysis.frequency_response import FrequencyResponse

BAND_RAD_S = (0.1, 10.0)
PHASE_WEIGHT = 0.01745  # MIL-STD-1797A's weight of phase [deg] against gain [dB] in the cost
MIN_POINTS = 8


@dataclass(frozen=True)
class LoesFit:
    """A low-order equivalent system: its parameters, mismatch cost per response, the band fitted."""

    name: str  # "short period" | "roll" | "dutch roll"
    parameters: dict[str, float]
    mismatch_cost: dict[str, float]  # per fitted response ("q", "n_z", ...)
    band_rad_s: tuple[float, float]
    points: dict[str, int]  # frequencies used per response (coherence >= 0.6)
    notes: tuple[str, ...] = ()
    curves: dict[str, dict[str, list[float]]] = field(default_factory=dict)  # response -> omega, gain, phase

    def to_dict(self) -> dict:
        return {"name": self.name, "parameters": self.parameters, "mismatch_cost": self.mismatch_cost,
                "band_rad_s": list(self.band_rad_s), "points": self.points, "notes": list(self.notes),
                "curves": self.curves}


def _second_order(s, zeta, omega):
    return s * s + 2 * zeta * omega * s + omega * omega


def _usable(response: FrequencyResponse, band):
    keep = response.usable & (response.omega_rad_s >= band[0]) & (response.omega_rad_s <= band[1])
    return response.omega_rad_s[keep], response.response[keep]


def _fit(name: str, names: tuple[str, ...], models: dict[str, Callable], data: dict[str, FrequencyResponse],
         starts: list[np.ndarray], lower: np.ndarray, upper: np.ndarray, band) -> LoesFit | None:
    """Least-squares fit of the models' gain [dB] and weighted phase [deg] to the usable points."""
    points = {key: _usable(response, band) for key, response in data.items()}
    points = {key: value for key, value in points.items() if len(value[0]) >= MIN_POINTS}
    if not points:
        return None

    def residual(p):
        parts = []
        for key, (omega, measured) in points.items():
            ratio = models[key](p, 1j * omega) / measured
            parts += [20 * np.log10(np.abs(ratio)), np.sqrt(PHASE_WEIGHT) * np.degrees(np.angle(ratio))]
        return np.concatenate(parts)

    best = None
    for start in starts:
        start = np.clip(start, lower + 1e-9, upper - 1e-9)
        try:
            result = optimize.least_squares(residual, start, bounds=(lower, upper), x_scale="jac", max_nfev=400)
        except (ValueError, FloatingPointError):
            continue
        if np.all(np.isfinite(result.fun)) and (best is None or result.cost < best.cost):
            best = result
    if best is None:
        return None
    costs, curves = {}, {}
    for key, (omega, measured) in points.items():
        ratio = models[key](best.x, 1j * omega) / measured
        costs[key] = float(20.0 / len(omega) * np.sum((20 * np.log10(np.abs(ratio))) ** 2
                                                      + PHASE_WEIGHT * np.degrees(np.angle(ratio)) ** 2))
        grid = np.geomspace(band[0], band[1], 60)
        model = models[key](best.x, 1j * grid)
        curves[key] = {"omega_rad_s": grid.tolist(), "gain_db": (20 * np.log10(np.abs(model))).tolist(),
                       "phase_deg": np.degrees(np.unwrap(np.angle(model))).tolist()}
    notes = tuple(f"{key}: mismatch cost {cost:.0f} above 100: the low-order form does not hold this response"
                  for key, cost in costs.items() if cost > 100)
    return LoesFit(name, dict(zip(names, map(float, best.x))), costs, band,
                   {key: len(value[0]) for key, value in points.items()}, notes, curves)


def _gain_start(shape, response: FrequencyResponse, band):
    omega, measured = _usable(response, band)
    if len(omega) == 0:
        return 1.0
    ratio = measured / shape(1j * omega)
    return float(np.median(np.abs(ratio)) * np.sign(np.median(ratio.real)) or 1.0)


def fit_short_period(q: FrequencyResponse, n_z: FrequencyResponse | None, start: tuple[float, float] | None = None,
                     band=BAND_RAD_S) -> LoesFit | None:
    """q/dE, then n_z/dE (when given) on the same short-period characteristic, with equivalent delays.

    The characteristic comes from q alone: n_z also holds the elevator's own lift, which the
    second-order n_z form has no numerator for, and a joint fit would bend q to it; n_z then
    fits only its gain and delay (its mismatch cost says how well the form holds).
    ``start``: (omega_sp [rad/s], zeta_sp) to start from (e.g. the time-domain fit); else a grid.
    """
    models = {"q": lambda p, s: p[0] * (s + p[1]) * np.exp(-p[4] * s) / _second_order(s, p[2], p[3])}
    names = ("K_q", "inv_T_theta2", "zeta_sp", "omega_sp_rad_s", "tau_theta_s")
    guesses = [start] if start else []
    guesses += [(w, 0.5) for w in np.geomspace(0.5, 15.0, 7)]
    starts = []
    for omega, zeta in guesses:
        k_q = _gain_start(lambda s: (s + omega / 2) / _second_order(s, zeta, omega), q, band)
        starts.append(np.array([k_q, omega / 2, zeta, omega, 0.02]))
    lower = np.array([-np.inf, 1e-3, 0.01, 0.05, 0.0])
    upper = np.array([np.inf, 50.0, 3.0, 50.0, 0.5])
    pitch = _fit("short period", names, models, {"q": q}, starts, lower, upper, band)
    if pitch is None or n_z is None:
        return pitch
    zeta, omega = pitch.parameters["zeta_sp"], pitch.parameters["omega_sp_rad_s"]
    k_n = _gain_start(lambda s: 1 / _second_order(s, zeta, omega), n_z, band)
    load = _fit("short period", ("K_n", "tau_n_s"),
                {"n_z": lambda p, s: p[0] * np.exp(-p[1] * s) / _second_order(s, zeta, omega)}, {"n_z": n_z},
                [np.array([k_n, 0.02])], np.array([-np.inf, 0.0]), np.array([np.inf, 0.5]), band)
    if load is None:
        return pitch
    return LoesFit(pitch.name, pitch.parameters | load.parameters, pitch.mismatch_cost | load.mismatch_cost, band,
                   pitch.points | load.points, pitch.notes + load.notes, pitch.curves | load.curves)


def fit_roll(p: FrequencyResponse, start: tuple[float, float, float] | None = None, band=BAND_RAD_S) -> LoesFit | None:
    """p/dA with the roll mode, the Dutch roll and its numerator dipole, and an equivalent delay.

    ``start``: (1/T_R [1/s], omega_d [rad/s], zeta_d) to start from; else a grid.
    """
    def model(x, s):
        return (x[0] * _second_order(s, x[1], x[2]) * np.exp(-x[6] * s)
                / ((s + x[3]) * _second_order(s, x[4], x[5])))
    names = ("K", "zeta_phi", "omega_phi_rad_s", "inv_T_R", "zeta_d", "omega_d_rad_s", "tau_p_s")
    guesses = [start] if start else []
    guesses += [(r, w, 0.2) for r in (0.5, 2.0, 8.0) for w in (0.7, 2.0)]
    starts = []
    for inv_tr, omega, zeta in guesses:
        k = _gain_start(lambda s: 1 / (s + inv_tr), p, band)
        starts.append(np.array([k, zeta, omega, inv_tr, zeta, omega, 0.02]))
    lower = np.array([-np.inf, 0.0, 0.05, 1e-3, -0.5, 0.05, 0.0])
    upper = np.array([np.inf, 3.0, 50.0, 50.0, 3.0, 50.0, 0.5])
    return _fit("roll", names, {"p": model}, {"p": p}, starts, lower, upper, band)


def fit_dutch_roll(beta: FrequencyResponse, start: tuple[float, float, float] | None = None,
                   band=BAND_RAD_S) -> LoesFit | None:
    """beta/dR with the Dutch roll, the roll mode, one numerator zero and an equivalent delay.

    ``start``: (1/T_R [1/s], omega_d [rad/s], zeta_d) to start from; else a grid.
    """
    def model(x, s):
        return x[0] * (s + x[1]) * np.exp(-x[5] * s) / ((s + x[2]) * _second_order(s, x[3], x[4]))
    names = ("K", "b", "inv_T_R", "zeta_d", "omega_d_rad_s", "tau_beta_s")
    guesses = [start] if start else []
    guesses += [(r, w, 0.2) for r in (0.5, 2.0, 8.0) for w in (0.7, 2.0)]
    starts = []
    for inv_tr, omega, zeta in guesses:
        k = _gain_start(lambda s: 1 / _second_order(s, zeta, omega), beta, band)
        starts.append(np.array([k, inv_tr, inv_tr, zeta, omega, 0.02]))
    lower = np.array([-np.inf, -50.0, 1e-3, -0.5, 0.05, 0.0])
    upper = np.array([np.inf, 50.0, 50.0, 3.0, 50.0, 0.5])
    return _fit("dutch roll", names, {"beta": model}, {"beta": beta}, starts, lower, upper, band)
