"""Does the fitted model describe the data? Residual tests of an output-error fit.

Klein & Morelli (*Aircraft System Identification*, ch. 5–6): residuals of an adequate model are
white and uncorrelated with the inputs; a model that misses a path from an input to an output
leaves residuals that follow the input. The statistics here are normalised correlations, so
the 95 % band of white residuals is ±1.96/√N.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LAGS = 50  # correlation lags examined [samples]
WHITE_BAND = 1.96  # the 95 % band of a white sequence's correlations is +-WHITE_BAND / sqrt(N)
# A residual whose cross-correlation with an input exceeds this has a missing input path: the
# shipped open-loop and augmented cases stay below 0.35 (most below 0.2); the 737 aileron pulse fitted
# with the yaw damper's rudder motion as an input reaches 0.9.
INPUT_CORRELATION_LIMIT = 0.5
POOR_FIT_FRACTION = 0.95  # an output whose fit explains less of its variance than this is poorly fitted (a note)
UNFIT_FRACTION = 0.90  # below this the model does not describe the output: every mode of the fit is flagged


@dataclass(frozen=True)
class ResidualTests:
    """Per output: whiteness and correlation with the inputs of the fit's residual."""

    white_band: float  # WHITE_BAND / sqrt(N): white residuals' correlations stay inside it (95 %)
    autocorrelation_outside: dict[str, float]  # share of lags 1..LAGS outside the band (about 0.05 if white)
    autocorrelation_max: dict[str, float]  # largest |autocorrelation| at lags 1..LAGS
    input_correlation_max: dict[str, float]  # largest |cross-correlation| with any input, lags -LAGS..LAGS
    input_correlation_with: dict[str, str]  # the input it is largest with

    @property
    def white(self) -> bool:
        return all(share <= 0.1 for share in self.autocorrelation_outside.values())

    def input_paths_missing(self) -> list[str]:
        """Outputs whose residual follows an input (beyond :data:`INPUT_CORRELATION_LIMIT`)."""
        return [name for name, value in self.input_correlation_max.items() if value > INPUT_CORRELATION_LIMIT]


def residual_tests(residual: np.ndarray, u: np.ndarray, outputs: tuple[str, ...], inputs: tuple[str, ...]) -> ResidualTests:
    """Whiteness and input cross-correlation of residuals (samples x outputs) against inputs (samples x inputs)."""
    n = len(residual)
    band = WHITE_BAND / np.sqrt(n)
    lags = min(LAGS, n - 1)
    outside, largest, with_input, which = {}, {}, {}, {}
    inputs_centred = u - u.mean(axis=0)
    for j, name in enumerate(outputs):
        r = residual[:, j] - residual[:, j].mean()
        auto = _correlation(r, r, lags)[lags + 1:]
        outside[name] = float(np.mean(np.abs(auto) > band))
        largest[name] = float(np.max(np.abs(auto))) if len(auto) else 0.0
        best, best_input = 0.0, ""
        for k, input_name in enumerate(inputs):
            cross = np.max(np.abs(_correlation(r, inputs_centred[:, k], lags)))
            if cross > best:
                best, best_input = float(cross), input_name
        with_input[name], which[name] = best, best_input
    return ResidualTests(float(band), outside, largest, with_input, which)


def _correlation(x: np.ndarray, y: np.ndarray, lags: int) -> np.ndarray:
    """Normalised cross-correlation sum_t x_t y_(t+lag) / (N std_x std_y) for lag -lags..lags, by FFT."""
    n = len(x)
    scale = n * np.std(x) * np.std(y)
    if scale == 0:
        return np.zeros(2 * lags + 1)
    size = 1 << int(np.ceil(np.log2(2 * n)))
    full = np.fft.irfft(np.conj(np.fft.rfft(x, size)) * np.fft.rfft(y, size), size)
    return np.r_[full[-lags:], full[: lags + 1]] / scale if lags else full[:1] / scale
