"""Single-input single-output transfer functions: time responses, poles and zeros, root locus,
frequency response and stability margins, on python-control.

A transfer function is given as numerator and denominator coefficients, highest power of s
first (MATLAB's ``tf(num, den)``). Every function checks its input and raises
:class:`~sortie.errors.AnalysisError` for a bad one.

Input signals (:class:`InputKind`):

- ``impulse``: unit impulse δ(t) (Laplace transform 1).
- ``step``: unit step.
- ``ramp``: unit ramp t.
- ``doublet``: a finite doublet of two rectangular pulses, +amplitude for ``doublet_width``
  seconds then −amplitude for as long (``control.forced_response``).
- ``ideal-doublet``: the lab manual's doublet, the derivative of the unit impulse, whose
  Laplace transform is s: the impulse response of s·G(s). When s·G(s) is biproper the response
  has a Dirac at t = 0 of weight lim s→∞ s·G(s); it cannot be sampled and is left out (as
  MATLAB's ``impulse`` and python-control's ``impulse_response`` leave it out) and its weight is
  reported as ``impulse_weight_at_zero``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import numpy as np
from scipy.optimize import brentq, linear_sum_assignment

from sortie.analysis.input_kinds import InputKind
from sortie.errors import AnalysisError
from sortie.io import json_complex, json_number


def _complex_list(values) -> list[dict[str, float | None]]:
    return [json_complex(v) for v in values]


def check_polynomials(num: Sequence[float], den: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator as float arrays without leading zeros, checked.

    Raises
    ------
    AnalysisError
        Empty or non-finite coefficients, a zero denominator or numerator, or an improper
        transfer function (numerator of higher degree than the denominator).
    """
    arrays = []
    for name, values in (("numerator", num), ("denominator", den)):
        try:
            array = np.atleast_1d(np.asarray(values, dtype=np.float64))
        except (TypeError, ValueError) as exc:
            raise AnalysisError(f"{name} coefficients must be numbers, got {values!r}") from exc
        if array.ndim != 1 or array.size == 0:
            raise AnalysisError(f"{name} needs at least one coefficient, got {values!r}")
        if not np.all(np.isfinite(array)):
            raise AnalysisError(f"{name} coefficients must be finite, got {array.tolist()}")
        nonzero = np.flatnonzero(array)
        if nonzero.size == 0:
            raise AnalysisError(f"{name} is identically zero: {array.tolist()}")
        arrays.append(array[nonzero[0]:])
    num_a, den_a = arrays
    if num_a.size > den_a.size:
        raise AnalysisError(
            f"improper transfer function: numerator degree {num_a.size - 1} > denominator degree "
            f"{den_a.size - 1} (num {num_a.tolist()}, den {den_a.tolist()})")
    return num_a, den_a


def make_transfer_function(num: Sequence[float], den: Sequence[float]) -> control.TransferFunction:
    """``control.tf(num, den)`` after :func:`check_polynomials`."""
    num_a, den_a = check_polynomials(num, den)
    return control.tf(num_a, den_a)


def _poles(num_a, den_a) -> np.ndarray:
    return np.roots(den_a) if den_a.size > 1 else np.zeros(0, dtype=complex)


def default_duration(den: Sequence[float]) -> float:
    """A simulation length [s] that shows the slowest mode settle: 7/σ for the slowest decay
    rate σ [1/s] (e^−7 < 0.1 %), at least 3 periods of the slowest oscillation; 20 s if no pole
    decays."""
    poles = np.roots(np.asarray(den, dtype=float))
    decaying = [-p.real for p in poles if p.real < -1e-12 * max(1.0, abs(p))]
    if len(decaying) < len(poles) or not decaying:
        periods = [2 * math.pi / abs(p.imag) for p in poles if abs(p.imag) > 1e-12]
        return max([20.0] + [3 * T for T in periods])
    duration = 7.0 / min(decaying)
    periods = [2 * math.pi / abs(p.imag) for p in poles if abs(p.imag) > 1e-12]
    return max([duration] + [3 * T for T in periods])


