"""The plot of one signal checked against its reference: overlay, and difference within the tolerance band.

Takes an :class:`~sortie.analysis.regression.AlignedSignal` only: no runner, no JSBSim.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sortie.analysis.figures import new_figure, save_figure
from sortie.analysis.regression import AlignedSignal


def plot_signal_regression(aligned: AlignedSignal, path: Path | str, title: str = "") -> Path:
    """Overlay (reference and obtained) and difference with the tolerance band, as one PNG."""
    figure = new_figure((9.0, 6.0))
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    top.plot(aligned.time_s, aligned.reference, color="0.3", linewidth=1.6, label="reference")
    top.plot(aligned.time_s, aligned.obtained, color="tab:red", linewidth=0.9, linestyle="--", label="obtained")
    top.set_ylabel(aligned.signal)
    top.legend(loc="best")
    top.set_title(title or aligned.signal)
    bottom.plot(aligned.time_s, aligned.error, color="tab:red", linewidth=0.9, label="obtained - reference")
    bottom.fill_between(aligned.time_s, -aligned.allowed, aligned.allowed, color="tab:green", alpha=0.25,
                        label="tolerance")
    exceeding = np.abs(aligned.error) > aligned.allowed
    if exceeding.any():
        first = aligned.time_s[np.argmax(exceeding)]
        for axes in (top, bottom):
            axes.axvline(first, color="tab:orange", linewidth=0.8, linestyle=":")
    bottom.set_xlabel("time [s]")
    bottom.set_ylabel("difference")
    bottom.legend(loc="best")
    for axes in (top, bottom):
        axes.grid(linewidth=0.4, alpha=0.5)
    return save_figure(figure, path)
