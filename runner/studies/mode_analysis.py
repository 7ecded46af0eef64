"""A run's modes: identified from its trace, beside JSBSim's linearization of its scenario,
graded for flying qualities, written to ``modes.json`` in the run directory."""

from __future__ import annotations

import tempfile
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import pandas as pd
import tomli_w

from sortie.analysis.amplitude_check import HALF, AmplitudeCheck, apply_amplitude_check, check_amplitude
from sortie.analysis.flying_qualities import FlyingQualities, estimate_n_alpha, grade_flying_qualities
from sortie.analysis.frame_rate_check import FINER, FrameRateCheck, apply_frame_rate_check, check_frame_rate
from sortie.analysis.identification import LATERAL, LONGITUDINAL, ModeEstimate, identify_modes, remove_drift
from sortie.analysis.linear_model import LinearModel
from sortie.analysis.linear_modes import ModeSet, classify_modes
from sortie.analysis.linear_replay import (
    ReferenceCheck,
    check_linear_model,
    describe_departure,
    freeze_states,
    mean_drift_share,
)
from sortie.analysis.mode_comparison import ModeComparison, compare_modes
from sortie.analysis.numerics_guard import describe_guarded, guarded_numerics
from sortie.analysis.reference_reliability import (
    TRIM_STEP_FRACTIONS,
    ColumnCheck,
    SmoothnessCheck,
    check_columns,
    check_smoothness,
    describe_column,
    describe_unsmooth,
)
from sortie.errors import AnalysisError, SortieError
from sortie.io import jsonable, make_dir, write_json
from sortie.runner.flight.linearize import linearize_scenario, linearize_trim_neighbours
from sortie.runner.record.run_directory import BASELINE_RUN_NAME
from sortie.runner.record.run_record import RUN_RECORD_FILE, RunRecord, RunStatus, read_run_record
from sortie.runner.record.trace_writer import read_trace
from sortie.runner.run import fly_baseline, run_scenario
from sortie.runner.scenario.model import JSBSIM_INTEGRATORS, Scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.sweep_key_paths import set_key_path

MODES_FILE = "modes.json"


@dataclass(frozen=True)
class ModeAnalysis:
    """Identified modes, the linearization's beside them, and the flying-qualities grades."""

    estimates: tuple[ModeEstimate, ...]
    linearized: ModeSet | None  # None: not asked for, or not possible (see notes)
    comparison: ModeComparison
    n_alpha_g_per_rad: tuple[float, float] | None  # (value, standard error); None: not graded
    flying_qualities: FlyingQualities
    notes: tuple[str, ...]
    run_dir: Path | None = None
    reference_check: ReferenceCheck | None = None  # the linear model flown with the trace's inputs
    response_estimates: tuple[ModeEstimate, ...] = ()  # that response identified as the trace was
    smoothness: SmoothnessCheck | None = None  # the reference linearized again at stepped trims
    redifferentiated_columns: ColumnCheck | None = None  # the reference with its rigid-body columns differentiated again
    amplitude_check: AmplitudeCheck | None = None  # the run flown again at half its inputs (opt-in)
    frame_rate_check: FrameRateCheck | None = None  # the run flown again at twice its frame rate (opt-in)

    def to_dict(self) -> dict[str, Any]:
        """JSON data, as in ``modes.json``."""
        return jsonable({
            "run_dir": self.run_dir,
            "estimates": [e.to_dict() for e in self.estimates],
            "linearized": self.linearized.to_dict() if self.linearized is not None else None,
            "comparison": self.comparison.to_dict(),
            "n_alpha_g_per_rad": self.n_alpha_g_per_rad,
            "flying_qualities": self.flying_qualities.to_dict(),
            "notes": list(self.notes),
            "reference_check": self.reference_check.to_dict() if self.reference_check is not None else None,
            "response_estimates": [e.to_dict() for e in self.response_estimates],
            "smoothness": self.smoothness.to_dict() if self.smoothness is not None else None,
            "redifferentiated_columns": (self.redifferentiated_columns.to_dict()
                                         if self.redifferentiated_columns is not None else None),
            "amplitude_check": self.amplitude_check.to_dict() if self.amplitude_check is not None else None,
            "frame_rate_check": self.frame_rate_check.to_dict() if self.frame_rate_check is not None else None,
        })


