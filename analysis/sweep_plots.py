"""The summary plot of a sweep's table: each numeric result against the swept parameters.

One parameter: each result against it (a panel per result). Two parameters: a heat map per
result when the cases form a grid, else a scatter coloured by the result. Cases without a value
(failed, or the result not identified) are left out. Takes the table only: no runner, no JSBSim.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from sortie.analysis.figures import new_figure, save_figure

_GRID = {"linewidth": 0.4, "alpha": 0.5}
_PANEL_IN = (4.0, 3.0)
_MAX_COLUMNS = 3


def plot_sweep_summary(table: pd.DataFrame, parameters: Sequence[str], results: Sequence[str], title: str,
                       path: Path | str) -> Path | None:
    """Write the summary PNG of a one- or two-parameter sweep to ``path``.

    Parameters
    ----------
    table
        One row per case; a column per parameter and per result.
    parameters
        The swept columns (key paths).
    results
        Candidate result columns; those that are not numeric or have no value are skipped.
    title
        The figure's title.
    path
        Where the PNG goes (written atomically).

    Returns
    -------
    Path or None
        ``path``, or None when there is nothing to plot (no numeric result, or more than two
        parameters).
    """
    parameters = list(parameters)
    numeric = [r for r in results if r in table.columns and pd.api.types.is_numeric_dtype(table[r])
               and table[r].notna().any()]
    if not numeric or not 1 <= len(parameters) <= 2:
        return None
    columns = min(_MAX_COLUMNS, len(numeric))
    rows = -(-len(numeric) // columns)
    figure = new_figure((_PANEL_IN[0] * columns, _PANEL_IN[1] * rows + 0.4))
    axes = figure.subplots(rows, columns, squeeze=False)
    for ax, result in zip(axes.flat, numeric):
        if len(parameters) == 1:
            _against_one(ax, table, parameters[0], result)
        else:
            _against_two(figure, ax, table, parameters[0], parameters[1], result)
    for ax in list(axes.flat)[len(numeric):]:
        ax.set_visible(False)
    failed = int((~table["status"].isin(("completed", "stopped"))).sum()) if "status" in table.columns else 0
    figure.suptitle(title + (f" ({failed} of {len(table)} cases failed)" if failed else f" ({len(table)} cases)"))
    return save_figure(figure, path)


def _axis_values(series: pd.Series) -> tuple[np.ndarray, list[str] | None]:
    """Numbers to plot a parameter at: its values, or positions of its categories."""
    if pd.api.types.is_numeric_dtype(series) and not pd.api.types.is_bool_dtype(series):
        return series.to_numpy(dtype=float), None
    labels = list(dict.fromkeys(str(v) for v in series))
    return np.array([labels.index(str(v)) for v in series], dtype=float), labels


def _against_one(ax, table: pd.DataFrame, parameter: str, result: str) -> None:
    x, labels = _axis_values(table[parameter])
    y = table[result].to_numpy(dtype=float)
    keep = np.isfinite(y)
    order = np.argsort(x[keep], kind="stable")
    ax.plot(x[keep][order], y[keep][order], "o-", markersize=4, linewidth=1.0)
    if labels:
        ax.set_xticks(range(len(labels)), labels)
    ax.set_xlabel(parameter)
    ax.set_ylabel(result)
    ax.grid(True, **_GRID)


def _against_two(figure, ax, table: pd.DataFrame, first: str, second: str, result: str) -> None:
    x, x_labels = _axis_values(table[first])
    y, y_labels = _axis_values(table[second])
    z = table[result].to_numpy(dtype=float)
    xs, ys = np.unique(x), np.unique(y)
    if len(xs) * len(ys) == len(table) and len(set(zip(x, y))) == len(table):  # a full grid: heat map
        grid = np.full((len(ys), len(xs)), np.nan)
        grid[np.searchsorted(ys, y), np.searchsorted(xs, x)] = z
        image = ax.pcolormesh(_edges(xs), _edges(ys), np.ma.masked_invalid(grid), shading="flat")
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                if np.isfinite(grid[i, j]):
                    ax.text(xv, yv, f"{grid[i, j]:.3g}", ha="center", va="center", fontsize=7, color="white")
    else:  # random draws: a scatter coloured by the result
        keep = np.isfinite(z)
        ax.scatter(x[~keep], y[~keep], marker="x", color="grey", label="no value")
        image = ax.scatter(x[keep], y[keep], c=z[keep], s=25)
    figure.colorbar(image, ax=ax, label=result)
    if x_labels:
        ax.set_xticks(range(len(x_labels)), x_labels)
    if y_labels:
        ax.set_yticks(range(len(y_labels)), y_labels)
    ax.set_xlabel(first)
    ax.set_ylabel(second)
    ax.set_title(result, fontsize=9)


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around sorted centres (unit width for a single centre)."""
    if len(centres) == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    middles = (centres[1:] + centres[:-1]) / 2
    return np.concatenate([[2 * centres[0] - middles[0]], middles, [2 * centres[-1] - middles[-1]]])


def plot_convergence(curves: Sequence, title: str, path: Path | str) -> Path | None:
    """Write the convergence PNG of a Monte Carlo sweep: for each result (a
    :class:`~sortie.analysis.monte_carlo.Convergence`), its mean and, with a limit, its exceedance
    probability against the number of cases, each with its confidence band. None without a curve."""
    panels = [(c, "mean", c.mean) for c in curves if len(c.cases)]
    panels += [(c, "P(beyond limit)", c.exceedance) for c in curves if c.exceedance is not None and len(c.cases)]
    if not panels:
        return None
    columns = min(len(panels), _MAX_COLUMNS)
    rows = -(-len(panels) // columns)
    figure = new_figure((_PANEL_IN[0] * columns, _PANEL_IN[1] * rows + 0.4))
    axes = figure.subplots(rows, columns, squeeze=False)
    for ax, (curve, what, values) in zip(axes.flat, panels):
        ax.fill_between(curve.cases, values[:, 1], values[:, 2], alpha=0.3, linewidth=0, label="interval")
        ax.plot(curve.cases, values[:, 0], linewidth=1.2, label="estimate")
        ax.set_xscale("log")
        ax.set_xlabel("cases")
        ax.set_title(f"{what}: {curve.result}", fontsize=9)
        ax.grid(True, **_GRID)
    axes.flat[0].legend(fontsize=8)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    figure.suptitle(title)
    return save_figure(figure, path)
