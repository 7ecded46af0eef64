"""Transfer-function toolkit: responses against closed-form solutions, poles, margins and root
locus against python-control's own computation, plots written as PNG."""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from sortie.analysis.linear_plots import plot_bode, plot_pole_zero_map, plot_root_locus, plot_time_responses
from sortie.analysis.transfer_functions import (
    InputKind,
    close_loop,
    compute_frequency_response,
    compute_margins,
    compute_pole_zero_map,
    compute_root_locus,
    simulate_response,
)
from sortie.errors import AnalysisError

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

# The lab manual's examples (experiments 1-3) and a servo loop.
LOOPS = {
    "bode-problem-1": ([7, 15, 7, 80], [1, 8, 12, 70, 110]),
    "bode-example": ([1, 5], list(np.polymul([1, 0], np.polymul([1, 3], [0.7, 5])))),
    "rlocus-problem-2": ([1, 3], list(np.polymul([1, 3, 4], [1, 2, 7]))),
    "rlocus-example": ([1, 5], [1, 7, 25]),
    "servo-unit": ([1], [1, 2, 1, 0]),
    "type-1-lag": ([10], [1, 1, 0]),
}


@pytest.mark.parametrize("num, den", LOOPS.values(), ids=LOOPS.keys())
def test_margins_equal_python_control(num, den):
    ours = compute_margins(num, den)
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(control.tf(num, den))
    # same computation, so equal to rounding; inf and nan compare equal to themselves
    assert_allclose([ours.gain_margin, ours.phase_margin_deg, ours.stability_margin],
                    [gm, pm, sm], rtol=1e-9, equal_nan=True)
    assert_allclose([ours.phase_crossover_frequency, ours.gain_crossover_frequency, ours.stability_margin_frequency],
                    [wpc, wgc, wms], rtol=1e-9, equal_nan=True)
    json.dumps(ours.to_dict(), allow_nan=False)


def test_servo_unit_loop_gain_margin_is_analytic():
    # G = 1/(s (s+1)^2): phase -180 deg at w = 1, |G(j1)| = 1/2
    margins = compute_margins([1], [1, 2, 1, 0])
    assert_allclose([margins.gain_margin, margins.phase_crossover_frequency], [2.0, 1.0], rtol=1e-9)
    assert_allclose(margins.gain_margin_db, 20 * math.log10(2.0), rtol=1e-9)


def test_root_locus_crossing_gain_equals_the_gain_margin():
    num, den = LOOPS["rlocus-problem-2"]
    locus = compute_root_locus(num, den)
    margins = compute_margins(num, den)
    assert len(locus.crossing_gains) == 1
    assert_allclose(locus.crossing_gains[0], margins.gain_margin, rtol=1e-9)
    assert_allclose(locus.crossing_frequencies[0], margins.phase_crossover_frequency, rtol=1e-7)


def test_root_locus_starts_at_poles_and_solves_the_characteristic_equation():
    num, den = LOOPS["rlocus-example"]
    locus = compute_root_locus(num, den)
    assert_allclose(np.sort_complex(locus.loci[0]), np.sort_complex(np.roots(den)), rtol=1e-12)
    k = locus.gains[300]
    for root in locus.loci[300]:
        assert abs(np.polyval(den, root) + k * np.polyval(num, root)) < 1e-8 * max(1.0, abs(root)) ** 2 * k
    # branches are continuous: no jump bigger than a small fraction of the plotted extent
    jumps = np.abs(np.diff(locus.loci, axis=0))
    assert jumps.max() < 0.2 * np.abs(locus.loci).max()


def test_pole_zero_map_of_manual_problem_1():
    result = compute_pole_zero_map([6, 18, 12], [2, 10, 16, 12])
    assert_allclose(np.sort_complex(result.poles), np.sort_complex([-3, -1 + 1j, -1 - 1j]), atol=1e-12)
    assert_allclose(np.sort_complex(result.zeros), [-2, -1], atol=1e-12)
    assert_allclose([result.gain, result.dc_gain], [3.0, 1.0], rtol=1e-12)
    assert result.stable


