"""A run's time histories on one page, in the panel layout of the textbook's simulation figures.

Row 1: control surfaces [deg] (the throttle command on a second axis when it moves), and, when
the controls move over a short part of the run, the input's neighbourhood zoomed: the moving
surfaces and the body rates. Row 2: Mach, alpha, q, gamma. Row 3: p, r, beta, phi. Row 4:
altitude and the ground track. Signals are found by their JSBSim property names; angles and
rates logged in radians are shown in degrees, lengths in feet (the scenario's unit: every
scenario gives its altitude in feet).

Readable at a glance: a panel never spans less than its unit's :data:`MIN_SPAN` (so 1e-3 deg of
numerical noise is drawn flat, not as motion), the lateral panels say "no lateral motion" when
none of them moves by more than :data:`QUIET_FRACTION` of that span, legends sit above their
panels (never over a line), event labels inside their panel, and the ground track's limits
hug the track (equal scales on both axes unless the track is a nearly straight line).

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
from sortie.formatting import format_number
from sortie.runner.viz.decimation import ColumnTable, envelope_indices, reduce_chunks
from sortie.runner.viz.ground_track import (
    AIRSPEED_FPS,
    EAST_M,
    GAMMA_DEG,
    HEADING_DEG,
    NORTH_M,
    TrackSigner,
)
from sortie.trace import TIME_COLUMN, find_signal, signal_columns
from sortie.units import FT

_FIGURE_SIZE_IN = (16.0, 12.0)
REDUCE_ABOVE_ROWS = 50_000  # a trace file longer than this is plotted from its envelope rows, read chunk by chunk
# Margins and gaps of the panel grid, in fractions of the figure (room for the tick labels, the
# y labels, a second axis on the right and the titles at 16 x 12 in)
_GRID = {"left": 0.05, "right": 0.95, "bottom": 0.05, "top": 0.92, "hspace": 0.42, "wspace": 0.36}
_TITLE = {"fontsize": "medium", "y": 1.0, "pad": 4.0}  # a fixed y: matplotlib does not measure where to put it
# Legends above their panel's top right corner, outside the data; the panel's title moves left.
_LEGEND = {"loc": "lower right", "bbox_to_anchor": (1.0, 1.0), "borderaxespad": 0.1, "fontsize": "small",
           "frameon": False, "handlelength": 2.5, "columnspacing": 1.2}

# Signals are quantities of sortie.trace, drawn in the unit shown: the surfaces in degrees (on the
# controls panel, with the throttle command on a second axis when it moves).
SURFACES = ("elevator", "aileron", "rudder")
SURFACE_STYLES = {"elevator": {"color": "C0"}, "aileron": {"color": "C1", "linestyle": (0, (6, 3))},
                  "rudder": {"color": "C2", "linestyle": (0, (1.5, 1.5))}}  # two at the same value both show
THROTTLE = ("throttle", "norm")
RATES = (("p", "C3"), ("q", "C4"), ("r", "C5"))  # body rates on the zoomed panel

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
LATERAL = ("p", "r", "beta", "phi")
# The least span of a panel's y axis, by its unit: smaller motion (numerical noise, a
# longitudinal input's lateral residue) is drawn flat around its mean, at a readable scale.
MIN_SPAN = {"deg": 1.0, "deg_sec": 1.0, None: 0.01, "ft": 20.0}  # None: Mach [-]
UNIT_LABELS = {"deg": "deg", "deg_sec": "deg/s"}
QUIET_FRACTION = 0.05  # lateral signals all moving less than this fraction of MIN_SPAN: "no lateral motion"
# Where the controls move (their input), the zoomed panel's window: at least ZOOM_MIN_S long (a few
# periods of an aircraft's short-period, roll and Dutch-roll modes, O(1 s) each) and
# ZOOM_INPUT_LENGTHS times the input's length, from a tenth of the window before the input starts;
# no zoom when that window is more than ZOOM_MAX_FRACTION of the run (the whole run shows it).
ZOOM_MIN_S = 10.0
ZOOM_INPUT_LENGTHS = 5.0
ZOOM_MAX_FRACTION = 0.4
# A control "moves" when it departs from its first (trimmed) value by more than this [deg, -], and
# by more than MOVE_FRACTION of the largest such departure of the controls in its unit (a yaw
# damper's trickle after an aileron pulse is not the input)
MOVE_TOLERANCE = {"deg": 1e-3, "norm": 1e-4}
MOVE_FRACTION = 0.05
# The ground track keeps equal scales on both axes unless its narrow side is under
# TRACK_MIN_ASPECT of its long one (a straight line); then the narrow side spans
# TRACK_MIN_SPAN_FRACTION of the long one and the title says so.
TRACK_MIN_ASPECT = 0.5
TRACK_MIN_SPAN_FRACTION = 0.1
TRACK_MIN_SPAN_FT = 100.0
TICK_SPACING_IN = 0.8  # room for a tick label of six digits and a sign, on a panel narrowed to the track's shape
EVENT_MERGE_FRACTION = 0.012  # events closer than this fraction of their axis share one label
_EVENT_BOX = {"facecolor": "white", "alpha": 0.7, "edgecolor": "none", "pad": 0.5}  # readable over a line


def plot_run(trace: Any, title: str, path: Path, events: Sequence[tuple[str, float]] = (),
             window_trace: Any = None) -> Path:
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
    window_trace
        The rows of the input's neighbourhood (:func:`input_window_s`) at full resolution, when
        ``trace`` is a long run's envelope (no rows: no zoomed panel); None: found in ``trace``.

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
        _draw_run(figure, trace, title, events, window_trace)
    except BaseException:
        figure.clear()
        raise
    return save_figure(figure, path)


def plot_trace_file(path: Path, title: str, png_path: Path, events: Sequence[tuple[str, float]] = ()) -> Path:
    """:func:`plot_run` of a trace file, never holding the trace whole when it is long.

    A trace of more than :data:`REDUCE_ABOVE_ROWS` rows is read a chunk at a time; each chunk's
    ground track is signed (:class:`~sortie.runner.viz.ground_track.TrackSigner` carries on from
    the chunk before, as it does for a live stream) and the chunk reduced to the rows that keep
    every signal's envelope (:func:`~sortie.runner.viz.decimation.reduce_chunks`); the rows of the
    input's neighbourhood (found from the control columns, read one at a time) are kept whole for
    the zoomed panel. Shorter traces are read a column at a time.
    """
    from sortie.runner.record.trace_writer import TraceColumns

    with TraceColumns(path) as source:
        if len(source) <= REDUCE_ABOVE_ROWS:
            return plot_run(source, title, png_path, events)
        window = input_window_s(source)
        window_rows: list[dict[str, np.ndarray]] = []
        trace = reduce_chunks(_signed_chunks(source, window, window_rows), len(source))
    names = window_rows[0] if window_rows else [TIME_COLUMN]  # no rows: no zoomed panel
    window_trace = ColumnTable({name: np.concatenate([rows[name] for rows in window_rows] or [np.empty(0)])
                                for name in names})
    return plot_run(trace, title, png_path, events, window_trace)


def _signed_chunks(source, window: tuple[float, float] | None = None,
                   window_rows: list | None = None) -> Iterator[dict[str, np.ndarray]]:
    """The chunks of ``source`` with north and east signed, heading dropped (only signing needs it);
    the rows inside ``window`` [s] are also appended to ``window_rows``."""
    signing = all(name in source.columns for name in (NORTH_M, EAST_M, AIRSPEED_FPS, HEADING_DEG))
    signer = TrackSigner()
    for chunk in source.chunks():
        if signing:
            chunk[NORTH_M], chunk[EAST_M] = signer.signed(chunk[TIME_COLUMN], chunk[NORTH_M], chunk[EAST_M],
                                                          chunk[AIRSPEED_FPS], chunk.pop(HEADING_DEG),
                                                          chunk.get(GAMMA_DEG))
        if window is not None and window_rows is not None:
            inside = (chunk[TIME_COLUMN] >= window[0]) & (chunk[TIME_COLUMN] <= window[1])
            if inside.any():
                window_rows.append({name: values[inside] for name, values in chunk.items()})
        yield chunk


def input_window_s(trace: Any) -> tuple[float, float] | None:
    """The time window [s] of the zoomed panel around where the controls move, or None.

    A control (surface [deg] or throttle) moves from its first departure from its first value to
    its last departure from its final value, by more than :data:`MOVE_TOLERANCE` and more than
    :data:`MOVE_FRACTION` of the largest departure of the controls in its unit. The window
    starts a tenth of its length before the first control moves and lasts
    :data:`ZOOM_INPUT_LENGTHS` times the controls' moving time, at least :data:`ZOOM_MIN_S`;
    None when nothing moves or the window would cover more than :data:`ZOOM_MAX_FRACTION` of the run.
    """
    if TIME_COLUMN not in trace.columns:
        return None
    time_s = _values(trace, TIME_COLUMN)
    finite_time = time_s[np.isfinite(time_s)]
    if finite_time.size < 2:
        return None
    first_s, last_s = finite_time.min(), finite_time.max()
    controls = [(name, "deg") for name in SURFACES] + [THROTTLE]
    largest = dict.fromkeys(MOVE_TOLERANCE, 0.0)  # each column read twice, one at a time: a long run's stay small
    for quantity, unit in controls:
        found = _signal(trace, quantity, unit)
        if found is not None:
            largest[unit] = max(largest[unit], np.nanmax(np.abs(found[1] - found[1][0]), initial=0.0))
    starts, ends = [], []
    for quantity, unit in controls:
        found = _signal(trace, quantity, unit)
        if found is None:
            continue
        tolerance = max(MOVE_TOLERANCE[unit], MOVE_FRACTION * largest[unit])
        values = found[1]
        departed = np.abs(values - values[0]) > tolerance
        if departed.any():
            unsettled = (np.abs(values - values[-1]) > tolerance)[::-1]
            last = values.size - 1 - np.argmax(unsettled) if unsettled.any() else np.argmax(departed)
            starts.append(time_s[np.argmax(departed)])
            ends.append(time_s[min(last + 1, values.size - 1)])
    if not starts:
        return None
    start_s, end_s = min(starts), max(ends)
    length_s = max(ZOOM_INPUT_LENGTHS * (end_s - start_s), ZOOM_MIN_S)
    if length_s > ZOOM_MAX_FRACTION * (last_s - first_s):
        return None
    low_s = max(first_s, start_s - 0.1 * length_s)
    return float(low_s), float(min(last_s, low_s + length_s))


def _time_extent(rows: Any) -> tuple[float, float] | None:
    """The first and last time [s] of ``rows``, or None when they hold none."""
    time_s = _values(rows, TIME_COLUMN)
    time_s = time_s[np.isfinite(time_s)]
    return (float(time_s.min()), float(time_s.max())) if time_s.size > 1 else None


class _WindowRows:
    """The rows of ``trace`` inside a time window, looked up as a DataFrame's columns are."""

    def __init__(self, trace: Any, window: tuple[float, float]) -> None:
        time_s = _values(trace, TIME_COLUMN)
        self._trace, self._inside, self.columns = trace, (time_s >= window[0]) & (time_s <= window[1]), trace.columns

    def __getitem__(self, name: str) -> np.ndarray:
        return _values(self._trace, name)[self._inside]


