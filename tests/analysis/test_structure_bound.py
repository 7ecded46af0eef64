"""The model-structure part of the error bars (analysis/identification.py, `_structure_covariance`):
the Cauchy-Schwarz bound itself, and the mechanism it cannot see (issue 28, item 3)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import integrate

from sortie.analysis.identification import _structure_covariance, identify_modes

COLUMNS = ["aero/alpha-rad", "velocities/q-rad_sec", "attitude/theta-rad", "velocities/vt-fps"]
SHORT_PERIOD, PHUGOID = (3.0, 0.4), (0.07, 0.05)  # omega_n [rad/s], zeta


def test_the_bound_covers_the_first_order_bias_of_an_error_the_residual_shows():
    """A smooth (non-white) output error d moves the poles by (J'J)^-1 J'd to first order; for any
    gradient g the bound sqrt(g'Cg) must hold |g'(J'J)^-1 J'd|, and be within |d|'s share of it.
    A bound narrowed below Cauchy-Schwarz (per band, per window, per output) fails here for the
    worst-aligned error, d along the sensitivity itself."""
    rng = np.random.default_rng(5)
    n, n_outputs, n_params = 2000, 4, 4
    time_s = np.linspace(0.0, 40.0, n)
    # smooth sensitivity columns (sample-major, outputs inner, as the fit's Jacobian): damped
    # oscillations, as a pole's derivative gives, with per-output gains
    jacobian = np.column_stack([np.outer(np.exp(-0.1 * k * time_s) * np.sin((1 + k) * time_s) + 0.3 * np.cos((0.5 + k) * time_s),
                                         rng.normal(size=n_outputs)).ravel() for k in range(n_params)])
    inverse = np.linalg.inv(jacobian.T @ jacobian)
    for _ in range(20):
        g = rng.normal(size=n_params)
        sensitivity = jacobian @ inverse @ g
        for d in (sensitivity, rng.normal(size=n_params) @ jacobian.T):  # worst aligned; any in the tangent space
            d = d / np.linalg.norm(d)
            bias = g @ inverse @ jacobian.T @ d
            bound = np.sqrt(g @ _structure_covariance(jacobian, d.reshape(n, n_outputs)) @ g)
            # the bound counts d's non-white part, var(d) - var(diff d)/2: (omega dt)^2/2 < 0.4 % short here
            assert bound >= abs(bias) * (1 - 4e-3), (bound, bias)
        # the worst-aligned error reaches the bound: Cauchy-Schwarz is tight
        d = sensitivity / np.linalg.norm(sensitivity)
        bound = np.sqrt(g @ _structure_covariance(jacobian, d.reshape(n, n_outputs)) @ g)
        assert abs(g @ inverse @ jacobian.T @ d) == pytest.approx(bound, rel=1e-2)


def modulated_trace(amplitude, coupling=20.0, duration_s=200.0, rate_hz=50.0):
    """Noise-free response to an elevator pulse of a two-mode system whose short-period states are
    forced by (short-period state) x (phugoid state): the short period's frequency follows a slow
    state, as an aircraft's does its airspeed. The small-amplitude limit is SHORT_PERIOD, PHUGOID."""
    def block(omega_n, zeta):
        return np.array([[-zeta * omega_n, omega_n * np.sqrt(1 - zeta**2)],
                         [-omega_n * np.sqrt(1 - zeta**2), -zeta * omega_n]])
    a = np.zeros((4, 4))
    a[:2, :2], a[2:, 2:] = block(*SHORT_PERIOD), block(*PHUGOID)
    rng = np.random.default_rng(3)
    b, c, n = rng.normal(size=4), rng.normal(size=(4, 4)), rng.normal(size=4)

    def pulse(t):
        return amplitude * np.clip(min((t - 1.0) / 0.1, (2.1 - t) / 0.1), 0.0, 1.0)

    time_s = np.arange(0.0, duration_s + 1e-9, 1.0 / rate_hz)
    solution = integrate.solve_ivp(lambda t, x: a @ x + b * pulse(t) + coupling * n * x[0] * x[2], (0.0, duration_s),
                                   np.zeros(4), t_eval=time_s, max_step=0.05, rtol=1e-10, atol=1e-13)
    trace = pd.DataFrame((c @ solution.y).T, columns=COLUMNS)
    trace.insert(0, "time_s", time_s)
    trace["fcs/elevator-pos-rad"] = [pulse(t) for t in time_s]
    return trace


@pytest.fixture(scope="module")
def modulated():
    """amplitude -> (short-period omega_n error, its standard error, its structure part, fit fractions)."""
    found = {}
    for amplitude in (0.04, 0.01):
        (estimate,) = identify_modes(modulated_trace(amplitude))
        mode = estimate.mode("short period")
        assert not mode.flags, mode.flags
        found[amplitude] = (mode.omega_n_rad_s - SHORT_PERIOD[0], mode.omega_n_std_rad_s,
                            mode.structure_std["omega_n_rad_s"], estimate.fit_fraction)
    return found


def test_a_slowly_modulated_short_period_is_fitted_off_its_limit_linearly_in_amplitude(modulated):
    # measured: -5.5 % at 0.04, -1.6 % at 0.01; the linear model still explains > 99.99 % of every output
    (big, *_), (small, *_, fractions) = modulated[0.04], modulated[0.01]
    assert big < small < 0 and 2.0 < big / small < 5.0
    assert min(fractions.values()) > 0.9999


@pytest.mark.xfail(strict=True, reason="issue 28 item 3: the bias of a frequency that follows a slow state lies "
                                       "in the fit's tangent space, so the residual (all the bound sees) holds "
                                       "almost none of it: bars 0.12-0.16x the error (docs/identification.md)")
def test_the_bars_cover_a_slowly_modulated_short_period(modulated):
    for amplitude, (error, std, structure, _) in modulated.items():
        assert structure <= std
        assert std >= abs(error), (amplitude, error, std)