def _time_grid(den_a: np.ndarray, duration: float | None, n_points: int | None) -> np.ndarray:
    if duration is None:
        duration = default_duration(den_a)
    if not (math.isfinite(duration) and duration > 0):
        raise AnalysisError(f"duration must be a positive number of seconds, got {duration}")
    if n_points is None:
        fastest = max([abs(p) for p in _poles(None, den_a)] + [1e-9])
        n_points = int(np.clip(duration * fastest / 0.02, 2001, 200001))  # ~300 samples per 2π/|p|
    if n_points < 2:
        raise AnalysisError(f"n_points must be at least 2, got {n_points}")
    return np.linspace(0.0, float(duration), int(n_points))


@dataclass(frozen=True)
class TimeResponse:
    """A transfer function's response to one input signal.

    Attributes
    ----------
    input_kind
        Which input.
    num, den
        The transfer function, highest power first.
    time
        Sample times [s].
    input
        The input signal at ``time`` (impulses: empty, they cannot be sampled).
    output
        The output at ``time`` (in the output's unit per unit input).
    peak_abs
        max |output| over the samples.
    time_of_peak
        Time of ``peak_abs`` [s].
    final_value
        Output at the last sample.
    impulse_weight_at_zero
        Weight of a Dirac at t = 0 that the sampled output leaves out (nonzero only for an
        impulse or ideal doublet into a biproper system).
    doublet_width
        Width of each pulse of a finite doublet [s]; 0 for other inputs.
    amplitude
        Input amplitude (unit impulse, step, ramp slope or doublet pulse height).
    """

    input_kind: InputKind
    num: tuple[float, ...]
    den: tuple[float, ...]
    time: np.ndarray = field(repr=False)
    input: np.ndarray = field(repr=False)
    output: np.ndarray = field(repr=False)
    peak_abs: float
    time_of_peak: float
    final_value: float
    impulse_weight_at_zero: float = 0.0
    doublet_width: float = 0.0
    amplitude: float = 1.0

    def to_dict(self, history: bool = False) -> dict:
        result = {
            "input": self.input_kind.value,
            "num": list(self.num),
            "den": list(self.den),
            "amplitude": self.amplitude,
            "doublet_width": self.doublet_width,
            "duration": float(self.time[-1]),
            "n_points": int(self.time.size),
            "peak_abs": self.peak_abs,
            "time_of_peak": self.time_of_peak,
            "final_value": self.final_value,
            "impulse_weight_at_zero": self.impulse_weight_at_zero,
        }
        if history:
            result["time"] = self.time.tolist()
            result["output"] = self.output.tolist()
        return result


