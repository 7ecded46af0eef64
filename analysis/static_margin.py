"""Static margin from coefficient curves, and the static-margin study's table and figure.

Pure numerics on data the runner measured: coefficient curves against alpha at several CG
positions, and for each CG the identified and linearized modes.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from sortie.analysis.figures import new_figure, save_figure
from sortie.errors import AnalysisError


@dataclass(frozen=True)
class NeutralPoint:
    """Where dCm/dalpha about the CG vanishes, from curves at several CG positions."""

    x_in: float  # neutral point aft of the reference CG [in]
    chord_in: float  # mean aerodynamic chord [in]
    cm_alpha_per_deg: dict[float, float]  # CG shift [in] -> dCm/dalpha about that CG [1/deg]
    cl_alpha_per_deg: float

    def static_margin(self, cg_shift_in: float) -> float:
        """(x_np - x_cg) / c-bar [-]: positive is stable."""
        return (self.x_in - cg_shift_in) / self.chord_in

    def to_dict(self) -> dict:
        data = asdict(self)
        data["cm_alpha_per_deg"] = {str(k): v for k, v in self.cm_alpha_per_deg.items()}
        return data


def find_neutral_point(curves: pd.DataFrame, chord_in: float, alpha_window_deg: tuple[float, float] = (-2.0, 8.0)) -> NeutralPoint:
    """The neutral point from Cm(alpha) curves about several CG positions.

    Parameters
    ----------
    curves
        Columns ``cg_shift_in``, ``alpha_deg``, ``CL``, ``Cm`` (about the CG).
    chord_in
        Mean aerodynamic chord [in].
    alpha_window_deg
        Range of alpha over which the slopes are taken [deg] (the linear part of the curves).
    """
    window = curves[(curves["alpha_deg"] >= alpha_window_deg[0]) & (curves["alpha_deg"] <= alpha_window_deg[1])]
    shifts = sorted(window["cg_shift_in"].unique())
    if len(shifts) < 2:
        raise AnalysisError("the neutral point needs curves at two CG positions or more")
    slopes = {float(s): float(np.polyfit(g["alpha_deg"], g["Cm"], 1)[0])
              for s, g in window.groupby("cg_shift_in")}
    cl_alpha = float(np.polyfit(window["alpha_deg"], window["CL"], 1)[0])
    # dCm/dalpha is linear in the CG position: its zero is the neutral point
    slope, intercept = np.polyfit(list(slopes), list(slopes.values()), 1)
    if slope == 0:
        raise AnalysisError("dCm/dalpha does not change with the CG position: no neutral point")
    return NeutralPoint(x_in=float(-intercept / slope), chord_in=chord_in, cm_alpha_per_deg=slopes,
                        cl_alpha_per_deg=cl_alpha)


def trim_alpha_deg(curves: pd.DataFrame) -> dict[float, float | None]:
    """Alpha [deg] where Cm about each CG crosses zero (the curves' elevator), or None."""
    crossings = {}
    for shift, group in curves.groupby("cg_shift_in"):
        alpha, cm = group["alpha_deg"].to_numpy(), group["Cm"].to_numpy()
        index = np.flatnonzero(np.sign(cm[:-1]) != np.sign(cm[1:]))
        if len(index) == 0:
            crossings[float(shift)] = None
            continue
        i = index[0]
        crossings[float(shift)] = float(alpha[i] - cm[i] * (alpha[i + 1] - alpha[i]) / (cm[i + 1] - cm[i]))
    return crossings


def plot_static_margin_study(curves: pd.DataFrame, table: pd.DataFrame, neutral: NeutralPoint, path: Path) -> Path:
    """One figure: Cm, CL and CD against alpha per CG, and the modes against static margin."""
    figure = new_figure((14, 9))
    axes = figure.subplots(2, 3)
    crossings = trim_alpha_deg(curves)
    for shift, group in curves.groupby("cg_shift_in"):
        label = f"CG {shift:+.1f} in (SM {100 * neutral.static_margin(shift):.1f} %)"
        line, = axes[0, 0].plot(group["alpha_deg"], group["Cm"], label=label)
        if crossings.get(float(shift)) is not None:
            axes[0, 0].plot(crossings[float(shift)], 0.0, "o", color=line.get_color())
    axes[0, 0].axhline(0.0, color="k", lw=0.5)
    elevator_deg = float(curves["elevator_deg"].median()) if "elevator_deg" in curves else float("nan")
    axes[0, 0].set(title=f"pitching moment about the CG (elevator {elevator_deg:.1f} deg; dots: Cm = 0)",
                   xlabel="alpha [deg]", ylabel="Cm [-]")
    axes[0, 0].legend(fontsize=8)
    reference = curves[curves["cg_shift_in"] == curves["cg_shift_in"].iloc[0]]
    axes[0, 1].plot(reference["alpha_deg"], reference["CL"])
    axes[0, 1].set(title="lift (the same at every CG)", xlabel="alpha [deg]", ylabel="CL [-]")
    axes[0, 2].plot(reference["alpha_deg"], reference["CD"])
    axes[0, 2].set(title="drag (the same at every CG)", xlabel="alpha [deg]", ylabel="CD [-]")
    margin = 100 * table["static_margin"]
    for column, (title, unit, mode) in enumerate((("short-period frequency", "omega_n [rad/s]", "short_period"),
                                                  ("phugoid frequency", "omega_n [rad/s]", "phugoid"))):
        ax = axes[1, column]
        ax.errorbar(margin, table[f"{mode}_omega_n_fitted"], yerr=table[f"{mode}_omega_n_std"], fmt="o", label="fitted")
        ax.plot(margin, table[f"{mode}_omega_n_linearized"], "s--", mfc="none", label="linearized")
        ax.set(title=title, xlabel="static margin [% c-bar]", ylabel=unit)
        ax.legend(fontsize=8)
    ax = axes[1, 2]
    for mode, marker in (("short_period", "o"), ("phugoid", "^")):
        ax.errorbar(margin, table[f"{mode}_zeta_fitted"], yerr=table[f"{mode}_zeta_std"], fmt=marker,
                    label=f"{mode.replace('_', ' ')} fitted")
        ax.plot(margin, table[f"{mode}_zeta_linearized"], marker + "--", mfc="none", label=f"{mode.replace('_', ' ')} linearized")
    ax.set(title="damping", xlabel="static margin [% c-bar]", ylabel="zeta [-]")
    ax.legend(fontsize=8)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    figure.suptitle(f"F-18 static-margin study: neutral point {neutral.x_in:.2f} in aft of the reference CG")
    return save_figure(figure, path)
