"""A run's frequency responses: estimated from its trace (the pilot commands as inputs), beside
JSBSim's linearization of its scenario, with low-order equivalent systems graded against
MIL-STD-1797A; written to ``frequency.json`` (and Bode plots) in the run directory."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sortie.analysis.flying_qualities import FlyingQualities, grade_equivalent_systems
from sortie.analysis.frequency_response import (
    COHERENCE_USABLE,
    FrequencyResponse,
    frequency_responses,
    state_space_response,
)
from sortie.analysis.identification import identify_modes
from sortie.analysis.linear_model import LinearModel
from sortie.analysis.loes import BAND_RAD_S, LoesFit, fit_dutch_roll, fit_roll, fit_short_period
from sortie.analysis.mode_names import ModeName
from sortie.errors import AnalysisError, SortieError
from sortie.io import jsonable, make_dir, write_json
from sortie.runner.flight.linearize import linearize_scenario
from sortie.runner.scenario.model import CHANNEL_TARGETS, SURFACE_CHANNELS
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.mode_analysis import NO_LINEARIZATION_OF_SCRIPT, read_finished_run, run_scenario_text
from sortie.trace import TIME_COLUMN, signal_values
from sortie.units import FT, G0

FREQUENCY_FILE = "frequency.json"
COMMANDS = {channel: CHANNEL_TARGETS[channel] for channel in SURFACE_CHANNELS}
# each channel's outputs: name -> (trace quantity, unit, the linear model's state); n_z is derived
OUTPUTS = {
    "elevator": {"q": ("q", "rad_sec", "velocities/q-rad_sec"), "alpha": ("alpha", "rad", "aero/alpha-rad"),
                 "theta": ("theta", "rad", "attitude/theta-rad"), "n_z": None},
    "aileron": {"p": ("p", "rad_sec", "velocities/p-rad_sec"), "phi": ("phi", "rad", "attitude/phi-rad"),
                "beta": ("beta", "rad", "aero/beta-rad"), "r": ("r", "rad_sec", "velocities/r-rad_sec")},
    "rudder": {"beta": ("beta", "rad", "aero/beta-rad"), "r": ("r", "rad_sec", "velocities/r-rad_sec"),
               "p": ("p", "rad_sec", "velocities/p-rad_sec"), "phi": ("phi", "rad", "attitude/phi-rad")},
}
UNITS = {"q": "rad/s", "alpha": "rad", "theta": "rad", "n_z": "g", "p": "rad/s", "phi": "rad", "beta": "rad", "r": "rad/s"}
MOVED = 1e-5
TRANSIENT_SHARE = 0.25  # an input acting for less of the record than this is a transient, not a sweep


@dataclass(frozen=True)
class Comparison:
    """An identified frequency response against the linearization's where the coherence is usable."""

    input: str
    output: str
    points: int  # frequencies with coherence >= 0.6
    band_rad_s: tuple[float, float] | None  # the usable points' range
    max_gain_difference_db: float | None
    max_phase_difference_deg: float | None
    rms_gain_difference_db: float | None
    rms_phase_difference_deg: float | None
    linear_gain_db: tuple[float, ...]
    linear_phase_deg: tuple[float, ...]


@dataclass(frozen=True)
class FrequencyAnalysis:
    """Frequency responses, their comparison with the linearization, LOES fits and their grades."""

    responses: tuple[FrequencyResponse, ...]
    comparisons: tuple[Comparison, ...]
    equivalent_systems: tuple[LoesFit, ...]
    flying_qualities: FlyingQualities
    time_domain: dict[str, dict[str, float | None]]  # the modes identified from the same trace
    notes: tuple[str, ...]
    plots: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return jsonable({
            "coherence_usable": COHERENCE_USABLE,
            "responses": [r.to_dict() for r in self.responses],
            "comparisons": [c.__dict__ for c in self.comparisons],
            "equivalent_systems": [f.to_dict() for f in self.equivalent_systems],
            "flying_qualities": self.flying_qualities.to_dict(),
            "time_domain_modes": self.time_domain,
            "notes": list(self.notes),
            "plots": list(self.plots),
        })

    def comparison(self, input_name: str, output: str) -> Comparison:
        for c in self.comparisons:
            if c.input == input_name and c.output == output:
                return c
        raise KeyError(f"no comparison of {output} to {input_name}")


