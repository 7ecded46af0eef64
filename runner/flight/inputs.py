"""Test-input shapes: the offset a scenario input adds to its target property at a given time."""

from __future__ import annotations

import bisect
import math

from sortie.runner.scenario.model import InputSignal

_TWO_PI = 2.0 * math.pi


def input_offset(signal: InputSignal, t_since_start_s: float) -> float:
    """The input's value at ``t_since_start_s`` [s] after it starts, in ``signal.unit``.

    The value is relative to trim and before any degree-to-normalised conversion; it is 0 before
    the start (negative time). Called once per integration step for each active input, so it
    uses plain ``math`` only.

    Shapes (A = amplitude, T = duration):

    - pulse: A for 0 <= t < T, then 0.
    - step: A from t = 0, until T when T is finite, then 0.
    - doublet: +A for T/2, -A for T/2, then 0.
    - 3211: unit width w = T/7: +A for 3w, -A for 2w, +A for w, -A for w, then 0.
    - ramp: from 0 to A linearly over T, then held at A.
    - sine: A sin(2 pi f t) for t < T, then 0.
    - chirp: A sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T))) for t < T, then 0 (frequency f0 -> f1 linearly).
    - piecewise: 0 before the first breakpoint, linear between breakpoints, held after the last.
    """
    t = t_since_start_s
    if t < 0.0:
        return 0.0
    shape = signal.shape
    amplitude = signal.amplitude
    duration = signal.duration_s
    if shape == "piecewise":
        return _piecewise(signal.times_s, signal.values, t)
    if shape == "ramp":
        return amplitude if t >= duration else amplitude * t / duration
    if t >= duration:
        return 0.0
    if shape == "pulse" or shape == "step":
        return amplitude
    if shape == "doublet":
        return amplitude if t < 0.5 * duration else -amplitude
    if shape == "3211":
        units = 7.0 * t / duration  # time in unit widths
        if units < 3.0:
            return amplitude
        if units < 5.0:
            return -amplitude
        if units < 6.0:
            return amplitude
        return -amplitude
    if shape == "sine":
        return amplitude * math.sin(_TWO_PI * signal.frequency_hz * t)
    if shape == "chirp":
        f0 = signal.start_frequency_hz
        f1 = signal.end_frequency_hz
        return amplitude * math.sin(_TWO_PI * (f0 * t + (f1 - f0) * t * t / (2.0 * duration)))
    raise ValueError(f"input {signal.name!r}: unknown shape {shape!r}")


def chirp_frequency_hz(signal: InputSignal, t_since_start_s: float) -> float:
    """Instantaneous frequency [Hz] of a chirp at ``t_since_start_s`` [s] (clamped to its sweep)."""
    fraction = min(max(t_since_start_s / signal.duration_s, 0.0), 1.0)
    return signal.start_frequency_hz + (signal.end_frequency_hz - signal.start_frequency_hz) * fraction


def _piecewise(times_s: tuple[float, ...], values: tuple[float, ...], t: float) -> float:
    if t < times_s[0]:
        return 0.0
    if t >= times_s[-1]:
        return values[-1]
    i = bisect.bisect_right(times_s, t)  # times_s[i - 1] <= t < times_s[i]
    t0, t1 = times_s[i - 1], times_s[i]
    v0 = values[i - 1]
    return v0 + (values[i] - v0) * (t - t0) / (t1 - t0)
