"""Bode diagrams of identified frequency responses beside the linearization's and the LOES fits."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sortie.analysis.figures import new_figure, save_figure
from sortie.analysis.frequency_response import COHERENCE_USABLE


def plot_frequency_analysis(analysis, out_dir: Path | str) -> list[Path]:
    """One figure per input, ``freq-<input>.png``: gain, phase and coherence of each output.

    ``analysis`` is a :class:`sortie.runner.studies.frequency_analysis.FrequencyAnalysis` (duck-typed:
    ``responses``, ``comparisons``, ``equivalent_systems``).
    """
    out_dir = Path(out_dir)
    comparisons = {(c.input, c.output): c for c in analysis.comparisons}
    curves = {key: fit.curves[key] for fit in analysis.equivalent_systems for key in fit.curves}
    loes_input = {"q": "elevator", "n_z": "elevator", "p": "aileron", "beta": "rudder"}
    written = []
    for input_name in dict.fromkeys(r.input for r in analysis.responses):
        responses = [r for r in analysis.responses if r.input == input_name]
        figure = new_figure((3.2 * len(responses), 7.0))
        figure.set_layout_engine("none")  # fixed margins: a constrained layout of 12 axes cost 2 s a figure
        axes = figure.subplots(3, len(responses), sharex=True, squeeze=False,
                               gridspec_kw={"height_ratios": (2, 2, 1), "left": 0.07, "right": 0.99, "top": 0.95,
                                            "bottom": 0.07, "wspace": 0.3, "hspace": 0.12})
        for column, response in enumerate(responses):
            gain_ax, phase_ax, coherence_ax = axes[:, column]
            usable = response.usable
            w = response.omega_rad_s
            gain, phase = response.gain_db, response.phase_deg
            gain_ax.semilogx(w, np.where(usable, gain, np.nan), "C0", label="identified")
            gain_ax.semilogx(w, np.where(usable, np.nan, gain), "C0", alpha=0.25)
            phase_ax.semilogx(w, np.where(usable, phase, np.nan), "C0")
            phase_ax.semilogx(w, np.where(usable, np.nan, phase), "C0", alpha=0.25)
            linear = comparisons.get((input_name, response.output))
            if linear is not None and linear.linear_gain_db:
                linear_phase = np.asarray(linear.linear_phase_deg)
                linear_phase += 360.0 * np.round((np.nanmedian(phase[usable] - linear_phase[usable]) if usable.any() else 0) / 360.0)
                gain_ax.semilogx(w, linear.linear_gain_db, "k--", lw=1, label="linearization")
                phase_ax.semilogx(w, linear_phase, "k--", lw=1)
            if response.output in curves and loes_input.get(response.output) == input_name:
                curve = curves[response.output]
                loes_phase = np.asarray(curve["phase_deg"])
                reference = np.interp(curve["omega_rad_s"][len(loes_phase) // 2], w, phase)
                loes_phase += 360.0 * np.round((reference - loes_phase[len(loes_phase) // 2]) / 360.0)
                gain_ax.semilogx(curve["omega_rad_s"], curve["gain_db"], "C3:", lw=1.2, label="LOES")
                phase_ax.semilogx(curve["omega_rad_s"], loes_phase, "C3:", lw=1.2)
            coherence_ax.semilogx(w, response.coherence, "C2")
            coherence_ax.axhline(COHERENCE_USABLE, color="0.5", lw=0.8, ls=":")
            coherence_ax.set_ylim(0, 1.05)
            gain_ax.set_title(f"{response.output} / {input_name} command")
            gain_ax.grid(True, which="both", alpha=0.3)
            phase_ax.grid(True, which="both", alpha=0.3)
            coherence_ax.grid(True, which="both", alpha=0.3)
            coherence_ax.set_xlabel("omega [rad/s]")
            if column == 0:
                gain_ax.set_ylabel("gain [dB]")
                phase_ax.set_ylabel("phase [deg]")
                coherence_ax.set_ylabel("coherence")
                gain_ax.legend(fontsize=7)
        written.append(save_figure(figure, out_dir / f"freq-{input_name}.png"))
    return written
