"""Plots of a trace against the sources of a multi-source reference (no runner, no JSBSim).

Sources that agree to a few parts in a million cannot be told apart on the signal's own scale,
so both plots show differences: per source ``source - obtained`` (the check's view), or every
history about the sources' mean (the report's view), with the band the sources span shaded.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from sortie.analysis.figures import new_figure, save_figure
from sortie.analysis.multi_source import SignalBand


def plot_signal_band(band: SignalBand, path: Path | str, title: str = "") -> Path:
    """One signal: obtained and sources (top), each source minus obtained with the widened band (bottom)."""
    figure = new_figure((9.0, 6.0))
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    for name, difference in band.differences.items():
        top.plot(band.time_s, band.obtained + difference, linewidth=1.0, label=name)
        bottom.plot(band.time_s, difference, linewidth=0.9, label=name)
    top.plot(band.time_s, band.obtained, color="black", linewidth=1.4, linestyle="--", label="obtained")
    top.set_ylabel(band.signal)
    top.set_title(title or band.signal)
    top.legend(loc="best", fontsize="small")
    bottom.fill_between(band.time_s, band.lower - band.allowed, band.upper + band.allowed, color="tab:green",
                        alpha=0.2, label="band + tolerance")
    bottom.axhline(0.0, color="black", linewidth=1.2, linestyle="--")
    bottom.set_xlabel("time [s]")
    bottom.set_ylabel("source - obtained")
    for axes in (top, bottom):
        axes.grid(linewidth=0.4, alpha=0.5)
    return save_figure(figure, path)


def plot_case_bands(bands: Sequence[SignalBand], path: Path | str, title: str = "",
                    labels: Sequence[str] | None = None, obtained_label: str = "sortie") -> Path:
    """One panel per signal: every source and the obtained trace about the sources' mean, the spread shaded."""
    columns = 3
    rows = -(-len(bands) // columns)
    figure = new_figure((3.3 * columns, 2.1 * rows + 0.5))
    axes_grid = np.atleast_2d(figure.subplots(rows, columns, sharex=True, squeeze=False))
    for index, axes in enumerate(axes_grid.flat):
        if index >= len(bands):
            axes.set_visible(False)
            continue
        band = bands[index]
        stacked = np.vstack(list(band.differences.values()))
        covered = ~np.all(np.isnan(stacked), axis=0)
        mean = np.full(len(band.time_s), np.nan)
        mean[covered] = np.nanmean(stacked[:, covered], axis=0)
        about = stacked - mean
        axes.fill_between(band.time_s, np.nanmin(np.where(covered, about, np.nan), axis=0),
                          np.nanmax(np.where(covered, about, np.nan), axis=0), color="0.8", label="sources' spread")
        for name, row in zip(band.differences, about):
            axes.plot(band.time_s, row, linewidth=0.7, alpha=0.8, label=name)
        axes.plot(band.time_s, -mean, color="black", linewidth=1.4, linestyle="--", label=obtained_label)
        axes.set_title(labels[index] if labels else band.signal, fontsize="small")
        axes.tick_params(labelsize="x-small")
        axes.grid(linewidth=0.4, alpha=0.5)
        if index // columns == rows - 1:
            axes.set_xlabel("time [s]")
    axes_grid.flat[0].legend(loc="best", fontsize="x-small")
    if title:
        figure.suptitle(f"{title}\n(each history minus the sources' mean)", fontsize="medium")
    return save_figure(figure, path)