def simulate_response(num: Sequence[float], den: Sequence[float],
                      input_kind: InputKind | str = InputKind.STEP, *, duration: float | None = None,
                      n_points: int | None = None, amplitude: float = 1.0,
                      doublet_width: float = 1.0) -> TimeResponse:
    """Response of num/den to an impulse, step, ramp or doublet from rest.

    Parameters
    ----------
    num, den
        Transfer function coefficients, highest power of s first.
    input_kind
        An :class:`InputKind` or its value (``"impulse"``, ``"step"``, ``"ramp"``,
        ``"doublet"``, ``"ideal-doublet"``).
    duration
        Simulated time [s]; default :func:`default_duration`.
    n_points
        Number of samples, first at t = 0 and last at ``duration``.
    amplitude
        Scale of the input (impulse weight, step height, ramp slope [1/s], doublet pulse height).
    doublet_width
        Width of each of the doublet's two pulses [s] (``doublet`` only).

    Returns
    -------
    TimeResponse

    Raises
    ------
    AnalysisError
        Bad polynomials, unknown input kind, or a non-positive duration or doublet width.
    """
    kind = _input_kind(input_kind)
    num_a, den_a = check_polynomials(num, den)
    if not math.isfinite(amplitude):
        raise AnalysisError(f"amplitude must be finite, got {amplitude}")
    if kind is InputKind.DOUBLET and not (math.isfinite(doublet_width) and doublet_width > 0):
        raise AnalysisError(f"doublet width must be a positive number of seconds, got {doublet_width}")
    if kind is InputKind.DOUBLET and duration is None:
        duration = default_duration(den_a) + 2 * doublet_width
    time = _time_grid(den_a, duration, n_points)
    weight = 0.0
    u = np.zeros(0)
    if kind in (InputKind.IMPULSE, InputKind.IDEAL_DOUBLET):
        sim_num = np.polymul(num_a, [1.0, 0.0]) if kind is InputKind.IDEAL_DOUBLET else num_a
        sim_num, _ = check_polynomials(sim_num, den_a)
        if sim_num.size == den_a.size:
            weight = amplitude * sim_num[0] / den_a[0]
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="System has direct feedthrough")
            output = control.impulse_response(control.tf(sim_num, den_a), time).outputs * amplitude
    else:
        system = control.tf(num_a, den_a)
        if kind is InputKind.STEP:
            u = np.full_like(time, amplitude)
        elif kind is InputKind.RAMP:
            u = amplitude * time
        if kind is InputKind.DOUBLET:
            time, u, output = _doublet_response(system, time, doublet_width, amplitude)
        else:  # forced_response is exact for inputs linear between samples
            output = control.forced_response(system, time, u).outputs
    output = np.asarray(output, dtype=np.float64).reshape(-1)
    peak = int(np.argmax(np.abs(output)))
    return TimeResponse(
        input_kind=kind, num=tuple(num_a.tolist()), den=tuple(den_a.tolist()), time=time, input=u, output=output,
        peak_abs=float(abs(output[peak])), time_of_peak=float(time[peak]), final_value=float(output[-1]),
        impulse_weight_at_zero=float(weight), doublet_width=float(doublet_width) if kind is InputKind.DOUBLET else 0.0,
        amplitude=float(amplitude),
    )


def _doublet_response(system, time: np.ndarray, width: float, amplitude: float):
    """Response to +amplitude on [0, width), −amplitude on [width, 2·width), 0 after.

    By superposition of step responses, y(t) = A·(y₁(t) − 2 y₁(t − w) + y₁(t − 2w)), on a grid
    whose step divides the width: exact at every sample. (Feeding the pulses to forced_response
    would interpolate each edge linearly over one sample, an error of order the sample interval
    times the impulse response's peak.)
    """
    step_count = max(1, math.ceil(width / (time[1] - time[0]) - 1e-9))
    dt = width / step_count
    time = np.arange(int(round(time[-1] / dt)) + 1) * dt
    unit = np.asarray(control.forced_response(system, time, np.ones_like(time)).outputs, dtype=float).reshape(-1)
    output = unit.copy()
    output[step_count:] -= 2.0 * unit[:-step_count] if step_count < unit.size else 0.0
    output[2 * step_count:] += unit[:-2 * step_count] if 2 * step_count < unit.size else 0.0
    u = np.where(time < width, amplitude, np.where(time < 2 * width, -amplitude, 0.0))
    return time, u, amplitude * output


def _input_kind(value: InputKind | str) -> InputKind:
    if isinstance(value, InputKind):
        return value
    try:
        return InputKind(value)
    except ValueError:
        choices = ", ".join(k.value for k in InputKind)
        raise AnalysisError(f"unknown input {value!r} (choices: {choices})") from None