def analyse_modes(trace: pd.DataFrame, scenario_text: str | None = None, source: str = "<scenario>",
                  baseline: pd.DataFrame | None = None, aircraft_class: str = "IV", category: str = "A",
                  linearize: bool = True, inputs: str = "pilot") -> ModeAnalysis:
    """Identify, compare and grade the modes in ``trace``.

    Parameters
    ----------
    trace
        The run's trace.
    scenario_text
        The scenario file's text (``run.json``'s ``scenario_text``), linearized for the comparison;
        ``None``: no linearization.
    source
        Names the scenario in messages.
    baseline
        The trace of the run's companion flight without inputs, subtracted before the fit.
    aircraft_class, category
        MIL-F-8785C aircraft class and flight-phase category for the flying qualities.
    linearize
        Linearize the scenario with JSBSim for the comparison.
    inputs
        "pilot": the aircraft as the pilot flies it (control system included, as in the
        linearization); "bare-airframe": the airframe from the surface positions.
    """
    with guarded_numerics() as seen:  # the replay, its fit, the grades: counted into the notes, not shown
        estimates = tuple(identify_modes(trace, baseline=baseline, inputs=inputs))
        notes = [] if baseline is None else ["baseline companion run subtracted"]
        if inputs == "bare-airframe" and any(e.feedback for e in estimates):
            notes.append("bare airframe identified, but JSBSim's linearization includes the control system: their "
                         "differences are the feedback's effect, not errors of the fit")
        linear, check, response_estimates, smoothness, column = None, None, (), None, None
        if linearize:
            scenario, model, note = _linear_model(scenario_text, source)
            notes += [note] if note else []
            if model is not None:
                check, response_estimates, replay_notes = check_reference(model, trace, estimates, inputs, baseline)
                notes += replay_notes
                if baseline is None and check is not None and check.reference is None:
                    notes.append(NO_BASELINE_HINT)
                reference = check.reference if check is not None and check.reference is not None else model
                linear = classify_modes(reference)
                notes += _simulation_notes(scenario, estimates, linear)
                smoothness, smooth_note = reference_smoothness(scenario, reference, linear)
                column = check_columns(reference, linear)
                notes += [n for n in (smooth_note, describe_column(column) if column is not None else "") if n]
        describes = check.reference is not None if check is not None else None
        drift = (mean_drift_share(baseline, STEPPED_COLUMN[smoothness.step])
                 if baseline is not None and smoothness is not None else None)
        comparison = compare_modes(list(estimates), linear, list(response_estimates), describes, smoothness, column,
                                   drift, check.departs_at_s if check is not None else None)
        n_alpha = None
        if any(e.axis == "longitudinal" for e in estimates):
            try:
                n_alpha = estimate_n_alpha(trace)
            except AnalysisError as exc:
                notes.append(f"CAP not graded: {exc}")
        qualities = grade_flying_qualities(list(estimates), aircraft_class, category, n_alpha)
    notes += describe_guarded(seen)
    return ModeAnalysis(estimates, linear, comparison, n_alpha, qualities, tuple(notes),
                        reference_check=check, response_estimates=tuple(response_estimates), smoothness=smoothness,
                        redifferentiated_columns=column)


def reference_smoothness(scenario: Scenario, reference: LinearModel, modes: ModeSet
                         ) -> tuple[SmoothnessCheck | None, str]:
    """The reference's modes linearized again at trims with the airspeed stepped by TRIM_STEP_FRACTIONS
    (with the reference's frozen states frozen likewise), checked for smoothness
    (:func:`~sortie.analysis.reference_reliability.check_smoothness`), and the note on what is not smooth."""
    try:
        key, models = linearize_trim_neighbours(scenario, TRIM_STEP_FRACTIONS)
    except SortieError as exc:
        return None, f"the linearization's smoothness in the trim point was not checked: {exc}"
    frozen = tuple(reference.condition.get("frozen_states") or ())
    stepped = {f: classify_modes(freeze_states(m, frozen) if frozen else m) for f, m in zip(TRIM_STEP_FRACTIONS, models)}
    check = check_smoothness(modes, stepped, STEPPED[key][0])
    return check, describe_unsmooth(check)


