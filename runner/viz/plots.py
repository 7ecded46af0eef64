"""A run's time histories on one page, in the panel layout of the textbook's simulation figures.

Row 1: control surfaces [deg] with throttle on a second axis. Row 2: Mach, alpha, q, gamma.
Row 3: p, r, beta, phi. Row 4: altitude and the ground track. Signals are found by their JSBSim
property names; angles and rates logged in radians are shown in degrees.

Fast on purpose (the plot was the slowest part of a short run): fixed margins instead of a
layout engine (constrained layout measured every label of every panel twice, about half the
plot's time), titles at a fixed height, each line reduced to its envelope
(:mod:`sortie.runner.viz.decimation`: every peak kept), and the signals read one column at a time
from whatever holds them (a DataFrame, or :class:`~sortie.runner.record.trace_writer.TraceColumns`
over the run's file, so a long run is never in memory whole).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import blended_transform_factory

from sortie.analysis.figures import new_figure, save_figure
from sortie.runner.viz.decimation import envelope_indices, reduce_chunks
from sortie.runner.viz.ground_track import (
    AIRSPEED_FPS,
    EAST_M,
    GAMMA_DEG,
    HEADING_DEG,
    NORTH_M,
    TrackSigner,
)
from sortie.trace import TIME_COLUMN, find_signal, signal_columns

_FIGURE_SIZE_IN = (16.0, 12.0)
REDUCE_ABOVE_ROWS = 50_000  # a trace file longer than this is plotted from its envelope rows, read chunk by chunk
# Margins and gaps of the panel grid, in fractions of the figure (room for the tick labels, the
# y labels, the throttle's second axis and the titles at 16 x 12 in)
_GRID = {"left": 0.05, "right": 0.95, "bottom": 0.05, "top": 0.93, "hspace": 0.42, "wspace": 0.36}
_TITLE = {"fontsize": "medium", "y": 1.0, "pad": 4.0}  # a fixed y: matplotlib does not measure where to put it

# Signals are quantities of sortie.trace, drawn in the unit shown: the surfaces in degrees (on the
# controls panel, with the throttle command on a second axis).
SURFACES = ("elevator", "aileron", "rudder")
THROTTLE = ("throttle", "norm")

# (key: the quantity drawn, panel title, y label, its unit, grid row, first column, last column + 1)
MIN_GAMMA_SPEED_FPS = 10.0  # the flight-path angle is drawn only above this true airspeed
TIME_PANELS = (
    ("mach", "Mach number", "Mach [-]", None, 1, 0, 1),
    ("alpha", "angle of attack", "alpha [deg]", "deg", 1, 1, 2),
    ("q", "pitch rate", "q [deg/s]", "deg_sec", 1, 2, 3),
    ("gamma", "flight-path angle", "gamma [deg]", "deg", 1, 3, 4),
    ("p", "roll rate", "p [deg/s]", "deg_sec", 2, 0, 1),
    ("r", "yaw rate", "r [deg/s]", "deg_sec", 2, 1, 2),
    ("beta", "sideslip angle", "beta [deg]", "deg", 2, 2, 3),
    ("phi", "bank angle", "phi [deg]", "deg", 2, 3, 4),
    ("altitude", "altitude", "altitude [ft]", "ft", 3, 0, 2),
)


def plot_run(trace: Any, title: str, path: Path, events: Sequence[tuple[str, float]] = ()) -> Path:
    """Draw a run's time histories and ground track into one PNG file.

    Parameters
    ----------
    trace
        Time histories: a :data:`~sortie.trace.TIME_COLUMN` [s] and JSBSim properties as column names,
        a DataFrame or anything with ``columns`` and ``trace[name]`` (e.g. a
        :class:`~sortie.runner.record.trace_writer.TraceColumns`). Panels whose signals are missing
        say "not logged".
    title
        Figure title.
    path
        PNG file to write; written atomically (temporary file, then rename).
    events
        ``(name, time_s)`` pairs [s], drawn as labelled vertical lines.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        ``trace`` has no time column.
    """
    figure = new_figure(_FIGURE_SIZE_IN, layout=None)
    try:
        _draw_run(figure, trace, title, events)
    except BaseException:
        figure.clear()
        raise
    return save_figure(figure, path)


def plot_trace_file(path: Path, title: str, png_path: Path, events: Sequence[tuple[str, float]] = ()) -> Path:
    """:func:`plot_run` of a trace file, never holding the trace whole when it is long.

    A trace of more than :data:`REDUCE_ABOVE_ROWS` rows is read a chunk at a time; each chunk's
    ground track is signed (:class:`~sortie.runner.viz.ground_track.TrackSigner` carries on from
    the chunk before, as it does for a live stream) and the chunk reduced to the rows that keep
    every signal's envelope (:func:`~sortie.runner.viz.decimation.reduce_chunks`). Shorter traces
    are read a column at a time.
    """
    from sortie.runner.record.trace_writer import TraceColumns

    with TraceColumns(path) as source:
        if len(source) <= REDUCE_ABOVE_ROWS:
            return plot_run(source, title, png_path, events)
        trace = reduce_chunks(_signed_chunks(source), len(source))
    return plot_run(trace, title, png_path, events)


def _signed_chunks(source) -> Iterator[dict[str, np.ndarray]]:
    """The chunks of ``source`` with north and east signed, heading dropped (only signing needs it)."""
    signing = all(name in source.columns for name in (NORTH_M, EAST_M, AIRSPEED_FPS, HEADING_DEG))
    signer = TrackSigner()
    for chunk in source.chunks():
        if signing:
            chunk[NORTH_M], chunk[EAST_M] = signer.signed(chunk[TIME_COLUMN], chunk[NORTH_M], chunk[EAST_M],
                                                          chunk[AIRSPEED_FPS], chunk.pop(HEADING_DEG),
                                                          chunk.get(GAMMA_DEG))
        yield chunk


def _draw_run(figure: Figure, trace: Any, title: str, events: Sequence[tuple[str, float]]) -> dict[str, Axes]:
    """Draw the panels into ``figure``; the axes by panel key ("controls", "mach", ... "track")."""
    if TIME_COLUMN not in trace.columns:
        shown = ", ".join(map(str, trace.columns[:8])) + (", ..." if len(trace.columns) > 8 else "")
        raise ValueError(f"trace has no {TIME_COLUMN!r} column (columns: {shown or 'none'})")
    time_s = _values(trace, TIME_COLUMN)
    events = [(str(name), float(t)) for name, t in events if math.isfinite(float(t))]
    figure.suptitle(title)
    grid = figure.add_gridspec(4, 4, height_ratios=(1.2, 1.0, 1.0, 1.2), **_GRID)
    axes: dict[str, Axes] = {}

    controls = figure.add_subplot(grid[0, :])
    controls.xaxis.set_major_locator(MaxNLocator(nbins=6))  # shared: readable on the narrow panels
    axes["controls"] = controls
    _draw_controls(controls, trace, time_s)

    for key, panel_title, ylabel, unit, row, first, last in TIME_PANELS:
        ax = figure.add_subplot(grid[row, first:last], sharex=controls)
        axes[key] = ax
        ax.set_title(panel_title, **_TITLE)
        ax.set_ylabel(ylabel)
        found = _signal(trace, key, unit)
        if found is None:
            _not_logged(ax, signal_columns(key, unit))
        else:
            values = found[1]
            if key == "gamma" and "velocities/vt-fps" in trace.columns:
                # undefined at rest (a take-off's start): not drawn below 10 ft/s
                values = np.where(_values(trace, "velocities/vt-fps") < MIN_GAMMA_SPEED_FPS, np.nan, values)
            _plot_history(ax, time_s, values, linewidth=1.0, label=found[0])
            del values, found  # one column in memory at a time

    for key, ax in axes.items():
        ax.set_xlabel("time [s]")
        ax.grid(True, linewidth=0.4, alpha=0.5)
        _draw_events(ax, events, label=key == "controls")
    finite_time = time_s[np.isfinite(time_s)]
    if finite_time.size and finite_time.max() > finite_time.min():
        controls.set_xlim(finite_time.min(), finite_time.max())

    track = figure.add_subplot(grid[3, 2:])
    axes["track"] = track
    _draw_track(track, trace, time_s, events)
    return axes


def _draw_controls(ax: Axes, trace: Any, time_s: np.ndarray) -> None:
    ax.set_title("control inputs", **_TITLE)
    ax.set_ylabel("surface position [deg]")
    lines = []
    for name in SURFACES:
        found = _signal(trace, name, "deg")
        if found is not None:
            lines += _plot_history(ax, time_s, found[1], linewidth=1.0, label=f"{name} ({found[0]})")
    throttle = _signal(trace, *THROTTLE)
    if throttle is not None:
        twin = ax.twinx()
        twin.set_ylabel("throttle command [-]")
        lines += _plot_history(twin, time_s, throttle[1], linewidth=1.0, color="0.3", linestyle="--",
                               label=f"throttle ({throttle[0]})")
    if lines:
        ax.legend(lines, [line.get_label() for line in lines], loc="upper right", fontsize="small")
    else:
        _not_logged(ax, [c for name in SURFACES for c in signal_columns(name, "deg")] + list(signal_columns(*THROTTLE)))


def _draw_track(ax: Axes, trace: Any, time_s: np.ndarray, events: list[tuple[str, float]]) -> None:
    ax.set_title("ground track", **_TITLE)
    ax.set_xlabel("east of start [m]")
    ax.set_ylabel("north of start [m]")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    if NORTH_M not in trace.columns or EAST_M not in trace.columns:
        _not_logged(ax, (NORTH_M, EAST_M))
        ax.set_xticks([])
        return
    north_m, east_m = signed_ground_track_m(trace, time_s)
    drawn = envelope_indices(east_m, north_m)
    ax.plot(east_m[drawn], north_m[drawn], linewidth=1.0)
    if east_m.size:
        ax.plot(east_m[:1], north_m[:1], marker="o", linestyle="none", color="k", label="start")
    ax.set_aspect("equal", adjustable="datalim")
    ordered = np.all(np.diff(time_s) > 0)
    if ordered and time_s.size > 1:
        for name, t in events:
            if time_s[0] <= t <= time_s[-1]:
                x, y = np.interp(t, time_s, east_m), np.interp(t, time_s, north_m)
                ax.plot([x], [y], marker="|", color="0.4", markersize=8)
                ax.annotate(name, (x, y), textcoords="offset points", xytext=(3, 3), fontsize="x-small")


def signed_ground_track_m(trace: Any, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """North and east of the start [m]: JSBSim's unsigned distances signed by the direction of
    flight (:mod:`sortie.runner.viz.ground_track`) when airspeed and heading are logged."""
    north_m = _values(trace, NORTH_M)
    east_m = _values(trace, EAST_M)
    if AIRSPEED_FPS not in trace.columns or HEADING_DEG not in trace.columns:
        return north_m, east_m
    gamma = _values(trace, GAMMA_DEG) if GAMMA_DEG in trace.columns else None
    return TrackSigner().signed(time_s, north_m, east_m, _values(trace, AIRSPEED_FPS), _values(trace, HEADING_DEG), gamma)


def _draw_events(ax: Axes, events: list[tuple[str, float]], label: bool) -> None:
    on_top = blended_transform_factory(ax.transData, ax.transAxes)
    for name, t in events:
        ax.axvline(t, color="0.4", linewidth=0.6, linestyle=":")
        if label:
            ax.text(t, 0.98, f" {name}", transform=on_top, rotation=90, va="top", ha="right",
                    fontsize="x-small", color="0.3")


def _signal(trace: Any, quantity: str, unit: str | None) -> tuple[str, np.ndarray] | None:
    """The column that supplies ``quantity`` and its values in ``unit``, or None (sortie.trace)."""
    found = find_signal(trace.columns, quantity, unit)
    if found is None:
        return None
    values = _values(trace, found.column)
    return found.column, values * found.factor if found.factor != 1 else values


def _values(trace: Any, name: str) -> np.ndarray:
    """Column ``name`` of ``trace`` as float64 values."""
    return np.asarray(trace[name], dtype=np.float64)


def _plot_history(ax: Axes, time_s: np.ndarray, values: np.ndarray, **style) -> list:
    """Draw ``values`` against time, reduced to its envelope (every peak kept)."""
    drawn = envelope_indices(values)
    return ax.plot(time_s[drawn], values[drawn], **style)


def _not_logged(ax: Axes, columns: Sequence[str]) -> None:
    wanted = "\n".join(columns)
    ax.set_yticks([])
    ax.text(0.5, 0.5, f"not logged\n({wanted})", transform=ax.transAxes, ha="center", va="center",
            fontsize="x-small", color="0.4")