@dataclass(frozen=True)
class PoleZeroMap:
    """Poles and zeros of num/den.

    Attributes
    ----------
    poles, zeros
        [1/s], from python-control (``poles()``, ``zeros()``).
    gain
        k = b0/a0, the ratio of the leading coefficients.
    dc_gain
        G(0); infinite for a pole at the origin.
    stable
        Every pole in the open left half-plane.
    """

    num: tuple[float, ...]
    den: tuple[float, ...]
    poles: tuple[complex, ...]
    zeros: tuple[complex, ...]
    gain: float
    dc_gain: float
    stable: bool

    def to_dict(self) -> dict:
        return {"num": list(self.num), "den": list(self.den), "poles": _complex_list(self.poles),
                "zeros": _complex_list(self.zeros), "gain": self.gain, "dc_gain": json_number(self.dc_gain),
                "stable": self.stable}


def compute_pole_zero_map(num: Sequence[float], den: Sequence[float]) -> PoleZeroMap:
    """Poles, zeros, leading gain and DC gain of num/den (python-control's own computation)."""
    num_a, den_a = check_polynomials(num, den)
    system = control.tf(num_a, den_a)
    poles = np.asarray(system.poles(), dtype=complex)
    zeros = np.asarray(system.zeros(), dtype=complex)
    dc = math.inf if den_a[-1] == 0.0 else float(num_a[-1] / den_a[-1])
    return PoleZeroMap(
        num=tuple(num_a.tolist()), den=tuple(den_a.tolist()),
        poles=tuple(complex(p) for p in poles), zeros=tuple(complex(z) for z in zeros),
        gain=float(num_a[0] / den_a[0]), dc_gain=dc, stable=bool(np.all(poles.real < 0)),
    )


@dataclass(frozen=True)
class Margins:
    """Gain and phase margins of the loop num/den under unity negative feedback.

    Attributes
    ----------
    gain_margin
        Factor by which the loop gain can grow before instability [-] (infinite: never).
    gain_margin_db
        20 log10(gain_margin) [dB].
    phase_margin_deg
        Phase margin [deg] (infinite: |G| never crosses 1).
    stability_margin
        Minimum distance of G(jω) from −1 [-].
    phase_crossover_frequency
        ω where the phase crosses −180° (gives the gain margin) [rad/s]; NaN if none.
    gain_crossover_frequency
        ω where |G| = 1 (gives the phase margin) [rad/s]; NaN if none.
    stability_margin_frequency
        ω of the stability margin [rad/s].
    """

    gain_margin: float
    gain_margin_db: float
    phase_margin_deg: float
    stability_margin: float
    phase_crossover_frequency: float
    gain_crossover_frequency: float
    stability_margin_frequency: float

    def to_dict(self) -> dict:
        return {name: json_number(getattr(self, name)) for name in self.__dataclass_fields__}


def compute_margins(num: Sequence[float], den: Sequence[float]) -> Margins:
    """Stability margins of num/den, from ``control.stability_margins``."""
    system = make_transfer_function(num, den)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # python-control warns on marginally stable loops
        gm, pm, sm, wpc, wgc, wms = (float(v) for v in control.stability_margins(system))
    gm_db = 20.0 * math.log10(gm) if gm > 0 and math.isfinite(gm) else (math.inf if gm == math.inf else math.nan)
    return Margins(gain_margin=gm, gain_margin_db=gm_db, phase_margin_deg=pm, stability_margin=sm,
                   phase_crossover_frequency=wpc, gain_crossover_frequency=wgc, stability_margin_frequency=wms)


@dataclass(frozen=True)
class FrequencyResponse:
    """Bode data of num/den with its margins.

    Attributes
    ----------
    omega
        Frequencies [rad/s].
    magnitude_db
        20 log10 |G(jω)| [dB].
    phase_deg
        arg G(jω), unwrapped, starting within (−360°, 0°] for a stable-looking plot [deg].
    margins
        :class:`Margins`.
    """

    num: tuple[float, ...]
    den: tuple[float, ...]
    omega: np.ndarray = field(repr=False)
    magnitude_db: np.ndarray = field(repr=False)
    phase_deg: np.ndarray = field(repr=False)
    margins: Margins

    def to_dict(self, history: bool = False) -> dict:
        result = {"num": list(self.num), "den": list(self.den), "margins": self.margins.to_dict(),
                  "omega_range": [float(self.omega[0]), float(self.omega[-1])]}
        if history:
            result.update(omega=self.omega.tolist(), magnitude_db=self.magnitude_db.tolist(),
                          phase_deg=self.phase_deg.tolist())
        return result


