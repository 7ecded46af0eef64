"""The lab manual's exercises: spring-mass-damper against its closed-form solution, the servo
against python-control's step_info and analytic second-order figures, the B747 cases against the
manual's static-margin observation."""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from sortie.analysis.lab_exercises import (
    B747_TRANSFER_FUNCTIONS,
    simulate_b747_cases,
    simulate_servo,
    simulate_spring_mass_damper,
)
from sortie.analysis.linear_plots import plot_b747, plot_servo, plot_spring_mass_damper
from sortie.analysis.transfer_functions import compute_frequency_response
from sortie.errors import AnalysisError

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
WD = math.sqrt(3.0) / 2.0  # M = 2, K = 2, B = 2: wn = 1, zeta = 0.5


@pytest.fixture(scope="module")
def smd():
    return simulate_spring_mass_damper()


def test_spring_mass_damper_natural_frequency_and_damping(smd):
    assert_allclose([smd.omega_n, smd.zeta, smd.damped_frequency], [1.0, 0.5, WD], rtol=1e-12)


def test_spring_mass_damper_free_response_is_analytic(smd):
    t = smd.time
    expected = np.exp(-t / 2) * (np.cos(WD * t) + (0.5 / WD) * np.sin(WD * t))  # x0 = 1 m, v0 = 0
    assert_allclose(smd.free, expected, atol=1e-6)


def test_spring_mass_damper_step_response_is_analytic(smd):
    t = smd.time
    expected = 0.5 * (1 - np.exp(-t / 2) * (np.cos(WD * t) + (0.5 / WD) * np.sin(WD * t)))  # F = 1 N, x = F/K
    assert_allclose(smd.step, expected, atol=1e-6)
    overshoot = 100 * math.exp(-math.pi * 0.5 / math.sqrt(1 - 0.25))
    assert_allclose(smd.step_overshoot_percent, overshoot, rtol=1e-4)  # peak sampled at 0.01 s


def test_spring_mass_damper_ramp_response_is_analytic(smd):
    # X(s) = (1/2) / (s^2 (s^2 + s + 1)) = (1/2)(-1/s + 1/s^2 + s/(s^2 + s + 1))
    t = smd.time
    expected = 0.5 * (t - 1 + np.exp(-t / 2) * (np.cos(WD * t) - np.sin(WD * t) / math.sqrt(3)))
    assert_allclose(smd.ramp, expected, atol=1e-6)
    assert_allclose(smd.ramp_lag, 0.5, rtol=1e-12)


def test_spring_mass_damper_rejects_a_zero_mass():
    with pytest.raises(AnalysisError, match="mass"):
        simulate_spring_mass_damper(mass=0.0)


def test_servo_step_info_equals_python_control():
    result = simulate_servo()
    info = control.step_info(control.tf(result.closed_loop_num, result.closed_loop_den), timepts=result.step.time)
    for key in ("Overshoot", "RiseTime", "SettlingTime", "Peak", "PeakTime"):
        assert_allclose(result.step_info[key], info[key], rtol=1e-9)
    assert result.stable
    assert_allclose(result.closed_loop_den, [1, 2, 1, 1])


def test_servo_gain_margin_is_analytic():
    # phase -180 deg at w^2 = 1/(T_L T_M); GM = (T_L + T_M) / (K T_L T_M)
    result = simulate_servo(amplifier_gain=2.0, load_gain=0.5, motor_gain=1.5, load_time_constant=0.4,
                            motor_time_constant=0.1)
    k = 2.0 * 0.5 * 1.5
    assert_allclose(result.margins.gain_margin, (0.4 + 0.1) / (k * 0.4 * 0.1), rtol=1e-9)
    assert_allclose(result.margins.phase_crossover_frequency, 1 / math.sqrt(0.4 * 0.1), rtol=1e-9)
    assert result.parameters_source == "given by the caller"