def _draw_run(figure: Figure, trace: Any, title: str, events: Sequence[tuple[str, float]],
              window_trace: Any = None) -> dict[str, Axes]:
    """Draw the panels into ``figure``; the axes by panel key ("controls", "zoom" when the input
    is zoomed, "mach", ... "track"; the throttle's and the zoomed rates' second axes as
    "throttle" and "zoom rates")."""
    if TIME_COLUMN not in trace.columns:
        shown = ", ".join(map(str, trace.columns[:8])) + (", ..." if len(trace.columns) > 8 else "")
        raise ValueError(f"trace has no {TIME_COLUMN!r} column (columns: {shown or 'none'})")
    time_s = _values(trace, TIME_COLUMN)
    events = [(str(name), float(t)) for name, t in events if math.isfinite(float(t))]
    figure.suptitle(title)
    grid = figure.add_gridspec(4, 4, height_ratios=(1.2, 1.0, 1.0, 1.2), **_GRID)
    axes: dict[str, Axes] = {}

    window = input_window_s(trace) if window_trace is None else _time_extent(window_trace)
    controls = figure.add_subplot(grid[0, :3] if window else grid[0, :])
    controls.xaxis.set_major_locator(MaxNLocator(nbins=6))  # shared: readable on the narrow panels
    axes["controls"] = controls
    axes.update(_draw_controls(controls, trace, time_s))

    spans: dict[str, float] = {}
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
            if key == "gamma" and AIRSPEED_FPS in trace.columns:
                # undefined at rest (a take-off's start): not drawn below 10 ft/s
                values = np.where(_values(trace, AIRSPEED_FPS) < MIN_GAMMA_SPEED_FPS, np.nan, values)
            _plot_history(ax, time_s, values, linewidth=1.0, label=found[0])
            spans[key] = _set_min_span(ax, values, MIN_SPAN[unit])
            del values, found  # one column in memory at a time
    _mark_quiet_lateral(axes, spans)

    finite_time = time_s[np.isfinite(time_s)]
    if finite_time.size and finite_time.max() > finite_time.min():
        controls.set_xlim(finite_time.min(), finite_time.max())
    for key in ("controls",) + tuple(panel[0] for panel in TIME_PANELS):
        ax = axes[key]
        ax.set_xlabel("time [s]")
        ax.grid(True, linewidth=0.4, alpha=0.5)
        _draw_events(ax, events, label=key == "controls")

    if window:
        zoom = figure.add_subplot(grid[0, 3], sharey=controls)
        axes["zoom"] = zoom
        axes.update(_draw_zoom(zoom, window_trace if window_trace is not None else _WindowRows(trace, window),
                               window, events, axes.get("throttle")))

    track = figure.add_subplot(grid[3, 2:])
    axes["track"] = track
    _draw_track(track, trace, time_s, events)
    return axes