# what reference_smoothness steps the trim in (the scenario's initial key): its label, and the column a
# trace logs it in
STEPPED = {"mach": ("the trim's mach", "velocities/mach"), "vt_fps": ("the trim's airspeed", "velocities/vt-fps")}
STEPPED_COLUMN = dict(STEPPED.values())  # label -> the column it is logged in


def check_reference(model: LinearModel, trace: pd.DataFrame, estimates: tuple[ModeEstimate, ...],
                    inputs: str = "pilot", baseline: pd.DataFrame | None = None
                    ) -> tuple[ReferenceCheck | None, tuple[ModeEstimate, ...], list[str]]:
    """Fly the linear model with the trace's inputs (:func:`~sortie.analysis.linear_replay.check_linear_model`),
    and identify the response of the model that describes the flight (else the model's own) as the trace was.
    The linear model answers the inputs alone, so a ``baseline`` companion's drift (fuel burn, a trim not
    quite steady) is taken out of the trace it is compared with, as out of the one fitted; where that
    companion leaves the trim by more than a small perturbation, no model describes the flight from then on."""
    flown = remove_drift(trace, baseline) if baseline is not None else trace
    outputs = {}
    for estimate in estimates:
        outputs.update((LONGITUDINAL if estimate.axis == "longitudinal" else LATERAL)["outputs"])
    try:
        check = check_linear_model(model, flown, outputs, baseline)
    except AnalysisError as exc:
        return None, (), [f"the linear model could not be flown with the trace's inputs: {exc}"]
    notes = []
    if check.departed:
        notes.append(describe_departure(check.baseline_departure, check.departed, check.departure_cause,
                                        check.departs_at_s))
    elif check.reference is None:
        notes.append("the linear model does not describe the flight: flown with the trace's inputs it does not "
                     "reproduce the trace (reference_check has the fit per output and the reasons found)")
    if check.replay.decoupled_states:
        listed = ", ".join(check.replay.decoupled_states)
        notes.append(f"the linear model's {listed} state acts on no rigid-body state (its column of A is zero): the "
                     f"linearization leaves its effect on the airframe out (JSBSim re-settles the engine after each "
                     f"state step), so a mode it would move (the phugoid, through thrust) can differ from the "
                     f"flight's however well the replay fits: its columns differentiated again say whether "
                     f"it does (docs/identification.md)")
    if check.reference is not None and check.reference is not model:
        notes.append(f"compared with the {check.reference_name}: {'; '.join(check.replay.reasons)}")
    replay = check.frozen_replay if check.reference is not None and check.reference is not model else check.replay
    fitted = []
    for estimate in estimates:
        try:
            fitted += identify_modes(replay.response, axis=estimate.axis, inputs=inputs)
        except AnalysisError as exc:
            notes.append(f"the linear model's response ({estimate.axis}) could not be identified: {exc}")
    return check, tuple(fitted), notes


