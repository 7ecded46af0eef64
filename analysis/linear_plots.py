"""Plots of the linear toolkit's results: pole-zero maps, mode maps of a quartic, root locus, Bode
with margins, time responses, and the lab exercises.

Compute and plot are separate: each ``plot_*`` takes a result from
:mod:`sortie.analysis.transfer_functions`, :mod:`sortie.analysis.quartic` or :mod:`sortie.analysis.lab_exercises` and
writes one PNG. Figures are matplotlib ``Figure`` objects on an Agg canvas, never registered with
pyplot (no global state, nothing to leak), and files are written atomically: a temporary file in
the same folder, then ``os.replace``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes

from sortie.analysis.figures import new_figure, save_figure
from sortie.analysis.lab_exercises import (
    B747Result,
    ServoResult,
    SpringMassDamperResult,
)
from sortie.analysis.quartic import LateralModes, LongitudinalModes
from sortie.analysis.transfer_functions import (
    FrequencyResponse,
    PoleZeroMap,
    RootLocus,
    TimeResponse,
)

_GRID = {"linewidth": 0.4, "alpha": 0.5}


def _s_plane(ax: Axes) -> None:
    ax.axhline(0.0, color="0.3", linewidth=0.6)
    ax.axvline(0.0, color="0.3", linewidth=0.6)
    ax.set_xlabel("real axis, σ [1/s]")
    ax.set_ylabel("imaginary axis, ω [rad/s]")
    ax.grid(True, **_GRID)


def _complex_xy(values) -> tuple[np.ndarray, np.ndarray]:
    values = np.asarray(values, dtype=complex)
    return values.real, values.imag


def plot_pole_zero_map(result: PoleZeroMap, path: Path | str, title: str = "pole-zero map") -> Path:
    """Poles (×) and zeros (○) in the s-plane."""
    figure = new_figure((7.0, 6.0))
    ax = figure.add_subplot()
    _s_plane(ax)
    if result.poles:
        ax.plot(*_complex_xy(result.poles), "x", color="tab:red", markersize=10, mew=2, label="poles")
    if result.zeros:
        ax.plot(*_complex_xy(result.zeros), "o", color="tab:blue", markersize=9, mfc="none", mew=2, label="zeros")
    ax.set_title(f"{title}\nstable: {result.stable}, gain k = {result.gain:.4g}, DC gain = {result.dc_gain:.4g}")
    ax.legend(loc="best")
    return save_figure(figure, path)


def plot_quartic_modes(result: LongitudinalModes | LateralModes, path: Path | str) -> Path:
    """The quartic's roots, coloured and labelled by mode; a zoomed panel when the modes' scales
    differ by more than a factor 20 (the phugoid next to the short period)."""
    figure = new_figure((12.0, 5.5))
    modes = result.modes
    scales = [max(abs(r) for r in (m.roots if hasattr(m, "roots") else (m.root,))) for m in modes]
    zoom = min(scales) * 20 < max(scales)
    axes = [figure.add_subplot(1, 2, 1), figure.add_subplot(1, 2, 2)] if zoom else [figure.add_subplot()]
    colors = ("tab:red", "tab:blue", "tab:green")
    for ax in axes:
        _s_plane(ax)
        for mode, color in zip(modes, colors):
            roots = mode.roots if hasattr(mode, "roots") else (complex(mode.root),)
            ax.plot(*_complex_xy(roots), "x", color=color, markersize=10, mew=2, label=_mode_label(mode))
    if zoom:
        smallest = modes[int(np.argmin(scales))]
        extent = 1.6 * min(scales)
        axes[1].set_xlim(-extent, extent)
        axes[1].set_ylim(-extent, extent)
        axes[1].set_title(f"zoom on the {smallest.name}")
    kind = "longitudinal" if isinstance(result, LongitudinalModes) else "lateral-directional"
    coefficients = " ".join(f"{c:.6g}" for c in result.coefficients)
    axes[0].set_title(f"{kind} quartic [{coefficients}]")
    axes[0].legend(loc="best", fontsize="small")
    return save_figure(figure, path)


def _mode_label(mode) -> str:
    if hasattr(mode, "omega_n"):
        return f"{mode.name}: ωn = {mode.omega_n:.4g} rad/s, ζ = {mode.zeta:.4g}"
    if mode.stable:
        return f"{mode.name}: λ = {mode.root:.4g} 1/s, τ = {mode.time_constant:.4g} s"
    return f"{mode.name}: λ = {mode.root:.4g} 1/s, time to double = {mode.time_to_double:.4g} s"


def plot_root_locus(result: RootLocus, path: Path | str, title: str = "root locus") -> Path:
    """Branches of the closed-loop poles over the gain, open-loop poles (×) and zeros (○), and
    the imaginary-axis crossings."""
    figure = new_figure((7.5, 6.5))
    ax = figure.add_subplot()
    _s_plane(ax)
    for branch in range(result.loci.shape[1]):
        ax.plot(result.loci[:, branch].real, result.loci[:, branch].imag, linewidth=1.2,
                label="branches" if branch == 0 else None, color=f"C{branch % 10}")
    ax.plot(*_complex_xy(result.open_loop_poles), "x", color="k", markersize=10, mew=2, label="open-loop poles")
    if result.open_loop_zeros:
        ax.plot(*_complex_xy(result.open_loop_zeros), "o", color="k", markersize=9, mfc="none", mew=2,
                label="open-loop zeros")
    for gain, omega in zip(result.crossing_gains, result.crossing_frequencies):
        ax.plot([0.0, 0.0], [omega, -omega], "s", color="tab:purple", markersize=7)
        ax.annotate(f"k = {gain:.4g}, ω = {omega:.4g} rad/s", (0.0, omega), textcoords="offset points",
                    xytext=(6, 6), fontsize="small", color="tab:purple")
    # Keep the view on the poles and zeros: far branches go to infinity along asymptotes.
    finite = np.concatenate([np.asarray(result.open_loop_poles), np.asarray(result.open_loop_zeros, dtype=complex)])
    extent = 2.5 * max([1e-3] + [abs(v) for v in finite] + [w for w in result.crossing_frequencies])
    ax.set_xlim(-extent, extent * 0.6)
    ax.set_ylim(-extent, extent)
    ax.set_title(f"{title}\ngain k from 0 to {result.gains[-1]:.3g}")
    ax.legend(loc="lower left", fontsize="small")
    return save_figure(figure, path)


def draw_bode(mag_ax: Axes, phase_ax: Axes, result: FrequencyResponse) -> None:
    """Bode magnitude and phase into two axes, with the gain and phase margins marked."""
    m = result.margins
    mag_ax.semilogx(result.omega, result.magnitude_db, linewidth=1.2, label="|G(jω)|")
    phase_ax.semilogx(result.omega, result.phase_deg, linewidth=1.2, label="arg G(jω)")
    mag_ax.axhline(0.0, color="0.4", linewidth=0.8, linestyle="--", label="0 dB")
    # −180° lines that the plotted phase reaches
    low, high = np.nanmin(result.phase_deg), np.nanmax(result.phase_deg)
    for k in range(math.floor((low + 180) / 360), math.ceil((high + 180) / 360) + 1):
        line = -180.0 + 360.0 * k
        if low - 30 <= line <= high + 30:
            phase_ax.axhline(line, color="0.4", linewidth=0.8, linestyle="--")
    if math.isfinite(m.phase_crossover_frequency) and math.isfinite(m.gain_margin) and m.gain_margin > 0:
        w = m.phase_crossover_frequency
        level = float(np.interp(np.log10(w), np.log10(result.omega), result.magnitude_db))
        mag_ax.annotate("", xy=(w, 0.0), xytext=(w, level), arrowprops={"arrowstyle": "<->", "color": "tab:red"})
        mag_ax.plot([w], [level], "o", color="tab:red", label=f"GM = {m.gain_margin_db:.3g} dB at {w:.3g} rad/s")
        for ax in (mag_ax, phase_ax):
            ax.axvline(w, color="tab:red", linewidth=0.6, linestyle=":")
    if math.isfinite(m.gain_crossover_frequency) and math.isfinite(m.phase_margin_deg):
        w = m.gain_crossover_frequency
        phase = float(np.interp(np.log10(w), np.log10(result.omega), result.phase_deg))
        reference = phase - m.phase_margin_deg
        phase_ax.annotate("", xy=(w, reference), xytext=(w, phase),
                          arrowprops={"arrowstyle": "<->", "color": "tab:green"})
        phase_ax.plot([w], [phase], "o", color="tab:green", label=f"PM = {m.phase_margin_deg:.3g}° at {w:.3g} rad/s")
        for ax in (mag_ax, phase_ax):
            ax.axvline(w, color="tab:green", linewidth=0.6, linestyle=":")
    mag_ax.set_ylabel("magnitude [dB]")
    phase_ax.set_ylabel("phase [deg]")
    phase_ax.set_xlabel("frequency ω [rad/s]")
    for ax in (mag_ax, phase_ax):
        ax.grid(True, which="both", **_GRID)
        ax.legend(loc="best", fontsize="small")


def plot_bode(result: FrequencyResponse, path: Path | str, title: str = "Bode plot") -> Path:
    """Bode magnitude and phase with gain and phase margins annotated."""
    figure = new_figure((9.0, 7.5))
    mag_ax = figure.add_subplot(2, 1, 1)
    phase_ax = figure.add_subplot(2, 1, 2, sharex=mag_ax)
    draw_bode(mag_ax, phase_ax, result)
    m = result.margins
    gm = "∞" if not math.isfinite(m.gain_margin) else f"{m.gain_margin:.4g} ({m.gain_margin_db:.3g} dB)"
    pm = "∞" if not math.isfinite(m.phase_margin_deg) else f"{m.phase_margin_deg:.4g}°"
    mag_ax.set_title(f"{title}\ngain margin {gm}, phase margin {pm}")
    return save_figure(figure, path)


def plot_time_responses(responses: Sequence[tuple[str, TimeResponse]], path: Path | str, title: str,
                        ylabel: str = "output [unit per unit input]") -> Path:
    """Overlay of time responses, each ``(label, response)``, peaks marked."""
    figure = new_figure((9.0, 5.5))
    ax = figure.add_subplot()
    _draw_responses(ax, responses)
    ax.set_title(title)
    ax.set_ylabel(ylabel)
    return save_figure(figure, path)


def _draw_responses(ax: Axes, responses: Sequence[tuple[str, TimeResponse]]) -> None:
    for i, (label, response) in enumerate(responses):
        color = f"C{i % 10}"
        ax.plot(response.time, response.output, linewidth=1.2, color=color,
                label=f"{label} (peak |y| = {response.peak_abs:.4g})")
        k = int(np.argmin(np.abs(response.time - response.time_of_peak)))
        ax.plot([response.time_of_peak], [response.output[k]], "o", color=color, markersize=4)
    ax.axhline(0.0, color="0.3", linewidth=0.6)
    ax.set_xlabel("time [s]")
    ax.grid(True, **_GRID)
    ax.legend(loc="best", fontsize="small")


def plot_spring_mass_damper(result: SpringMassDamperResult, path: Path | str) -> Path:
    """Free, step and ramp responses of the spring-mass-damper, one panel each."""
    figure = new_figure((9.0, 9.0))
    panels = (
        ("free response, x(0) = %g m, ẋ(0) = 0" % result.initial_displacement, result.free, None),
        ("step response, F = 1 N", result.step, np.full_like(result.time, result.step_steady_state)),
        ("ramp response, F = t [N]", result.ramp, (result.time - result.damping / result.stiffness) / result.stiffness),
    )
    for i, (name, x, asymptote) in enumerate(panels, start=1):
        ax = figure.add_subplot(3, 1, i)
        ax.plot(result.time, x, linewidth=1.2, label="x(t)")
        if asymptote is not None:
            ax.plot(result.time, asymptote, linestyle="--", color="0.4", linewidth=0.9, label="steady state")
        ax.set_title(name, fontsize="medium")
        ax.set_ylabel("displacement x [m]")
        ax.grid(True, **_GRID)
        ax.legend(loc="best", fontsize="small")
    ax.set_xlabel("time [s]")
    figure.suptitle(f"spring-mass-damper M = {result.mass:g} kg, K = {result.stiffness:g} N/m, "
                    f"B = {result.damping:g} N·s/m: ωn = {result.omega_n:.4g} rad/s, ζ = {result.zeta:.4g}")
    return save_figure(figure, path)


def plot_servo(result: ServoResult, bode: FrequencyResponse, path: Path | str) -> Path:
    """Closed-loop step response with its step-info figures, and the open-loop Bode plot."""
    figure = new_figure((10.0, 10.0))
    step_ax = figure.add_subplot(3, 1, 1)
    step_ax.plot(result.step.time, result.step.output, linewidth=1.2, label="shaft angle signal c(t)")
    step_ax.axhline(1.0, color="0.4", linestyle="--", linewidth=0.8, label="reference r = 1")
    info = result.step_info
    if info:
        step_ax.plot([info["PeakTime"]], [info["Peak"]], "o", color="tab:red",
                     label=f"overshoot {info['Overshoot']:.3g} % at {info['PeakTime']:.3g} s")
        step_ax.axvline(info["SettlingTime"], color="tab:green", linestyle=":",
                        label=f"2 % settling {info['SettlingTime']:.3g} s")
        step_ax.axvspan(0, info["RiseTime"], color="tab:orange", alpha=0.15,
                        label=f"10–90 % rise time {info['RiseTime']:.3g} s")
    step_ax.set_xlabel("time [s]")
    step_ax.set_ylabel("output [per unit reference]")
    step_ax.grid(True, **_GRID)
    step_ax.legend(loc="best", fontsize="small")
    step_ax.set_title(f"servomechanism closed-loop step: loop gain {result.loop_gain:g}, "
                      f"T_L = {result.load_time_constant:g} s, T_M = {result.motor_time_constant:g} s")
    mag_ax = figure.add_subplot(3, 1, 2)
    phase_ax = figure.add_subplot(3, 1, 3, sharex=mag_ax)
    draw_bode(mag_ax, phase_ax, bode)
    mag_ax.set_title("open loop A·K1·K2 / (s (1 + s T_L)(1 + s T_M))", fontsize="medium")
    return save_figure(figure, path)


def plot_b747(result: B747Result, path: Path | str) -> Path:
    """The four B747 cases: rows u/δe and θ/δe, columns impulse, ideal doublet (the manual's),
    finite doublet; both static margins overlaid."""
    figure = new_figure((16.0, 9.0))
    inputs = (("impulse", "impulse"), ("ideal-doublet", "ideal doublet (impulse of s·G, manual)"),
              ("doublet", f"doublet ±1 rad, {result.doublet_width:g} s + {result.doublet_width:g} s"))
    outputs = (("u", "u [speed unit of the manual per rad]"), ("theta", "θ [rad per rad]"))
    for row, (output, ylabel) in enumerate(outputs):
        for column, (name, title) in enumerate(inputs):
            ax = figure.add_subplot(2, 3, row * 3 + column + 1)
            cases = [c for c in result.cases if c.transfer_function.output == output]
            _draw_responses(ax, [(f"SM = {c.transfer_function.static_margin:g}", c.responses[name]) for c in cases])
            ax.set_title(f"{'u' if output == 'u' else 'θ'}/δe, {title}", fontsize="medium")
            ax.set_ylabel(ylabel)
    figure.suptitle("Boeing B747-8, sea level, M = 0.25: elevator responses at two static margins")
    return save_figure(figure, path)