def _draw_controls(ax: Axes, trace: Any, time_s: np.ndarray) -> dict[str, Axes]:
    """The surfaces, and the throttle: on a second axis (returned as "throttle") when it moves,
    else named with its value in the legend."""
    ax.set_title("control inputs", loc="left", **_TITLE)
    ax.set_ylabel("surface position [deg]")
    lines, twins = [], {}
    for name in SURFACES:
        found = _signal(trace, name, "deg")
        if found is not None:
            lines += _plot_history(ax, time_s, found[1], linewidth=1.0, label=_label(name, found),
                                   **SURFACE_STYLES[name])
    throttle = _signal(trace, *THROTTLE)
    if throttle is not None:
        constant = _constant_value(throttle[1])
        if constant is None:
            twin = twins["throttle"] = ax.twinx()
            twin.set_ylabel("throttle command [-]")
            lines += _plot_history(twin, time_s, throttle[1], linewidth=1.0, color="0.3", linestyle="--",
                                   label=f"throttle ({throttle[0]})")
        else:  # one value: a legend entry, not an axis
            lines += ax.plot([], [], color="0.3", linestyle="--", label=_label("throttle", throttle))
    if lines:
        ax.legend(lines, [line.get_label() for line in lines], ncol=2, **_LEGEND)
    else:
        _not_logged(ax, [c for name in SURFACES for c in signal_columns(name, "deg")] + list(signal_columns(*THROTTLE)))
    return twins