def analyse_run(run_dir: Path | str, aircraft_class: str = "IV", category: str = "A",
                linearize: bool = True, inputs: str = "pilot", out_dir: Path | str | None = None,
                amplitude_check: bool = False, frame_rate_check: bool = False) -> ModeAnalysis:
    """:func:`analyse_modes` on a run directory's trace and scenario text; writes ``modes.json`` in
    ``out_dir`` (default the run directory), which is checked writable before anything is fitted.

    ``amplitude_check``: fly the run's scenario again with every input at half its amplitude and
    put each mode quantity's amplitude bias into its bar (:func:`check_run_amplitude`).
    ``frame_rate_check``: fly it again at twice its frame rate and put each mode quantity's frame-rate
    bias into the bar its difference from the reference is measured in (:func:`check_run_frame_rate`).
    """
    run_dir = Path(run_dir)
    trace, record = read_finished_run(run_dir)
    out_dir = make_dir(run_dir if out_dir is None else out_dir, f"folder of {MODES_FILE} (--out names another)")
    baseline = read_baseline(run_dir)
    text, source = run_scenario_text(run_dir, record)
    if (amplitude_check or frame_rate_check) and text is None:
        raise AnalysisError(f"{run_dir}: {NO_CHECK_OF_SCRIPT}")
    # refused before any fit
    smaller_text = scaled_inputs_text(text, source, HALF) if amplitude_check else None
    finer_text = finer_rate_text(text, source, FINER) if frame_rate_check else None
    analysis = analyse_modes(trace, text, source, baseline, aircraft_class, category, linearize, inputs)
    if smaller_text is not None:
        check, notes = check_run_amplitude(smaller_text, source, analysis.estimates, inputs)
        analysis = replace(analysis, amplitude_check=check, comparison=apply_amplitude_check(analysis.comparison, check),
                           notes=analysis.notes + notes)
    if finer_text is not None:
        rate_check, notes = check_run_frame_rate(finer_text, source, analysis.estimates, inputs)
        analysis = replace(analysis, frame_rate_check=rate_check,
                           comparison=apply_frame_rate_check(analysis.comparison, rate_check),
                           notes=analysis.notes + notes)
    extra = (NO_LINEARIZATION_OF_SCRIPT,) if linearize and text is None else ()
    analysis = replace(analysis, run_dir=run_dir, notes=analysis.notes + extra)
    write_json(out_dir / MODES_FILE, analysis)
    return analysis


def check_run_reference(run_dir: Path | str) -> tuple[LinearModel, ReferenceCheck | None, SmoothnessCheck | None,
                                                       ColumnCheck | None]:
    """The linearization of the scenario a run flew, that model flown with the run's inputs against
    its trace (None where the run moved no control surface to identify), and the reference's
    smoothness in the trim point (:func:`reference_smoothness`) and its modes with the rigid-body columns
    differentiated again (None where not checked).

    Raises
    ------
    AnalysisError
        Not a run directory, or the run flew a JSBSim script (no scenario to linearize).
    """
    run_dir = Path(run_dir)
    trace, record = read_finished_run(run_dir)
    text, source = run_scenario_text(run_dir, record)
    if text is None:
        raise AnalysisError(f"{run_dir}: {NO_LINEARIZATION_OF_SCRIPT}")
    scenario = parse_scenario(text, source)
    model = linearize_scenario(scenario)
    baseline = read_baseline(run_dir)
    try:
        estimates = tuple(identify_modes(trace, baseline=baseline))
    except AnalysisError:
        check = None
    else:
        check, _, _ = check_reference(model, trace, estimates, baseline=baseline)
    reference = check.reference if check is not None and check.reference is not None else model
    modes = classify_modes(reference)
    smoothness, _ = reference_smoothness(scenario, reference, modes)
    return model, check, smoothness, check_columns(reference, modes)


NO_LINEARIZATION_OF_SCRIPT = "no linearization: the run flew a JSBSim script, not a scenario"
NO_BASELINE_HINT = ("the run has no baseline companion: a drift the inputs did not cause (fuel burn, a trim not quite "
                    "steady) is in the trace and not in the linear model's response; scenario.baseline_run = true "
                    "flies one and takes it out of both (the stock B747's elevator pulse: airspeed 90 % explained "
                    "without, 100 % with)")
NO_CHECK_OF_SCRIPT = ("no amplitude or frame-rate check: the run flew a JSBSim script, which sortie cannot fly "
                      "again with its inputs scaled or its rate changed (a scenario it can)")


