"""Level flight over the curved, rotating Earth: JSBSim's longitudinal trim, refined.

JSBSim's trimmer zeroes the body rates relative to the Earth and balances the body
accelerations, which is straight flight in the Earth-fixed frame: over the curved Earth such a
state climbs away from a level path (at 565 ft/s, the centripetal V^2/R is 0.015 ft/s^2, 0.15
ft/s of climb after 10 s). Level flight turns with the local horizon instead. The refinement
gives the body the rotation of the local north-east-down frame relative to the Earth (the
transport rate: v_e/(N+h), -v_n/(M+h), -v_e tan(lat)/(N+h)), so that its rates relative to the
local frame are zero, and moves angle of attack, pitch trim and throttle (Newton's method, a
finite-difference Jacobian) until u-dot, w-dot and q-dot are zero with that rotation.
"""

from __future__ import annotations

import math

import jsbsim
import numpy as np

from sortie.analysis.geodesy import radii_of_curvature_m
from sortie.errors import TrimError
from sortie.runner.scenario.model import CHANNEL_TARGETS, TRIM_COMMANDS
from sortie.units import FT

_CONTROLS = ("ic/alpha-deg", TRIM_COMMANDS["elevator"], CHANNEL_TARGETS["throttle"])
_STEPS = (1e-4, 1e-5, 1e-5)  # finite-difference steps of the controls [deg, -, -]
_RESIDUALS = ("accelerations/udot-ft_sec2", "accelerations/wdot-ft_sec2", "accelerations/qdot-rad_sec2")
_SCALE = np.array([1.0, 1.0, 100.0])  # qdot [rad/s^2] weighed like 0.01 ft/s^2
TOLERANCE = 1e-9  # largest scaled residual [ft/s^2]
MAX_ITERATIONS = 20


def transport_rate_body_rad_s(fdm: jsbsim.FGFDMExec) -> tuple[float, float, float]:
    """The local NED frame's rotation relative to the Earth, in body axes [rad/s]."""
    lat = math.radians(fdm["position/lat-geod-deg"])
    h_ft = fdm["position/geod-alt-ft"]
    m_m, n_m = radii_of_curvature_m(lat)
    vn, ve = fdm["velocities/v-north-fps"], fdm["velocities/v-east-fps"]
    n_ft, m_ft = n_m / FT + h_ft, m_m / FT + h_ft
    omega_ned = np.array([ve / n_ft, -vn / m_ft, -ve * math.tan(lat) / n_ft])
    phi, theta, psi = (math.radians(fdm[f"attitude/{a}-deg"]) for a in ("phi", "theta", "psi"))
    return tuple(_ned_to_body(phi, theta, psi) @ omega_ned)


def refine_level_over_earth(fdm: jsbsim.FGFDMExec, aircraft: str) -> int:
    """Refine a longitudinal trim (done) to level flight over the Earth; return the iterations used.

    Raises
    ------
    TrimError
        The iteration does not converge.
    """
    # the trimmer leaves ic/alpha-deg as it was: start from the trimmed state's own angle of attack
    controls = np.array([fdm["aero/alpha-deg"], fdm[_CONTROLS[1]], fdm[_CONTROLS[2]]])
    for iteration in range(MAX_ITERATIONS):
        residual = _residual(fdm, controls)
        if np.max(np.abs(residual)) < TOLERANCE:
            return iteration
        jacobian = np.empty((3, 3))
        for k, step in enumerate(_STEPS):
            moved = controls.copy()
            moved[k] += step
            jacobian[:, k] = (_residual(fdm, moved) - residual) / step
        controls = controls - np.linalg.solve(jacobian, residual)
    _residual(fdm, controls)
    raise TrimError(f"{aircraft}: no level trim over the Earth: the refinement of the longitudinal trim "
                    f"did not converge in {MAX_ITERATIONS} iterations (residual {np.max(np.abs(residual)):.2e})")


def _residual(fdm: jsbsim.FGFDMExec, controls: np.ndarray) -> np.ndarray:
    for name, value in zip(_CONTROLS, controls):
        fdm[name] = value
    for _ in range(2):  # the transport rate depends on the attitude the new alpha gives
        fdm.run_ic()
        for name, rate in zip(("ic/p-rad_sec", "ic/q-rad_sec", "ic/r-rad_sec"), transport_rate_body_rad_s(fdm)):
            fdm[name] = rate
    fdm.run_ic()
    return np.array([fdm[r] for r in _RESIDUALS]) * _SCALE


def _ned_to_body(phi: float, theta: float, psi: float) -> np.ndarray:
    """Direction-cosine matrix from NED to body axes (3-2-1 Euler angles) [-]."""
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return np.array([
        [ct * cp, ct * sp, -st],
        [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
        [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct],
    ])