def _label(name: str, found: tuple[str, np.ndarray]) -> str:
    """A control's legend entry: its column, and its value when it holds one throughout."""
    constant = _constant_value(found[1])
    held = "" if constant is None else f", held at {format_number(round(constant, 6) + 0.0, '.3g')}"
    return f"{name} ({found[0]}{held})"


def _constant_value(values: np.ndarray) -> float | None:
    """The one value ``values`` holds (NaN aside), or None when it changes (or there is none)."""
    finite = values[np.isfinite(values)]
    if finite.size == 0 or finite.max() != finite.min():
        return None
    return float(finite[0])


def _draw_zoom(ax: Axes, rows: Any, window: tuple[float, float], events: list[tuple[str, float]],
               throttle_axis: Axes | None) -> dict[str, Axes]:
    """The input's neighbourhood: the moving surfaces [deg] and throttle on the controls panel's
    scales (the throttle on an unlabelled axis sharing ``throttle_axis``'s limits) and the body
    rates [deg/s] on a second axis (returned as "zoom rates", and "zoom throttle")."""
    ax.tick_params(labelleft=False)  # the controls panel's scale, labelled there
    ax.set_xlabel("time [s], around the input")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.xaxis.set_major_locator(MaxNLocator(nbins=4))
    time_s = rows[TIME_COLUMN]
    lines = []
    for name in SURFACES:
        found = _signal(rows, name, "deg")
        if found is not None and _constant_value(found[1]) is None:
            lines += _plot_history(ax, time_s, found[1], linewidth=1.2, label=name, **SURFACE_STYLES[name])
    zoomed = {}
    throttle = _signal(rows, *THROTTLE) if throttle_axis is not None else None
    if throttle is not None:
        hidden = zoomed["zoom throttle"] = ax.twinx()
        hidden.sharey(throttle_axis)
        hidden.yaxis.set_visible(False)
        lines += _plot_history(hidden, time_s, throttle[1], linewidth=1.0, color="0.3", linestyle="--", label="throttle")
    rates = zoomed["zoom rates"] = ax.twinx()
    rates.set_ylabel("body rate [deg/s]")
    rate_values = []
    for name, color in RATES:
        found = _signal(rows, name, "deg_sec")
        if found is not None:
            lines += _plot_history(rates, time_s, found[1], linewidth=0.9, color=color, label=name)
            rate_values.append(found[1])
    if rate_values:
        _set_min_span(rates, np.concatenate(rate_values), MIN_SPAN["deg_sec"])
    ax.set_xlim(*window)
    _draw_events(ax, events, label=False)
    if lines:
        ax.legend(lines, [line.get_label() for line in lines], ncol=len(lines) if len(lines) <= 4 else 3,
                  **(_LEGEND | {"handlelength": 1.8, "columnspacing": 0.8}))  # the panel is narrow
    return zoomed


