"""Coefficients computed inside JSBSim equal an independent evaluation of the source formulas.

The reference formulas below are typed in from shared/reference/aircraft-data.md (Tables 2.2 and
2.6 as decoded), not derived from the model.toml files, so a transcription error in either place
shows up here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sortie.runner.flight.fdm import freeze_state

pytestmark = pytest.mark.jsbsim  # every test here loads or flies a JSBSim model

N_STATES = 1200
# Both sides compute the same arithmetic in double precision; 1e-9 relative leaves room only for
# operation-order rounding. Coefficients that pass through zero also get a tiny absolute floor.
RTOL = 1e-9
ATOL = 1e-12
SETTLE_STEPS = 150  # 1.25 s at 120 Hz: the slowest actuator (elevator, 35 deg at 40 deg/s) settles


def f18_reference(a, b, de, da, dr, p, q, r):
    """Table 2.2; angles [deg], rates [rad/s]."""
    ar, br = math.radians(a), math.radians(b)
    pw = p * math.cos(ar) * math.cos(br) + q * math.sin(br) + r * math.sin(ar) * math.cos(br)
    cd = 0.0013 * a**2 - 0.00438 * a + 0.1423 if a < 20 else -0.0000348 * a**2 + 0.0473 * a - 0.3580
    cl = 0.0751 * a + 0.0144 * de + 0.732 if a < 10 else -0.00148 * a**2 + 0.106 * a + 0.0144 * de + 0.569
    cy = -0.0186 * b + (da / 25) * (-0.00227 * a + 0.039) + (dr / 30) * (-0.00265 * a + 0.141)
    cm = -0.00437 * a - 0.0196 * de - 0.123 * q - 0.1885
    clb = -0.00012 * a - 0.00092 if a < 15 else 0.00022 * a - 0.006
    cll = clb * b - 0.0315 * pw + 0.0126 * r + (da / 25) * (0.00121 * a - 0.0628) - (dr / 30) * (0.000351 * a - 0.0124)
    cnb = 0.00125 if a < 10 else (-0.00022 * a + 0.00342 if a < 25 else -0.00201)
    cn = cnb * b - 0.0142 * r + (da / 25) * (0.000213 * a + 0.00128) + (dr / 30) * (0.000804 * a - 0.0474)
    return {"CD": cd, "CL": cl, "CY": cy, "Cm": cm, "Cl": cll, "Cn": cn}


def pss_reference(a, b, de, da, dr, phat, qhat, rhat):
    """Table 2.6 plus the documented drag assumption; angles [rad], rates non-dimensional."""
    cl = 4.35 * a
    return {
        "CL": cl,
        "CD": 0.02 + 0.066 * cl**2,
        "CY": -0.081 * b,
        "Cl": -0.081 * b - 0.442 * phat + 0.0309 * rhat - 1.24 * da,
        "Cm": -0.435 * a - 9.73 * qhat - 1.07 * de,
        "Cn": 0.0218 * b - 0.0424 * rhat - 0.01 * dr,
    }


def _sample_states(fdm, rng):
    """Yield JSBSim at random states: the state frozen (no integration), surfaces settled."""
    freeze_state(fdm)  # the state holds while the actuators move
    for _ in range(N_STATES):
        fdm["ic/h-sl-ft"] = rng.uniform(0, 20000)
        fdm["ic/vt-fps"] = rng.uniform(150, 900)
        fdm["ic/alpha-deg"] = rng.uniform(-5, 40)
        fdm["ic/beta-deg"] = rng.uniform(-10, 10)
        for axis in "pqr":
            fdm[f"ic/{axis}-rad_sec"] = rng.uniform(-1.5, 1.5)
        fdm.run_ic()
        for command in ("elevator", "aileron", "rudder"):
            fdm[f"fcs/{command}-cmd-norm"] = rng.uniform(-1, 1)
        for _step in range(SETTLE_STEPS):
            fdm.run()
        yield fdm


def _branch_coverage(alphas):
    breakpoints = (-5, 10, 15, 20, 25, 35, 40)
    return {(lo, hi): int(np.sum((alphas >= lo) & (alphas < hi))) for lo, hi in zip(breakpoints, breakpoints[1:])}


def test_f18_coefficients_equal_table_2_2(make_fdm):
    rng = np.random.default_rng(20261213)
    got, want, alphas, surfaces = [], [], [], []
    for fdm in _sample_states(make_fdm("f18"), rng):
        inputs = [fdm[p] for p in ("aero/alpha-deg", "aero/beta-deg", "fcs/elevator-pos-deg",
                                   "fcs/aileron-pos-deg", "fcs/rudder-pos-deg", "velocities/p-aero-rad_sec",
                                   "velocities/q-aero-rad_sec", "velocities/r-aero-rad_sec")]
        reference = f18_reference(*inputs)
        want.append([reference[k] for k in sorted(reference)])
        got.append([fdm[f"aero/coefficient/{k}"] for k in sorted(reference)])
        alphas.append(inputs[0])
        surfaces.append(inputs[2:5])
    assert_allclose(np.array(got), np.array(want), rtol=RTOL, atol=ATOL)
    # every branch of every piecewise formula was exercised, and the surfaces spanned their ranges
    assert min(_branch_coverage(np.array(alphas)).values()) >= 50
    surfaces = np.array(surfaces)
    assert surfaces[:, 0].min() < -20 and surfaces[:, 0].max() > 8
    assert surfaces[:, 1].min() < -30 and surfaces[:, 1].max() > 30
    assert surfaces[:, 2].min() < -25 and surfaces[:, 2].max() > 25


def test_pss_coefficients_equal_table_2_6(make_fdm):
    rng = np.random.default_rng(7)
    got, want = [], []
    for fdm in _sample_states(make_fdm("pss"), rng):
        b_over_2v, c_over_2v = fdm["aero/bi2vel"], fdm["aero/ci2vel"]
        inputs = [fdm[p] for p in ("aero/alpha-rad", "aero/beta-rad", "fcs/elevator-pos-rad",
                                   "fcs/aileron-pos-rad", "fcs/rudder-pos-rad")]
        rates = [fdm["velocities/p-aero-rad_sec"] * b_over_2v, fdm["velocities/q-aero-rad_sec"] * c_over_2v,
                 fdm["velocities/r-aero-rad_sec"] * b_over_2v]
        reference = pss_reference(*inputs, *rates)
        want.append([reference[k] for k in sorted(reference)])
        got.append([fdm[f"aero/coefficient/{k}"] for k in sorted(reference)])
    assert_allclose(np.array(got), np.array(want), rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("aircraft", ["f18", "pss"])
def test_forces_are_coefficients_times_dynamic_pressure(make_fdm, aircraft):
    fdm = make_fdm(aircraft)
    fdm["ic/h-sl-ft"], fdm["ic/vt-fps"], fdm["ic/alpha-deg"], fdm["ic/beta-deg"] = 5000, 400, 6, 3
    fdm["ic/p-rad_sec"], fdm["ic/q-rad_sec"], fdm["ic/r-rad_sec"] = 0.2, 0.1, -0.1
    fdm.run_ic()
    qs = fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"]
    b, c = fdm["metrics/bw-ft"], fdm["metrics/cbarw-ft"]
    assert_allclose(fdm["aero/force/L_lbs"], qs * fdm["aero/coefficient/CL"], rtol=1e-12)
    assert_allclose(fdm["aero/force/D_lbs"], qs * fdm["aero/coefficient/CD"], rtol=1e-12)
    assert_allclose(fdm["aero/moment/l_lbsft"], qs * b * fdm["aero/coefficient/Cl"], rtol=1e-12)
    assert_allclose(fdm["aero/moment/m_lbsft"], qs * c * fdm["aero/coefficient/Cm"], rtol=1e-12)
    assert_allclose(fdm["aero/moment/n_lbsft"], qs * b * fdm["aero/coefficient/Cn"], rtol=1e-12)
    assert_allclose(fdm["aero/force/Y_lbs"], qs * fdm["aero/coefficient/CY"], rtol=1e-12)