def analyse_frequency(trace: pd.DataFrame, linear: LinearModel | None, aircraft_class: str = "IV",
                      category: str = "A") -> FrequencyAnalysis:
    """Frequency responses of ``trace`` to each pilot command that moved, with LOES fits and grades."""
    time_s = trace[TIME_COLUMN].to_numpy(dtype=float)
    dt = float(np.median(np.diff(time_s)))
    notes = []
    speed_fps = float(signal_values(trace, "airspeed", "fps")[0])
    modes = _time_domain_modes(trace, notes)
    responses, comparisons = [], []
    for channel, command in COMMANDS.items():
        if command not in trace.columns or np.ptp(trace[command].to_numpy(dtype=float)) <= MOVED:
            continue
        u = trace[command].to_numpy(dtype=float)
        active = np.flatnonzero(np.abs(u - u[0]) > 0.01 * np.ptp(u))
        active_s = (active[-1] - active[0]) * dt if len(active) else 0.0
        if active_s < TRANSIENT_SHARE * (time_s[-1] - time_s[0]):
            notes.append(f"{channel}: the input acts for {active_s:.1f} s of {time_s[-1] - time_s[0]:.0f} s: windowed "
                         f"spectra of a short transient are biased (a window cuts the response from the input that "
                         f"caused it) and noise-free coherence does not show it; a sweep (a chirp input) is what "
                         f"this analysis is for")
        outputs = {name: _output(trace, name, spec, time_s, speed_fps) for name, spec in OUTPUTS[channel].items()}
        found = frequency_responses(u - u[0], outputs, dt, channel)
        responses += found
        for response in found:
            comparisons.append(_compare(response, linear, command, OUTPUTS[channel][response.output], speed_fps))
    if not responses:
        raise AnalysisError(f"no pilot command moved ({', '.join(COMMANDS.values())}): nothing to take a frequency "
                            f"response of")
    if linear is None:
        notes.append("no linear model to compare with")
    by_pair = {(r.input, r.output): r for r in responses}
    fits = []
    if ("elevator", "q") in by_pair:
        sp, phugoid = modes.get(ModeName.SHORT_PERIOD, {}), modes.get(ModeName.PHUGOID, {})
        start = (sp["omega_n_rad_s"], sp["zeta"]) if sp.get("omega_n_rad_s") else None
        # the short-period form has no phugoid: fit above it (3 times its frequency)
        band = (max(BAND_RAD_S[0], 3.0 * (phugoid.get("omega_n_rad_s") or 0.0)), BAND_RAD_S[1])
        fits.append(fit_short_period(by_pair["elevator", "q"], by_pair.get(("elevator", "n_z")), start, band))
    lateral_start = _lateral_start(modes)
    if ("aileron", "p") in by_pair:
        fits.append(fit_roll(by_pair["aileron", "p"], lateral_start))
    if ("rudder", "beta") in by_pair:
        fits.append(fit_dutch_roll(by_pair["rudder", "beta"], lateral_start))
    fits = tuple(f for f in fits if f is not None)
    qualities = grade_equivalent_systems(fits, speed_fps * FT, aircraft_class, category)
    return FrequencyAnalysis(tuple(responses), tuple(comparisons), fits, qualities, modes, tuple(notes))