def test_servo_without_load_lag_is_a_second_order_loop():
    # T_L = 0: closed loop K/(T_M s^2 + s + K), wn = sqrt(K/T_M), zeta = 1/(2 sqrt(K T_M))
    k, t_m = 4.0, 0.25
    result = simulate_servo(amplifier_gain=k, load_time_constant=0.0, motor_time_constant=t_m, duration=10.0)
    zeta = 1 / (2 * math.sqrt(k * t_m))
    wn = math.sqrt(k / t_m)
    assert_allclose(result.step_info["Overshoot"], 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rtol=1e-4)
    dt = result.step.time[1] - result.step.time[0]  # the peak time is a sample time
    assert_allclose(result.step_info["PeakTime"], math.pi / (wn * math.sqrt(1 - zeta**2)), rtol=0, atol=dt)


def test_unstable_servo_has_no_step_info():
    result = simulate_servo(amplifier_gain=3.0)  # K = 3 > (T_L + T_M)/(T_L T_M) = 2
    assert not result.stable and result.step_info == {}
    assert result.margins.gain_margin < 1


def test_b747_data_as_decoded_from_the_manual():
    by_case = {(tf.output, tf.static_margin): tf for tf in B747_TRANSFER_FUNCTIONS}
    assert by_case[("u", 0.2211)].num == (0.9710, 0.0903, 1.6882, 10.5012)
    assert by_case[("u", 0.6633)].den == (1.0, 1.2632, 2.0199, 0.2121, 0.0310)
    assert by_case[("theta", 0.6633)].num == (-0.5602, -0.3498, -0.0395)
    # the two experiments print the same SM 0.2211 quartic, D rounded differently
    assert_allclose(by_case[("u", 0.2211)].den, by_case[("theta", 0.2211)].den, atol=5e-5)


@pytest.fixture(scope="module")
def b747():
    return simulate_b747_cases()


@pytest.mark.parametrize("input_name", ["impulse", "ideal-doublet", "doublet"])
def test_b747_larger_static_margin_reduces_the_speed_response(b747, input_name):
    small = b747.case("u", 0.2211).responses[input_name].peak_abs
    large = b747.case("u", 0.6633).responses[input_name].peak_abs
    assert large < small
    assert b747.speed_response_reduced[input_name]


def test_b747_peak_speed_values(b747):
    peaks = b747.peak_u()
    # measured on a 8001-point grid over the common duration; peaks sampled, so 1e-3 relative
    assert_allclose([peaks["impulse"]["0.2211"], peaks["impulse"]["0.6633"]], [62.477, 23.416], rtol=1e-3)
    assert_allclose([peaks["ideal-doublet"]["0.2211"], peaks["ideal-doublet"]["0.6633"]], [10.654, 5.499], rtol=1e-3)


def test_b747_ideal_doublet_is_the_manual_method(b747):
    # the manual's doublet: impulse of the numerator with an appended 0, Ntheta = [A B C 0]
    case = b747.case("theta", 0.2211)
    manual = control.impulse_response(control.tf([-0.5602, -0.3867, -0.0440, 0.0], case.transfer_function.den),
                                      case.ideal_doublet.time)
    assert_allclose(case.ideal_doublet.output, manual.outputs, atol=1e-9)
    # the u doublet is biproper: the Dirac at t = 0 of weight Au is reported, not sampled
    assert_allclose(b747.case("u", 0.6633).ideal_doublet.impulse_weight_at_zero, 0.9710, rtol=1e-12)


def test_b747_result_is_json(b747):
    text = json.dumps(b747.to_dict(), allow_nan=False)
    assert '"speed_response_reduced"' in text


def test_lab_plots_write_png(tmp_path, smd, b747):
    servo = simulate_servo()
    paths = [
        plot_spring_mass_damper(smd, tmp_path / "smd.png"),
        plot_servo(servo, compute_frequency_response(servo.open_loop_num, servo.open_loop_den), tmp_path / "servo.png"),
        plot_b747(b747, tmp_path / "b747.png"),
    ]
    for path in paths:
        assert path.read_bytes()[:8] == PNG_MAGIC
