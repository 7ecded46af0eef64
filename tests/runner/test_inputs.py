"""Input shapes against hand-computed values."""

from __future__ import annotations

import math

import pytest
from numpy.testing import assert_allclose

from sortie.runner.flight.inputs import chirp_frequency_hz, input_offset
from sortie.runner.scenario.model import InputSignal


def make_signal(shape: str, amplitude: float = 2.0, duration_s: float = 4.0, **kwargs) -> InputSignal:
    return InputSignal(
        name=f"test-{shape}", target="fcs/elevator-cmd-norm", channel="elevator", shape=shape,
        amplitude=amplitude, unit="deg", start_s=0.0, start_on=None, duration_s=duration_s, **kwargs,
    )


@pytest.mark.parametrize(
    ("shape", "times_and_values"),
    [
        pytest.param("pulse", [(-0.1, 0.0), (0.0, 2.0), (3.99, 2.0), (4.0, 0.0), (10.0, 0.0)], id="pulse"),
        pytest.param("step", [(-1e-9, 0.0), (0.0, 2.0), (3.9, 2.0), (4.0, 0.0)], id="step-finite"),
        pytest.param("doublet", [(-0.5, 0.0), (0.0, 2.0), (1.99, 2.0), (2.0, -2.0), (3.99, -2.0), (4.0, 0.0)],
                     id="doublet"),
        pytest.param("ramp", [(-1.0, 0.0), (0.0, 0.0), (1.0, 0.5), (3.0, 1.5), (4.0, 2.0), (100.0, 2.0)],
                     id="ramp"),
    ],
)
def test_simple_shapes(shape: str, times_and_values: list[tuple[float, float]]) -> None:
    signal = make_signal(shape)
    for t, expected in times_and_values:
        assert input_offset(signal, t) == pytest.approx(expected, abs=1e-12), f"{shape} at t = {t}"


def test_step_without_duration_holds_for_ever() -> None:
    signal = make_signal("step", amplitude=-0.1, duration_s=math.inf)
    assert input_offset(signal, -0.01) == 0.0
    assert input_offset(signal, 0.0) == -0.1
    assert input_offset(signal, 1e6) == -0.1


def test_3211_timing() -> None:
    # 7 s long: unit width 1 s; +A 0-3, -A 3-5, +A 5-6, -A 6-7, then 0.
    signal = make_signal("3211", amplitude=1.5, duration_s=7.0)
    expected = {
        -0.01: 0.0, 0.0: 1.5, 2.99: 1.5, 3.0: -1.5, 4.99: -1.5, 5.0: 1.5, 5.99: 1.5,
        6.0: -1.5, 6.99: -1.5, 7.0: 0.0, 8.0: 0.0,
    }
    for t, value in expected.items():
        assert input_offset(signal, t) == value, f"3211 at t = {t}"


def test_3211_scales_with_duration() -> None:
    signal = make_signal("3211", amplitude=1.0, duration_s=3.5)  # unit width 0.5 s
    assert input_offset(signal, 1.49) == 1.0
    assert input_offset(signal, 1.51) == -1.0
    assert input_offset(signal, 2.51) == 1.0
    assert input_offset(signal, 3.01) == -1.0
    assert input_offset(signal, 3.5) == 0.0


def test_sine() -> None:
    signal = make_signal("sine", amplitude=3.0, duration_s=2.0, frequency_hz=0.5)
    assert input_offset(signal, -0.5) == 0.0
    assert input_offset(signal, 0.0) == pytest.approx(0.0, abs=1e-12)
    assert input_offset(signal, 0.5) == pytest.approx(3.0 * math.sin(math.pi / 2.0))  # peak at quarter period
    assert input_offset(signal, 1.5) == pytest.approx(-3.0)
    assert input_offset(signal, 1.0 / 6.0) == pytest.approx(3.0 * 0.5)  # sin(pi/6)
    assert input_offset(signal, 2.0) == 0.0


