"""A run's time histories on one page, in the panel layout of the textbook's simulation figures.

Row 1: control surfaces [deg] with throttle on a second axis. Row 2: Mach, alpha, q, gamma.
Row 3: p, r, beta, phi. Row 4: altitude and the ground track. Signals are found by their JSBSim
property names; angles and rates logged in radians are shown in degrees.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import blended_transform_factory

from sortie.io import atomic_write
from sortie.runner.record.trace_writer import TIME_COLUMN
from sortie.runner.viz.ground_track import (
    AIRSPEED_FPS,
    EAST_M,
    GAMMA_DEG,
    HEADING_DEG,
    NORTH_M,
    TrackSigner,
)

_DEG = math.degrees(1.0)
_FIGURE_SIZE_IN = (16.0, 12.0)
_DPI = 100

# Each signal: the JSBSim properties that can supply it, most preferred first, with the factor
# that converts the property's unit to the unit shown.
ELEVATOR_SOURCES = (("fcs/elevator-pos-deg", 1.0), ("fcs/elevator-pos-rad", _DEG))
AILERON_SOURCES = (("fcs/aileron-pos-deg", 1.0), ("fcs/aileron-pos-rad", _DEG), ("fcs/left-aileron-pos-deg", 1.0))
RUDDER_SOURCES = (("fcs/rudder-pos-deg", 1.0), ("fcs/rudder-pos-rad", _DEG))
THROTTLE_SOURCES = (("fcs/throttle-cmd-norm", 1.0),)

# (key, panel title, y label, sources, grid row, first column, last column + 1)
MIN_GAMMA_SPEED_FPS = 10.0  # the flight-path angle is drawn only above this true airspeed
TIME_PANELS = (
    ("mach", "Mach number", "Mach [-]", (("velocities/mach", 1.0),), 1, 0, 1),
    ("alpha", "angle of attack", "alpha [deg]", (("aero/alpha-deg", 1.0), ("aero/alpha-rad", _DEG)), 1, 1, 2),
    ("q", "pitch rate", "q [deg/s]", (("velocities/q-rad_sec", _DEG),), 1, 2, 3),
    ("gamma", "flight-path angle", "gamma [deg]",
     (("flight-path/gamma-deg", 1.0), ("flight-path/gamma-rad", _DEG)), 1, 3, 4),
    ("p", "roll rate", "p [deg/s]", (("velocities/p-rad_sec", _DEG),), 2, 0, 1),
    ("r", "yaw rate", "r [deg/s]", (("velocities/r-rad_sec", _DEG),), 2, 1, 2),
    ("beta", "sideslip angle", "beta [deg]", (("aero/beta-deg", 1.0), ("aero/beta-rad", _DEG)), 2, 2, 3),
    ("phi", "bank angle", "phi [deg]", (("attitude/phi-deg", 1.0), ("attitude/phi-rad", _DEG)), 2, 3, 4),
    ("altitude", "altitude", "altitude [ft]", (("position/h-sl-ft", 1.0),), 3, 0, 2),
)


def plot_run(trace: pd.DataFrame, title: str, path: Path, events: Sequence[tuple[str, float]] = ()) -> Path:
    """Draw a run's time histories and ground track into one PNG file.

    Parameters
    ----------
    trace
        Time histories: a ``"time_s"`` column [s] and JSBSim properties as column names.
        Panels whose signals are missing say "not logged".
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
        ``trace`` has no ``"time_s"`` column.
    """
    path = Path(path)
    # A figure not registered with pyplot: no backend switch, no global state, nothing to leak.
    figure = Figure(figsize=_FIGURE_SIZE_IN, dpi=_DPI, layout="constrained")
    FigureCanvasAgg(figure)
    try:
        _draw_run(figure, trace, title, events)
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(path) as file:
            figure.savefig(file, format="png", dpi=_DPI)
    finally:
        figure.clear()
    return path


def _draw_run(figure: Figure, trace: pd.DataFrame, title: str, events: Sequence[tuple[str, float]]) -> dict[str, Axes]:
    """Draw the panels into ``figure``; the axes by panel key ("controls", "mach", ... "track")."""
    if TIME_COLUMN not in trace.columns:
        shown = ", ".join(map(str, trace.columns[:8])) + (", ..." if len(trace.columns) > 8 else "")
        raise ValueError(f"trace has no {TIME_COLUMN!r} column (columns: {shown or 'none'})")
    time_s = trace[TIME_COLUMN].to_numpy(dtype=np.float64)
    events = [(str(name), float(t)) for name, t in events if math.isfinite(float(t))]
    figure.suptitle(title)
    grid = figure.add_gridspec(4, 4, height_ratios=(1.2, 1.0, 1.0, 1.2))
    axes: dict[str, Axes] = {}

    controls = figure.add_subplot(grid[0, :])
    controls.xaxis.set_major_locator(MaxNLocator(nbins=6))  # shared: readable on the narrow panels
    axes["controls"] = controls
    _draw_controls(controls, trace, time_s)

    for key, panel_title, ylabel, sources, row, first, last in TIME_PANELS:
        ax = figure.add_subplot(grid[row, first:last], sharex=controls)
        axes[key] = ax
        ax.set_title(panel_title, fontsize="medium")
        ax.set_ylabel(ylabel)
        found = _signal(trace, sources)
        if found is None:
            _not_logged(ax, sources)
        else:
            values = found[1]
            if key == "gamma" and "velocities/vt-fps" in trace.columns:
                # undefined at rest (a take-off's start): not drawn below 10 ft/s
                values = np.where(trace["velocities/vt-fps"].to_numpy() < MIN_GAMMA_SPEED_FPS, np.nan, values)
            ax.plot(time_s, values, linewidth=1.0, label=found[0])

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


def _draw_controls(ax: Axes, trace: pd.DataFrame, time_s: np.ndarray) -> None:
    ax.set_title("control inputs", fontsize="medium")
    ax.set_ylabel("surface position [deg]")
    lines = []
    for name, sources in (("elevator", ELEVATOR_SOURCES), ("aileron", AILERON_SOURCES), ("rudder", RUDDER_SOURCES)):
        found = _signal(trace, sources)
        if found is not None:
            lines += ax.plot(time_s, found[1], linewidth=1.0, label=f"{name} ({found[0]})")
    throttle = _signal(trace, THROTTLE_SOURCES)
    if throttle is not None:
        twin = ax.twinx()
        twin.set_ylabel("throttle command [-]")
        lines += twin.plot(time_s, throttle[1], linewidth=1.0, color="0.3", linestyle="--",
                           label=f"throttle ({throttle[0]})")
    if lines:
        ax.legend(lines, [line.get_label() for line in lines], loc="upper right", fontsize="small")
    else:
        _not_logged(ax, ELEVATOR_SOURCES + AILERON_SOURCES + RUDDER_SOURCES + THROTTLE_SOURCES)


def _draw_track(ax: Axes, trace: pd.DataFrame, time_s: np.ndarray, events: list[tuple[str, float]]) -> None:
    ax.set_title("ground track", fontsize="medium")
    ax.set_xlabel("east of start [m]")
    ax.set_ylabel("north of start [m]")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    if NORTH_M not in trace.columns or EAST_M not in trace.columns:
        _not_logged(ax, ((NORTH_M, 1.0), (EAST_M, 1.0)))
        ax.set_xticks([])
        return
    north_m, east_m = signed_ground_track_m(trace, time_s)
    ax.plot(east_m, north_m, linewidth=1.0)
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


def signed_ground_track_m(trace: pd.DataFrame, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """North and east of the start [m]: JSBSim's unsigned distances signed by the direction of
    flight (:mod:`sortie.runner.viz.ground_track`) when airspeed and heading are logged."""
    north_m = trace[NORTH_M].to_numpy(dtype=np.float64)
    east_m = trace[EAST_M].to_numpy(dtype=np.float64)
    if AIRSPEED_FPS not in trace.columns or HEADING_DEG not in trace.columns:
        return north_m, east_m
    gamma = trace[GAMMA_DEG] if GAMMA_DEG in trace.columns else None
    return TrackSigner().signed(time_s, north_m, east_m, trace[AIRSPEED_FPS], trace[HEADING_DEG], gamma)


def _draw_events(ax: Axes, events: list[tuple[str, float]], label: bool) -> None:
    on_top = blended_transform_factory(ax.transData, ax.transAxes)
    for name, t in events:
        ax.axvline(t, color="0.4", linewidth=0.6, linestyle=":")
        if label:
            ax.text(t, 0.98, f" {name}", transform=on_top, rotation=90, va="top", ha="right",
                    fontsize="x-small", color="0.3")


def _signal(trace: pd.DataFrame, sources) -> tuple[str, np.ndarray] | None:
    """The first source property present in ``trace``, with its values in the unit shown."""
    for column, factor in sources:
        if column in trace.columns:
            return column, trace[column].to_numpy(dtype=np.float64) * factor
    return None


def _not_logged(ax: Axes, sources) -> None:
    wanted = "\n".join(column for column, _ in sources)
    ax.set_yticks([])
    ax.text(0.5, 0.5, f"not logged\n({wanted})", transform=ax.transAxes, ha="center", va="center",
            fontsize="x-small", color="0.4")
