"""Modes and frequency responses of a history sortie did not fly: a CSV or Parquet file read through a column mapping.

The same results as for a run (:mod:`sortie.runner.studies.mode_analysis`,
:mod:`sortie.runner.studies.frequency_analysis`), without a linearization (there is no scenario
to linearize), from :func:`sortie.analysis.measured_identification.identify_measured_modes`.
"""

from __future__ import annotations

from pathlib import Path

from sortie.analysis.control_inputs import PILOT
from sortie.analysis.flying_qualities import estimate_n_alpha, grade_flying_qualities
from sortie.analysis.measured_identification import identify_measured_modes
from sortie.analysis.measured_trace import DEFAULT_MAX_GAP_S, regularise_trace
from sortie.analysis.mode_comparison import compare_modes
from sortie.analysis.time_offset import DEFAULT_MAX_OFFSET_S
from sortie.errors import AnalysisError
from sortie.io import make_dir, write_json
from sortie.runner.record.csv_import import ColumnMapping
from sortie.runner.record.trace_import import read_mapped_trace
from sortie.runner.studies.frequency_analysis import FREQUENCY_FILE, FrequencyAnalysis, analyse_frequency
from sortie.runner.studies.mode_analysis import MODES_FILE, ModeAnalysis

NO_SCENARIO = "no linearization: a history from outside sortie has no scenario to linearize"


def analyse_measured_modes(path: Path | str, mapping: ColumnMapping, aircraft_class: str = "IV", category: str = "A",
                           inputs: str = PILOT, time_offset: bool = False,
                           max_offset_s: float = DEFAULT_MAX_OFFSET_S, error_bars: str = "residual",
                           max_gap_s: float = DEFAULT_MAX_GAP_S, out_dir: Path | str | None = None, *,
                           weighting: str = "signal") -> ModeAnalysis:
    """Identify and grade the modes of a mapped CSV or Parquet history; with ``out_dir``, write ``modes.json`` there.

    Parameters are those of :func:`~sortie.analysis.measured_identification.identify_measured_modes`
    and :func:`~sortie.runner.studies.mode_analysis.analyse_modes`.
    """
    trace = read_mapped_trace(path, mapping)
    measured = identify_measured_modes(trace, "auto", inputs, time_offset, max_offset_s, error_bars, max_gap_s, str(path),
                                       weighting=weighting)
    notes = [*measured.notes, NO_SCENARIO]
    n_alpha = None
    if any(e.axis == "longitudinal" for e in measured.estimates):
        try:
            n_alpha = estimate_n_alpha(measured.regular.trace)
        except AnalysisError as exc:
            notes.append(f"CAP not graded: {exc}")
    estimates = list(measured.estimates)
    analysis = ModeAnalysis(measured.estimates, None, compare_modes(estimates, None), n_alpha,
                            grade_flying_qualities(estimates, aircraft_class, category, n_alpha), tuple(notes))
    if out_dir is not None:
        write_json(make_dir(out_dir, "output folder") / MODES_FILE, analysis)
    return analysis


def analyse_measured_frequency(path: Path | str, mapping: ColumnMapping, aircraft_class: str = "IV",
                               category: str = "A", max_gap_s: float = DEFAULT_MAX_GAP_S,
                               out_dir: Path | str | None = None, plots: bool = True) -> FrequencyAnalysis:
    """Frequency responses of a mapped CSV or Parquet history; with ``out_dir``, ``frequency.json`` (and Bode plots) there."""
    regular = regularise_trace(read_mapped_trace(path, mapping), max_gap_s, str(path))
    analysis = analyse_frequency(regular.trace, None, aircraft_class, category)
    written = ()
    if out_dir is not None and plots:
        from sortie.analysis.frequency_plots import plot_frequency_analysis

        folder = make_dir(out_dir, "output folder")
        written = tuple(str(p) for p in plot_frequency_analysis(analysis, folder))
    analysis = FrequencyAnalysis(analysis.responses, analysis.comparisons, analysis.equivalent_systems,
                                 analysis.flying_qualities, analysis.time_domain,
                                 analysis.notes + regular.notes + (NO_SCENARIO,), written)
    if out_dir is not None:
        write_json(Path(out_dir) / FREQUENCY_FILE, analysis)
    return analysis