def test_chirp_values() -> None:
    signal = make_signal("chirp", amplitude=1.0, duration_s=10.0, start_frequency_hz=0.2, end_frequency_hz=1.2)
    # phase(t) = 2 pi (0.2 t + 0.05 t^2); at t = 5: 2 pi (1 + 1.25) = 4.5 pi -> sin = 1
    assert input_offset(signal, 5.0) == pytest.approx(1.0)
    # at t = 2: 2 pi (0.4 + 0.2) = 1.2 pi -> sin = -sin(0.2 pi)
    assert input_offset(signal, 2.0) == pytest.approx(-math.sin(0.2 * math.pi))
    assert input_offset(signal, -1.0) == 0.0
    assert input_offset(signal, 10.0) == 0.0


@pytest.mark.parametrize("t", [0.5, 2.5, 5.0, 7.5, 9.5])
def test_chirp_instantaneous_frequency(t: float) -> None:
    """The phase's time derivative / 2 pi sweeps linearly from f0 to f1."""
    f0, f1, duration = 0.1, 2.0, 10.0
    signal = make_signal("chirp", amplitude=1.0, duration_s=duration, start_frequency_hz=f0, end_frequency_hz=f1)
    expected_hz = f0 + (f1 - f0) * t / duration
    assert chirp_frequency_hz(signal, t) == pytest.approx(expected_hz)
    # The signal is sin(phase); the phase's derivative / 2 pi is the instantaneous frequency.
    h = 1e-5
    phase = lambda s: 2.0 * math.pi * (f0 * s + (f1 - f0) * s * s / (2.0 * duration))  # noqa: E731
    assert math.sin(phase(t)) == pytest.approx(input_offset(signal, t), abs=1e-12)
    measured_hz = (phase(t + h) - phase(t - h)) / (2.0 * h) / (2.0 * math.pi)
    assert measured_hz == pytest.approx(expected_hz, rel=1e-6)


def test_chirp_zero_crossings_get_closer() -> None:
    """Counted from the signal: half-periods near the end are shorter by the frequency ratio."""
    f0, f1, duration = 0.5, 2.0, 8.0
    signal = make_signal("chirp", amplitude=1.0, duration_s=duration, start_frequency_hz=f0, end_frequency_hz=f1)
    dt = 1e-4
    crossings = []
    previous = input_offset(signal, dt)
    for k in range(2, int(duration / dt)):
        value = input_offset(signal, k * dt)
        if previous < 0.0 <= value or previous > 0.0 >= value:
            crossings.append(k * dt)
        previous = value
    gaps = [b - a for a, b in zip(crossings, crossings[1:])]
    midpoints = [(a + b) / 2 for a, b in zip(crossings, crossings[1:])]
    for gap, mid in zip(gaps, midpoints):
        frequency_hz = 1.0 / (2.0 * gap)
        # tolerance: the crossing times are quantised to dt
        assert_allclose(frequency_hz, f0 + (f1 - f0) * mid / duration, rtol=2e-3)


def test_piecewise() -> None:
    signal = make_signal("piecewise", amplitude=0.0, duration_s=6.0,
                         times_s=(1.0, 2.0, 6.0), values=(0.5, 1.0, -1.0))
    expected = {
        -1.0: 0.0, 0.0: 0.0, 0.99: 0.0, 1.0: 0.5, 1.5: 0.75, 2.0: 1.0, 4.0: 0.0, 5.0: -0.5,
        6.0: -1.0, 50.0: -1.0,
    }
    for t, value in expected.items():
        assert input_offset(signal, t) == pytest.approx(value, abs=1e-12), f"piecewise at t = {t}"


def test_piecewise_single_point() -> None:
    signal = make_signal("piecewise", amplitude=0.0, duration_s=0.0, times_s=(0.0,), values=(0.3,))
    assert input_offset(signal, -0.1) == 0.0
    assert input_offset(signal, 0.0) == 0.3
    assert input_offset(signal, 9.0) == 0.3