def compute_frequency_response(num: Sequence[float], den: Sequence[float],
                               omega: Sequence[float] | None = None, n_points: int = 1000) -> FrequencyResponse:
    """|G(jω)| and arg G(jω) over a log-spaced grid covering the poles, zeros and crossovers.

    Parameters
    ----------
    num, den
        Transfer function coefficients, highest power of s first.
    omega
        Frequencies [rad/s] (positive); default: two decades either side of the poles and zeros.
    n_points
        Grid size when ``omega`` is not given.
    """
    num_a, den_a = check_polynomials(num, den)
    margins = compute_margins(num_a, den_a)
    if omega is None:
        corners = [abs(r) for r in np.concatenate([_poles(num_a, den_a), np.roots(num_a) if num_a.size > 1 else []])]
        corners += [w for w in (margins.gain_crossover_frequency, margins.phase_crossover_frequency)
                    if math.isfinite(w) and w > 0]
        corners = [c for c in corners if c > 0] or [1.0]
        low = math.floor(math.log10(min(corners))) - 2
        high = math.ceil(math.log10(max(corners))) + 2
        omega_a = np.logspace(low, high, n_points)
    else:
        omega_a = np.asarray(omega, dtype=float)
        if omega_a.ndim != 1 or omega_a.size < 2 or np.any(omega_a <= 0) or not np.all(np.isfinite(omega_a)):
            raise AnalysisError("omega must be at least two positive finite frequencies [rad/s]")
    s = 1j * omega_a
    values = np.polyval(num_a, s) / np.polyval(den_a, s)
    with np.errstate(divide="ignore"):
        magnitude_db = 20.0 * np.log10(np.abs(values))
    phase = np.degrees(np.unwrap(np.angle(values)))
    phase -= 360.0 * math.ceil(phase[0] / 360.0 - 1e-9) if phase[0] > 0 else 0.0  # start in (−360, 0]
    return FrequencyResponse(num=tuple(num_a.tolist()), den=tuple(den_a.tolist()), omega=omega_a,
                             magnitude_db=magnitude_db, phase_deg=phase, margins=margins)


@dataclass(frozen=True)
class RootLocus:
    """Closed-loop poles of 1 + k·num/den = 0 over gains k ≥ 0.

    Attributes
    ----------
    gains
        k, ascending, first 0 [-].
    loci
        Closed-loop poles, one row per gain, columns tracked continuously along the branches [1/s].
    open_loop_poles, open_loop_zeros
        Start and (finite) end points of the branches [1/s].
    crossing_gains
        Gains where a branch crosses the imaginary axis [-] (refined by root finding).
    crossing_frequencies
        |Im λ| of the crossing poles [rad/s].
    """

    num: tuple[float, ...]
    den: tuple[float, ...]
    gains: np.ndarray = field(repr=False)
    loci: np.ndarray = field(repr=False)
    open_loop_poles: tuple[complex, ...]
    open_loop_zeros: tuple[complex, ...]
    crossing_gains: tuple[float, ...]
    crossing_frequencies: tuple[float, ...]

    def to_dict(self, history: bool = False) -> dict:
        result = {"num": list(self.num), "den": list(self.den),
                  "gain_range": [float(self.gains[0]), float(self.gains[-1])],
                  "open_loop_poles": _complex_list(self.open_loop_poles),
                  "open_loop_zeros": _complex_list(self.open_loop_zeros),
                  "crossing_gains": list(self.crossing_gains),
                  "crossing_frequencies": list(self.crossing_frequencies)}
        if history:
            result["gains"] = self.gains.tolist()
            result["loci"] = [_complex_list(row) for row in self.loci]
        return result