def _set_min_span(ax: Axes, values: np.ndarray, min_span: float) -> float:
    """Widen ``ax``'s y limits to ``min_span`` around the values' middle when they span less; the span."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return math.nan
    low, high = float(finite.min()), float(finite.max())
    if high - low < min_span:
        middle = 0.5 * (low + high)
        ax.set_ylim(middle - 0.55 * min_span, middle + 0.55 * min_span)  # the span and a 5 % margin each side
    return high - low


def _mark_quiet_lateral(axes: dict[str, Axes], spans: dict[str, float]) -> None:
    """Say "no lateral motion" on the lateral panels when every logged one moves less than
    :data:`QUIET_FRACTION` of its :data:`MIN_SPAN` (none logged: nothing said)."""
    logged = {key: spans[key] for key in LATERAL if key in spans}
    units = {panel[0]: panel[3] for panel in TIME_PANELS}
    if not logged or not all(span < QUIET_FRACTION * MIN_SPAN[units[key]] for key, span in logged.items()):
        return
    for key, span in logged.items():
        unit = UNIT_LABELS[units[key]]
        axes[key].text(0.5, 0.75, f"no lateral motion\n(peak to peak {span:.2g} {unit})", transform=axes[key].transAxes,
                       ha="center", va="center", fontsize="small", color="0.3")


def _draw_track(ax: Axes, trace: Any, time_s: np.ndarray, events: list[tuple[str, float]]) -> None:
    ax.set_title("ground track", **_TITLE)
    ax.set_xlabel("east of start [ft]")
    ax.set_ylabel("north of start [ft]")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    if NORTH_M not in trace.columns or EAST_M not in trace.columns:
        _not_logged(ax, (NORTH_M, EAST_M))
        ax.set_xticks([])
        return
    north_m, east_m = signed_ground_track_m(trace, time_s)
    north_ft, east_ft = north_m / FT, east_m / FT
    drawn = envelope_indices(east_ft, north_ft)
    ax.plot(east_ft[drawn], north_ft[drawn], linewidth=1.0)
    if east_ft.size:
        ax.plot(east_ft[:1], north_ft[:1], marker="o", linestyle="none", color="k", label="start")
    _fit_track(ax, east_ft, north_ft)
    ordered = np.all(np.diff(time_s) > 0)
    if ordered and time_s.size > 1:
        inside = [(name, t) for name, t in events if time_s[0] <= t <= time_s[-1]]
        points = [(name, np.interp(t, time_s, east_ft), np.interp(t, time_s, north_ft)) for name, t in inside]
        x_span, y_span = np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim())
        for names, x, y in _merge_close(points, x_span, y_span):
            ax.plot([x], [y], marker="|", color="0.4", markersize=8)
            ax.annotate(names, (x, y), textcoords="offset points", xytext=(3, 3), fontsize="x-small")


def _fit_track(ax: Axes, east_ft: np.ndarray, north_ft: np.ndarray) -> None:
    """Limits around the track: equal scales on both axes (the panel takes the track's shape)
    unless the track is so elongated (its narrow side under :data:`TRACK_MIN_ASPECT` of its long
    one) that the panel would be a sliver; then the narrow side spans
    :data:`TRACK_MIN_SPAN_FRACTION` of the long one and the title says the scales differ."""
    finite = np.isfinite(east_ft) & np.isfinite(north_ft)
    if not finite.any():
        return
    east, north = east_ft[finite], north_ft[finite]
    spans = [max(np.ptp(east), TRACK_MIN_SPAN_FT), max(np.ptp(north), TRACK_MIN_SPAN_FT)]
    middles = [0.5 * (east.min() + east.max()), 0.5 * (north.min() + north.max())]
    if min(spans) >= TRACK_MIN_ASPECT * max(spans):
        ax.set_aspect("equal", adjustable="box")
        box = ax.get_position()
        width_in = min(box.width * ax.figure.get_figwidth(), box.height * ax.figure.get_figheight() * spans[0] / spans[1])
        ax.xaxis.set_major_locator(MaxNLocator(nbins=max(2, round(width_in / TICK_SPACING_IN))))
    else:
        spans = [max(spans[0], TRACK_MIN_SPAN_FRACTION * spans[1]), max(spans[1], TRACK_MIN_SPAN_FRACTION * spans[0])]
        ax.set_title("ground track (the axes' scales differ)", **_TITLE)
    ax.set_xlim(middles[0] - 0.55 * spans[0], middles[0] + 0.55 * spans[0])
    ax.set_ylim(middles[1] - 0.55 * spans[1], middles[1] + 0.55 * spans[1])


def _merge_close(points: list[tuple[str, float, float]], x_span: float, y_span: float) -> list[tuple[str, float, float]]:
    """Events at (nearly) the same place share one label: "pickle, release: mk82"."""
    merged: list[tuple[str, float, float]] = []
    for name, x, y in points:
        if merged and abs(x - merged[-1][1]) <= EVENT_MERGE_FRACTION * x_span * 3 \
                and abs(y - merged[-1][2]) <= EVENT_MERGE_FRACTION * y_span * 3:
            merged[-1] = (f"{merged[-1][0]}, {name}", merged[-1][1], merged[-1][2])
        else:
            merged.append((name, x, y))
    return merged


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
    """Dotted vertical lines; with ``label``, names written down the line's right side inside the
    panel (its left side near the panel's right edge), events closer than
    :data:`EVENT_MERGE_FRACTION` of the time axis sharing one label."""
    on_top = blended_transform_factory(ax.transData, ax.transAxes)
    for _name, t in events:
        ax.axvline(t, color="0.4", linewidth=0.6, linestyle=":")
    if not label or not events:
        return
    low, high = ax.get_xlim()
    span = max(high - low, 1e-12)
    groups: list[tuple[list[str], float]] = []
    for name, t in sorted(events, key=lambda event: event[1]):
        if groups and t - groups[-1][1] <= EVENT_MERGE_FRACTION * span:
            groups[-1][0].append(name)
        else:
            groups.append(([name], t))
    for names, t in groups:
        near_right = (t - low) / span > 0.97
        ax.text(t, 0.97, ", ".join(names), transform=on_top, rotation=90, va="top",
                ha="right" if near_right else "left", fontsize="x-small", color="0.3", bbox=_EVENT_BOX)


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