def check_run_amplitude(smaller_text: str, source: str, estimates: tuple[ModeEstimate, ...], inputs: str = "pilot",
                        scale: float = HALF) -> tuple[AmplitudeCheck, tuple[str, ...]]:
    """The flight-test linearity check: ``smaller_text``, the run's scenario with every input's
    amplitude times ``scale`` (:func:`scaled_inputs_text`), flown and identified as ``estimates``
    were, and each mode quantity's amplitude bias to first order
    (:func:`~sortie.analysis.amplitude_check.check_amplitude`)."""
    scenario = parse_scenario(smaller_text, source)
    set_by_events = sorted({name for event in scenario.events for name in (*event.set_properties, *event.set_trimmed)})
    unscaled = [(f"amplitude check: events set {', '.join(set_by_events)}, which the check does not scale: a "
                f"response they cause counts as the inputs' at both amplitudes")] if set_by_events else []
    smaller, notes = fly_again(scenario, f"the amplitude check's flight at {scale:g} of the inputs", source, inputs)
    return check_amplitude(list(estimates), smaller, scale), tuple(unscaled) + notes


def check_run_frame_rate(finer_text: str, source: str, estimates: tuple[ModeEstimate, ...],
                         inputs: str = "pilot") -> tuple[FrameRateCheck, tuple[str, ...]]:
    """The simulation's own check: ``finer_text``, the run's scenario at FINER times its frame rate
    (:func:`finer_rate_text`), flown and identified as ``estimates`` were, and each
    mode quantity's frame-rate bias to first order (:func:`~sortie.analysis.frame_rate_check.check_frame_rate`)."""
    scenario = parse_scenario(finer_text, source)
    finer, notes = fly_again(scenario, f"the frame-rate check's flight at {scenario.rate_hz:g} Hz", source, inputs)
    return check_frame_rate(list(estimates), finer, scenario.rate_hz / FINER), notes


def fly_again(scenario: Scenario, what: str, source: str, inputs: str) -> tuple[list[ModeEstimate], tuple[str, ...]]:
    """A check's flight of ``scenario`` (``what`` names it in messages), identified as the run was: its
    modes (none where they could not be identified, said in the notes) and the notes. Where the scenario
    asks for a baseline companion, as the run's did, the check flies its own (the frame rate moves the
    drift too) and subtracts it."""
    with tempfile.TemporaryDirectory(prefix="sortie-check-") as out, guarded_numerics() as seen:
        run = run_scenario(scenario, out, after=(fly_baseline,))
        if run.record.status == RunStatus.INTERRUPTED:  # Ctrl-C in the check's flight stops the command too
            raise KeyboardInterrupt(f"{what} {run.record.stop_reason}")
        if run.record.status == RunStatus.FAILED:
            raise AnalysisError(f"{source}: {what} ended {run.record.status.value}: {run.record.stop_reason}")
        try:
            found = identify_modes(read_trace(run.run_dir), baseline=read_baseline(run.run_dir), inputs=inputs)
        except AnalysisError as exc:
            found, notes = [], [f"{what} could not be identified: {exc}"]
        else:
            notes = []
    return found, tuple(notes) + tuple(describe_guarded(seen))


def scaled_inputs_text(scenario_text: str, source: str, scale: float) -> str:
    """The scenario with every input's amplitude (or piecewise values) times ``scale``, named for the check.

    Raises
    ------
    AnalysisError
        The scenario has no inputs to scale.
    """
    data = tomllib.loads(scenario_text)
    entries = data.get("inputs", [])
    if not entries:
        raise AnalysisError(f"{source}: no amplitude check: the scenario has no [[inputs]] to scale")
    for i, entry in enumerate(entries):
        for key in ("amplitude_deg", "amplitude_norm", "values_deg", "values_norm"):
            if key in entry:
                value = entry[key]
                set_key_path(data, f"inputs[{i}].{key}",
                             [scale * v for v in value] if isinstance(value, list) else scale * value, source)
    set_key_path(data, "scenario.name", f"{data['scenario']['name']}-amplitude-{scale:g}", source)
    return tomli_w.dumps(data)