def _closed_loop_roots(num_a: np.ndarray, den_a: np.ndarray, gain: float) -> np.ndarray:
    padded = np.concatenate([np.zeros(den_a.size - num_a.size), num_a])
    return np.roots(den_a + gain * padded)


def compute_root_locus(num: Sequence[float], den: Sequence[float],
                       gains: Sequence[float] | None = None, n_gains: int = 600) -> RootLocus:
    """Root locus of the loop num/den: roots of den(s) + k·num(s) for k ≥ 0.

    Parameters
    ----------
    num, den
        Open-loop transfer function, highest power of s first.
    gains
        Gains k ≥ 0 [-]; default 0 and ``n_gains`` log-spaced gains over eight decades around
        the gain that moves the poles by about their own size.
    """
    num_a, den_a = check_polynomials(num, den)
    if den_a.size < 2:
        raise AnalysisError(f"a root locus needs at least one pole; den = {den_a.tolist()}")
    if gains is None:
        sizes = [abs(r) for r in np.concatenate([np.roots(den_a), np.roots(num_a) if num_a.size > 1 else []])]
        scale = max([1.0] + sizes)
        reference = abs(den_a[0] / num_a[0]) * scale ** (den_a.size - num_a.size)
        gains_a = np.concatenate([[0.0], reference * np.logspace(-4, 4, n_gains)])
    else:
        gains_a = np.sort(np.asarray(gains, dtype=float))
        if gains_a.ndim != 1 or gains_a.size < 2 or np.any(gains_a < 0) or not np.all(np.isfinite(gains_a)):
            raise AnalysisError("gains must be at least two finite values k >= 0")
    loci = np.empty((gains_a.size, den_a.size - 1), dtype=complex)
    loci[0] = _closed_loop_roots(num_a, den_a, gains_a[0])
    for i, k in enumerate(gains_a[1:], start=1):
        roots = _closed_loop_roots(num_a, den_a, k)
        cost = np.abs(loci[i - 1][:, None] - roots[None, :])
        _, order = linear_sum_assignment(cost)
        loci[i] = roots[order]
    crossings = _imaginary_axis_crossings(num_a, den_a, gains_a)
    return RootLocus(
        num=tuple(num_a.tolist()), den=tuple(den_a.tolist()), gains=gains_a, loci=loci,
        open_loop_poles=tuple(complex(p) for p in np.roots(den_a)),
        open_loop_zeros=tuple(complex(z) for z in (np.roots(num_a) if num_a.size > 1 else [])),
        crossing_gains=tuple(k for k, _ in crossings), crossing_frequencies=tuple(w for _, w in crossings),
    )


def _imaginary_axis_crossings(num_a, den_a, gains_a) -> list[tuple[float, float]]:
    """(gain, frequency) where the rightmost closed-loop pole crosses Re λ = 0."""
    def rightmost(k: float) -> float:
        return float(np.max(_closed_loop_roots(num_a, den_a, k).real))

    values = np.array([rightmost(k) for k in gains_a])
    crossings = []
    for i in np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0):
        k = brentq(rightmost, gains_a[i], gains_a[i + 1], xtol=1e-14, rtol=1e-13, maxiter=200)
        roots = _closed_loop_roots(num_a, den_a, k)
        crossings.append((float(k), float(abs(roots[np.argmax(roots.real)].imag))))
    return crossings


def close_loop(num: Sequence[float], den: Sequence[float], gain: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Closed loop k·G/(1 + k·G) of G = num/den under unity negative feedback, as (num, den):
    k·num / (den + k·num), with no pole-zero cancellation."""
    num_a, den_a = check_polynomials(num, den)
    if not math.isfinite(gain):
        raise AnalysisError(f"loop gain must be finite, got {gain}")
    padded = np.concatenate([np.zeros(den_a.size - num_a.size), num_a])
    return gain * num_a, den_a + gain * padded