def test_impulse_response_of_a_second_order_system_is_analytic():
    wn, zeta = 2.0, 0.3
    response = simulate_response([wn**2], [1, 2 * zeta * wn, wn**2], InputKind.IMPULSE, duration=15.0, n_points=3001)
    wd = wn * math.sqrt(1 - zeta**2)
    expected = wn**2 / wd * np.exp(-zeta * wn * response.time) * np.sin(wd * response.time)
    assert_allclose(response.output, expected, atol=1e-9)
    assert response.impulse_weight_at_zero == 0.0


def test_step_response_of_a_first_order_lag_is_analytic():
    response = simulate_response([1], [2.0, 1.0], "step", duration=10.0, n_points=1001)
    assert_allclose(response.output, 1 - np.exp(-response.time / 2.0), atol=1e-12)
    assert_allclose(response.final_value, 1 - math.exp(-5.0), atol=1e-12)


def test_finite_doublet_is_exact_even_when_the_width_is_not_on_the_grid():
    width = 0.7
    response = simulate_response([1], [1, 1], InputKind.DOUBLET, duration=8.0, n_points=1001, doublet_width=width,
                                 amplitude=2.0)
    t = response.time

    def step(shift):
        return np.where(t >= shift, 1 - np.exp(-(t - shift)), 0.0)

    expected = 2.0 * (step(0) - 2 * step(width) + step(2 * width))
    assert_allclose(response.output, expected, atol=1e-12)
    assert response.doublet_width == width


def test_ideal_doublet_is_the_derivative_of_the_impulse_response():
    # G = 1/(s^2 + s + 1): h(t) = e^{-t/2} sin(wd t)/wd, doublet = h'(t)
    wd = math.sqrt(3) / 2
    response = simulate_response([1], [1, 1, 1], InputKind.IDEAL_DOUBLET, duration=12.0, n_points=2401)
    t = response.time
    expected = np.exp(-t / 2) * (np.cos(wd * t) - 0.5 * np.sin(wd * t) / wd)
    assert_allclose(response.output, expected, atol=1e-9)


def test_ideal_doublet_reports_the_dirac_it_leaves_out():
    response = simulate_response([-1.2, 0.5], [1, 3, 5], InputKind.IDEAL_DOUBLET)
    assert_allclose(response.impulse_weight_at_zero, -1.2, rtol=1e-12)


def test_closed_loop_of_unit_servo():
    num, den = close_loop([1], [1, 2, 1, 0])
    assert_allclose(num, [1])
    assert_allclose(den, [1, 2, 1, 1])


def test_frequency_response_matches_python_control():
    num, den = LOOPS["bode-problem-1"]
    result = compute_frequency_response(num, den)
    response = control.frequency_response(control.tf(num, den), result.omega)
    assert_allclose(result.magnitude_db, 20 * np.log10(response.magnitude), rtol=1e-9, atol=1e-9)
    # phases equal modulo 360 deg
    difference = np.mod(result.phase_deg - np.degrees(response.phase) + 180.0, 360.0) - 180.0
    assert_allclose(difference, 0.0, atol=1e-7)


@pytest.mark.parametrize("num, den, message", [
    pytest.param([1, 2, 3], [1, 2], "improper", id="improper"),
    pytest.param([1], [0, 0], "identically zero", id="zero-den"),
    pytest.param([], [1, 2], "at least one", id="empty-num"),
    pytest.param([1], [1, float("inf")], "finite", id="inf"),
])
def test_bad_polynomials_are_analysis_errors(num, den, message):
    with pytest.raises(AnalysisError, match=message):
        simulate_response(num, den)


def test_unknown_input_names_the_choices():
    with pytest.raises(AnalysisError, match="ideal-doublet"):
        simulate_response([1], [1, 1], "sine")


def test_plots_write_png_files(tmp_path):
    num, den = LOOPS["rlocus-problem-2"]
    paths = [
        plot_bode(compute_frequency_response(num, den), tmp_path / "bode.png"),
        plot_root_locus(compute_root_locus(num, den), tmp_path / "rlocus.png"),
        plot_pole_zero_map(compute_pole_zero_map(num, den), tmp_path / "pz.png"),
        plot_time_responses([("step", simulate_response(num, den, "step"))], tmp_path / "step.png", "step"),
    ]
    for path in paths:
        assert path.read_bytes()[:8] == PNG_MAGIC
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bode.png", "pz.png", "rlocus.png", "step.png"]  # no temp files left
