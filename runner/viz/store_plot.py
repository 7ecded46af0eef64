"""``stores.png``: the side view of a bomb run -- carrier and stores, the vacuum parabola, the target."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from sortie.analysis.ballistics import vacuum_trajectory
from sortie.analysis.figures import new_figure, save_figure
from sortie.runner.record.run_directory import STORES_DIR
from sortie.runner.record.trace_writer import read_trace
from sortie.units import FT

STORES_PLOT = "stores.png"
_NORTH_M = "position/distance-from-start-lat-mt"
_EAST_M = "position/distance-from-start-lon-mt"


def plot_stores(run_dir: Path, carrier_trace: pd.DataFrame, stores: Sequence[dict], title: str) -> Path:
    """Draw height above ground against distance along the carrier's track into ``run_dir/stores.png``.

    Parameters
    ----------
    run_dir
        The run directory (store traces under ``stores/<name>/``).
    carrier_trace
        The carrier's trace; its path is drawn from JSBSim's distances from the start point
        (their magnitude: the carrier flies away from its start) and ``position/h-agl-ft``.
    stores
        The run record's ``stores`` entries (release, impact, vacuum prediction, target).
    title
        Figure title.
    """
    run_dir = Path(run_dir)
    figure = new_figure((12.0, 6.0))
    ax = figure.add_subplot()
    try:
        if {_NORTH_M, _EAST_M, "position/h-agl-ft"} <= set(carrier_trace.columns):
            ax.plot(np.hypot(carrier_trace[_NORTH_M], carrier_trace[_EAST_M]), carrier_trace["position/h-agl-ft"] * FT,
                    color="tab:blue", label="carrier")
        notes = [_draw_store(ax, run_dir, entry) for entry in stores]
        ax.axhline(0.0, color="0.4", linewidth=0.8)
        ax.set_xlabel("distance along the carrier's track from its start [m]")
        ax.set_ylabel("height above ground [m]")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        low, high = ax.get_ylim()
        ax.set_ylim(low, high + 0.25 * (high - low))  # room for the figures above the carrier
        ax.legend(loc="upper right")
        ax.text(0.01, 0.98, "\n".join(notes), transform=ax.transAxes, fontsize=9, va="top", family="monospace")
    except BaseException:
        figure.clear()
        raise
    return save_figure(figure, run_dir / STORES_PLOT)


def _draw_store(ax, run_dir: Path, entry: dict) -> str:
    """One store's path, its vacuum parabola and its target; returns its figures as text lines."""
    name, release, impact = entry["name"], entry.get("release"), entry.get("impact")
    if release is None:
        return f"{name}: not released"
    try:
        trace = read_trace(run_dir / STORES_DIR / name)
        ax.plot(trace["along_track_m"], trace["position/h-agl-ft"] * FT, color="tab:red", label=f"{name}")
    except FileNotFoundError:
        pass
    lines = [f"{name}: released at {release['time_s']:.2f} s ({release['cause']})"]
    if impact is None:
        return "\n".join(lines + ["  no impact in the run"])
    ax.plot([impact["along_track_m"]], [0.0], marker="x", color="tab:red", markersize=10)
    lines += [f"  fall {impact['fall_time_s']:.2f} s, range {impact['range_m']:.1f} m along the track",
              f"  impact {impact['speed_m_s']:.1f} m/s, {impact['angle_deg']:.1f} deg below the horizon"]
    vacuum = entry.get("vacuum")
    if vacuum is not None:
        t = np.linspace(0.0, vacuum["fall_time_s"], 200)
        x, y = vacuum_trajectory(release["h_agl_m"], release["speed_m_s"], math.radians(release["path_angle_deg"]),
                                 release["gravity_m_s2"], t)
        ax.plot(release["along_track_m"] + x, y, color="tab:gray", linestyle="--", label=f"{name} in vacuum")
        lines.append(f"  vacuum {vacuum['fall_time_s']:.2f} s, {vacuum['range_m']:.1f} m "
                     f"(shortfall {vacuum['shortfall_m']:.1f} m)")
    target = entry.get("target")
    if target is not None and "miss_m" in target:
        at_release = target["distance_m"] + target["speed_m_s"] * release["time_s"]
        ax.plot([target["distance_m"], at_release], [0.0, 0.0], color="tab:green", linewidth=1.5)
        ax.plot([at_release, target["along_track_m"]], [0.0, 0.0], color="tab:green", linewidth=4,
                label="target (thick: from release to impact)")
        ax.plot([target["along_track_m"]], [0.0], marker="s", color="tab:green")
        lines.append(f"  miss {target['miss_along_track_m']:+.2f} m along the track, {target['miss_m']:.2f} m in all")
    return "\n".join(lines)
