"""Frequency responses of measured outputs to an input, with coherence, from a logged sweep.

Windowed spectral estimates (Welch's averaged, overlapped, Hann-windowed periodograms, as
``scipy.signal.csd`` and ``welch`` compute them; Tischler & Remple, *Aircraft and Rotorcraft
System Identification*, ch. 7): the H1 estimate H = G_uy / G_uu and the coherence
|G_uy|^2 / (G_uu G_yy). Short windows average more segments (less random error) but resolve
only high frequencies; long ones reach low frequencies with fewer averages and less leakage.
The composite takes, at each frequency, the longest window whose estimate's random error
sqrt(1 - coherence) / (|coherence| sqrt(2 n_d)), n_d averages (Bendat & Piersol), is within
:data:`RANDOM_ERROR_LIMIT`; where none is, the window of the smallest random error (a simple
form of CIFER's composite window). Picking the highest coherence instead would favour the long
windows, whose few averages bias the coherence up. A coherence below 0.6 marks a point as not usable (MIL-STD-1797A's and Tischler's rule).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

COHERENCE_USABLE = 0.6
POINTS_PER_DECADE = 40
WINDOW_FRACTIONS = (0.5, 0.25, 0.125, 0.0625)  # window lengths, as fractions of the record
MIN_SEGMENT_PERIODS = 5.0  # a window resolves frequencies whose period fits this many times (fewer: too few averages, coherence biased high)
RANDOM_ERROR_LIMIT = 0.1  # relative random error of a gain estimate that is good enough
INPUT_BAND = 0.01  # the band is where the input's autospectrum is above this share of its peak
WINDOW = ("tukey", 0.25)  # flat over most of the window: a Hann taper weights a sweep's input and the ringing it leaves unequally


@dataclass(frozen=True)
class FrequencyResponse:
    """One output's response to one input at log-spaced frequencies."""

    input: str
    output: str
    omega_rad_s: np.ndarray
    response: np.ndarray  # complex, output unit per input unit
    coherence: np.ndarray
    window_s: np.ndarray  # the window each point's estimate came from

    @property
    def gain_db(self) -> np.ndarray:
        return 20.0 * np.log10(np.abs(self.response))

    @property
    def phase_deg(self) -> np.ndarray:
        return np.degrees(np.unwrap(np.angle(self.response)))

    @property
    def usable(self) -> np.ndarray:
        return self.coherence >= COHERENCE_USABLE

    def to_dict(self) -> dict:
        return {"input": self.input, "output": self.output, "omega_rad_s": self.omega_rad_s.tolist(),
                "gain_db": self.gain_db.tolist(), "phase_deg": self.phase_deg.tolist(),
                "coherence": self.coherence.tolist(), "window_s": self.window_s.tolist()}


def input_band_rad_s(u: np.ndarray, dt: float) -> tuple[float, float]:
    """The band [rad/s] where the input carries power (its autospectrum above :data:`INPUT_BAND` of the peak)."""
    nperseg = min(len(u), max(16, int(len(u) * WINDOW_FRACTIONS[0])))
    f, p = signal.welch(u, fs=1.0 / dt, nperseg=nperseg, detrend="linear", window=WINDOW)
    above = np.flatnonzero(p[1:] >= INPUT_BAND * p[1:].max()) + 1
    return 2 * np.pi * float(f[above[0]]), 2 * np.pi * float(f[above[-1]])


def frequency_responses(u: np.ndarray, outputs: dict[str, np.ndarray], dt: float, input_name: str,
                        band_rad_s: tuple[float, float] | None = None) -> list[FrequencyResponse]:
    """Composite-window frequency responses of each output to the input ``u`` (uniform samples ``dt`` apart).

    Parameters
    ----------
    u
        The input, one value per sample.
    outputs
        Output name -> values (same samples).
    dt
        Sample interval [s].
    input_name
        Names the input in the results.
    band_rad_s
        Frequencies to estimate at; default :func:`input_band_rad_s`, cut to what the longest
        window resolves and to 0.8 of the Nyquist frequency.
    """
    n = len(u)
    fs = 1.0 / dt
    low, high = band_rad_s or input_band_rad_s(u, dt)
    longest = int(WINDOW_FRACTIONS[0] * n) * dt
    low = max(low, 2 * np.pi * MIN_SEGMENT_PERIODS / longest)
    high = min(high, 0.8 * np.pi * fs)
    omega = np.geomspace(low, high, max(2, int(POINTS_PER_DECADE * np.log10(high / low)) + 1))
    spectra = []
    for fraction in WINDOW_FRACTIONS:
        nperseg = int(fraction * n)
        if nperseg < 16:
            continue
        f, puu = signal.welch(u, fs=fs, nperseg=nperseg, detrend="linear", window=WINDOW)
        averages = (n - nperseg) // (nperseg // 2) + 1  # Welch's default 50 % overlap
        spectra.append((nperseg * dt, 2 * np.pi * f, puu, nperseg, averages))
    results = []
    for name, y in outputs.items():
        best_error = np.full(len(omega), np.inf)
        best_coherence = np.zeros(len(omega))
        best_response = np.zeros(len(omega), dtype=complex)
        best_window = np.zeros(len(omega))
        for window_s, w, puu, nperseg, averages in spectra:
            _, puy = signal.csd(u, y, fs=fs, nperseg=nperseg, detrend="linear", window=WINDOW)
            _, pyy = signal.welch(y, fs=fs, nperseg=nperseg, detrend="linear", window=WINDOW)
            with np.errstate(invalid="ignore", divide="ignore"):
                h = puy / puu
                coherence = np.abs(puy) ** 2 / (puu * pyy)
            resolved = omega >= (1 - 1e-9) * 2 * np.pi * MIN_SEGMENT_PERIODS / window_s
            coh = np.clip(np.interp(omega, w, np.nan_to_num(coherence, nan=0.0)), 1e-12, 1.0)
            error = np.where(resolved, np.sqrt(1.0 - coh) / (np.sqrt(2.0 * averages) * np.sqrt(coh)), np.inf)
            # windows come longest first: a shorter one replaces a good-enough longer one never
            better = (error < best_error) & (best_error > RANDOM_ERROR_LIMIT)
            # interpolate gain and phase (not real and imaginary parts) between the window's bins
            gain = np.interp(np.log(omega), np.log(np.maximum(w, 1e-12)), np.log(np.abs(np.nan_to_num(h)) + 1e-300))
            phase = np.interp(omega, w, np.unwrap(np.angle(np.nan_to_num(h))))
            best_response = np.where(better, np.exp(gain + 1j * phase), best_response)
            best_coherence = np.where(better, coh, best_coherence)
            best_error = np.where(better, error, best_error)
            best_window = np.where(better, window_s, best_window)
        results.append(FrequencyResponse(input_name, name, omega, best_response, np.clip(best_coherence, 0.0, 1.0),
                                         best_window))
    return results


def state_space_response(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray,
                         omega_rad_s: np.ndarray) -> np.ndarray:
    """C (j omega I - A)^-1 B + D at each frequency, for one input column and one output row: shape (len(omega),)."""
    identity = np.eye(a.shape[0])
    return np.array([(c @ np.linalg.solve(1j * w * identity - a, b) + d).item() for w in omega_rad_s])
