"""Frequency responses from a simulated sweep against the exact transfer function, and LOES fits."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from sortie.analysis.frequency_response import FrequencyResponse, frequency_responses
from sortie.analysis.loes import fit_roll, fit_short_period

OMEGA, ZETA, INV_T, GAIN = 3.0, 0.4, 1.2, -2.0  # q/dE = GAIN (s + INV_T) / (s^2 + 2 ZETA OMEGA s + OMEGA^2)


def sweep(noise=0.0, seed=0):
    dt = 0.02
    time_s = np.arange(0.0, 120.0, dt)
    active = (time_s >= 2.0) & (time_s < 102.0)
    t = time_s - 2.0
    u = np.where(active, 0.01 * np.sin(2 * np.pi * (0.02 * t + (2.0 - 0.02) * t**2 / 200.0)), 0.0)
    system = signal.lti([GAIN, GAIN * INV_T], [1.0, 2 * ZETA * OMEGA, OMEGA**2])
    _, y, _ = signal.lsim(system, u, time_s)
    y = y + noise * np.std(y) * np.random.default_rng(seed).normal(size=y.shape)
    return u, y, dt


def exact(omega):
    s = 1j * omega
    return GAIN * (s + INV_T) / (s * s + 2 * ZETA * OMEGA * s + OMEGA**2)


def test_the_composite_estimate_matches_the_transfer_function():
    u, y, dt = sweep()
    (response,) = frequency_responses(u, {"q": y}, dt, "elevator")
    usable = response.usable
    assert usable.sum() > 40 and response.omega_rad_s[usable].min() < 1.0 and response.omega_rad_s.max() > 10.0
    ratio = response.response[usable] / exact(response.omega_rad_s[usable])
    # measured: 0.27 dB and 2.9 deg at most (window leakage at the low end), 0.12 dB RMS
    gain_db = 20 * np.log10(np.abs(ratio))
    assert np.max(np.abs(gain_db)) < 0.5 and np.sqrt(np.mean(gain_db**2)) < 0.2
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) < 4.0


def test_noise_lowers_the_coherence_where_the_input_has_no_power():
    u, y, dt = sweep(noise=0.5)
    (response,) = frequency_responses(u, {"q": y}, dt, "elevator", band_rad_s=(0.5, 40.0))
    high = response.omega_rad_s > 20.0  # above the sweep's 2 Hz: mostly output noise (measured median 0.17)
    assert np.median(response.coherence[high]) < 0.3 and np.mean(response.usable[high]) < 0.2
    # in the sweep's band the input dominates (measured median 0.99)
    assert np.median(response.coherence[(response.omega_rad_s > 1.0) & (response.omega_rad_s < 8.0)]) > 0.9


def test_loes_recovers_an_exact_low_order_system_with_its_delay():
    omega = np.geomspace(0.1, 10.0, 60)
    delay = 0.08
    q = FrequencyResponse("elevator", "q", omega, exact(omega) * np.exp(-1j * omega * delay), np.ones(60), np.ones(60))
    fit = fit_short_period(q, None)
    assert fit.parameters["omega_sp_rad_s"] == pytest.approx(OMEGA, rel=1e-4)
    assert fit.parameters["zeta_sp"] == pytest.approx(ZETA, rel=1e-4)
    assert fit.parameters["inv_T_theta2"] == pytest.approx(INV_T, rel=1e-4)
    assert fit.parameters["tau_theta_s"] == pytest.approx(delay, abs=1e-5)
    assert fit.mismatch_cost["q"] < 1e-6


def test_roll_loes_of_a_roll_mode_with_a_dutch_roll_dipole():
    omega = np.geomspace(0.1, 10.0, 60)
    s = 1j * omega
    p = 5.0 * (s * s + 2 * 0.15 * 0.9 * s + 0.81) / ((s + 2.5) * (s * s + 2 * 0.12 * 1.0 * s + 1.0))
    fit = fit_roll(FrequencyResponse("aileron", "p", omega, p, np.ones(60), np.ones(60)))
    assert fit.parameters["inv_T_R"] == pytest.approx(2.5, rel=1e-3)
    assert fit.parameters["omega_d_rad_s"] == pytest.approx(1.0, rel=1e-3)
    assert fit.mismatch_cost["p"] < 1e-3