def finer_rate_text(scenario_text: str, source: str, factor: float) -> str:
    """The scenario at ``factor`` times its frame rate, logged at the same rate, named for the check.

    Raises
    ------
    AnalysisError
        The scenario at that rate is refused (e.g. beyond the step limit).
    """
    scenario = parse_scenario(scenario_text, source)
    data = tomllib.loads(scenario_text)
    set_key_path(data, "scenario.rate_hz", factor * scenario.rate_hz, source)
    data.setdefault("log", {})["rate_hz"] = scenario.log.rate_hz  # the default would follow the new rate
    set_key_path(data, "scenario.name", f"{scenario.name}-rate-x{factor:g}", source)
    text = tomli_w.dumps(data)
    try:
        parse_scenario(text, source)
    except SortieError as exc:
        raise AnalysisError(f"{source}: no frame-rate check at {factor * scenario.rate_hz:g} Hz: "
                            f"{str(exc).splitlines()[0]}") from None
    return text


def read_finished_run(run_dir: Path) -> tuple[pd.DataFrame, RunRecord]:
    """A run directory's trace and run record; raises AnalysisError when it is not a run directory."""
    try:
        return read_trace(run_dir), read_run_record(run_dir)
    except (FileNotFoundError, ValueError) as exc:
        raise AnalysisError(f"{run_dir}: not a run directory ({exc})") from None


def read_baseline(run_dir: Path) -> pd.DataFrame | None:
    """The trace of the run's baseline companion (flown without its inputs), or None where it has none."""
    return read_trace(run_dir / BASELINE_RUN_NAME) if (run_dir / BASELINE_RUN_NAME).is_dir() else None


def run_scenario_text(run_dir: Path, record: RunRecord) -> tuple[str | None, str]:
    """The scenario a run flew, as its record keeps it (None for a JSBSim script), and where it comes from."""
    text = record.scenario_text if "runscript" not in record.scenario else None
    return text, f"{run_dir / RUN_RECORD_FILE}: scenario_text"


# a control system in the loop reads the state one frame old: at 120 Hz that moved the B747's
# Dutch roll omega_n by +0.09 %, at 480 Hz by -0.03 % (fourth-order integrators, measured)
FEEDBACK_RATE_HZ = 480.0


def _simulation_notes(scenario: Scenario, estimates: tuple[ModeEstimate, ...], linear: ModeSet) -> list[str]:
    """Where the simulation as flown differs from what the linearization describes: its
    discretisation, and control-system states the linearization has none for."""
    integrators = {**JSBSIM_INTEGRATORS, **scenario.integrators}
    first_order = [key for key, name in integrators.items() if name == "rectangular"]
    feedback = any(e.feedback for e in estimates)
    notes = []
    if first_order:
        notes.append(f"the simulation integrates {', '.join(first_order)} with rectangular (first-order) Euler at "
                     f"{scenario.rate_hz:g} Hz: the trace's modes are the discretised aircraft's, off the "
                     f"linearization's by O(dt) (the PSS Dutch roll's zeta by -3.5 % at 120 Hz); "
                     f"integrators = adams-bashforth-4 removes it (docs/identification.md)")
    if feedback and scenario.rate_hz < FEEDBACK_RATE_HZ:
        notes.append(f"a control system in the loop reads the state one frame ({1000 / scenario.rate_hz:.1f} ms) old, "
                     f"which the linearization does not: at {scenario.rate_hz:g} Hz that can move the augmented modes "
                     f"beyond the fit's bounds (the B747's Dutch roll omega_n by +0.09 % at 120 Hz); fly at "
                     f"{FEEDBACK_RATE_HZ:g} Hz to compare, and --rate-check measures it (docs/identification.md)")
    stateful = linear.condition.get("stateful_fcs_components") or []
    if feedback and stateful:
        notes.append(f"the control system has components with a state ({', '.join(stateful)}), for which JSBSim's "
                     f"linearization has no states: where the feedback runs through them, its modes need not be "
                     f"the augmented aircraft's the trace shows")
    return notes


def _linear_model(scenario_text: str | None, source: str) -> tuple[Scenario | None, LinearModel | None, str]:
    """The scenario the run flew, its linearization, and why not where there is none."""
    if scenario_text is None:
        return None, None, ""
    try:
        scenario = parse_scenario(scenario_text, source)
        return scenario, linearize_scenario(scenario), ""
    except SortieError as exc:
        return None, None, f"no linearization: {exc}"