def analyse_run_frequency(run_dir: Path | str, aircraft_class: str = "IV", category: str = "A",
                          linearize: bool = True, plots: bool = True,
                          out_dir: Path | str | None = None) -> FrequencyAnalysis:
    """:func:`analyse_frequency` on a run directory; writes ``frequency.json`` (and Bode plots) in
    ``out_dir`` (default the run directory), which is checked writable before anything is computed."""
    run_dir = Path(run_dir)
    trace, record = read_finished_run(run_dir)
    out_dir = make_dir(run_dir if out_dir is None else out_dir, f"folder of {FREQUENCY_FILE} (--out names another)")
    linear, notes = None, []
    text, source = run_scenario_text(run_dir, record)
    if linearize and text is not None:
        try:
            linear = linearize_scenario(parse_scenario(text, source))
        except SortieError as exc:
            notes.append(f"no linearization: {exc}")
    elif linearize:
        notes.append(NO_LINEARIZATION_OF_SCRIPT)
    analysis = analyse_frequency(trace, linear, aircraft_class, category)
    written = ()
    if plots:
        from sortie.analysis.frequency_plots import plot_frequency_analysis

        written = tuple(str(p) for p in plot_frequency_analysis(analysis, out_dir))
    analysis = FrequencyAnalysis(analysis.responses, analysis.comparisons, analysis.equivalent_systems,
                                 analysis.flying_qualities, analysis.time_domain, analysis.notes + tuple(notes), written)
    write_json(out_dir / FREQUENCY_FILE, analysis)
    return analysis


def _output(trace, name, spec, time_s, speed_fps):
    if spec is not None:
        values = signal_values(trace, spec[0], spec[1])
        return values - values[0]
    # n_z [g]: the load factor change along the flight path, V/g (q - d(alpha)/dt)
    q = signal_values(trace, "q", "rad_sec")
    alpha = signal_values(trace, "alpha", "rad")
    return speed_fps * FT / G0 * (q - np.gradient(alpha, time_s))


def _linear_response(linear: LinearModel, command: str, spec, speed_fps: float, omega: np.ndarray):
    j = linear.input_names.index(command)
    b, d = linear.B[:, [j]], np.zeros((1, 1))
    if spec is not None:
        c = np.zeros((1, linear.n_states))
        c[0, linear.state_index(spec[2])] = 1.0
    else:  # n_z = V/g (q - alpha_dot), alpha_dot = A[alpha] x + B[alpha] u
        q, alpha = linear.state_index("velocities/q-rad_sec"), linear.state_index("aero/alpha-rad")
        scale = speed_fps * FT / G0
        c = -scale * linear.A[[alpha], :]
        c[0, q] += scale
        d = -scale * linear.B[[alpha], j:j + 1]
    return state_space_response(linear.A, b, c, d, omega)


def _compare(response: FrequencyResponse, linear, command, spec, speed_fps) -> Comparison:
    if linear is None or command not in linear.input_names:
        return Comparison(response.input, response.output, int(response.usable.sum()), None, None, None, None, None, (), ())
    model = _linear_response(linear, command, spec, speed_fps, response.omega_rad_s)
    ratio = response.response / model
    gain = 20 * np.log10(np.abs(ratio))
    phase = np.degrees(np.angle(ratio))
    usable = response.usable
    model_phase = np.degrees(np.unwrap(np.angle(model)))
    common = (tuple((20 * np.log10(np.abs(model))).tolist()), tuple(model_phase.tolist()))
    if not usable.any():
        return Comparison(response.input, response.output, 0, None, None, None, None, None, *common)
    w = response.omega_rad_s[usable]
    return Comparison(response.input, response.output, int(usable.sum()), (float(w.min()), float(w.max())),
                      float(np.max(np.abs(gain[usable]))), float(np.max(np.abs(phase[usable]))),
                      float(np.sqrt(np.mean(gain[usable] ** 2))), float(np.sqrt(np.mean(phase[usable] ** 2))), *common)


def _time_domain_modes(trace, notes) -> dict[str, dict[str, float | None]]:
    try:
        estimates = identify_modes(trace)
    except AnalysisError as exc:
        notes.append(f"time-domain modes not identified: {exc}")
        return {}
    return {m.name: {"omega_n_rad_s": m.omega_n_rad_s, "zeta": m.zeta, "time_constant_s": m.time_constant_s,
                     "eigenvalue_real": m.eigenvalue_real, "flagged": bool(m.flags)}
            for e in estimates for m in e.modes if m.excited}


def _lateral_start(modes):
    dr, roll = modes.get(ModeName.DUTCH_ROLL, {}), modes.get(ModeName.ROLL, {})
    if not dr.get("omega_n_rad_s") or not roll.get("eigenvalue_real"):
        return None
    return (-roll["eigenvalue_real"], dr["omega_n_rad_s"], dr["zeta"])

