"""The stock-aircraft survey's verdicts (bench/stock_identification.py): what it counts as wrong."""

from __future__ import annotations

import importlib.util
from pathlib import Path

SURVEY_PATH = Path(__file__).resolve().parents[2] / "bench" / "stock_identification.py"


def _survey():
    spec = importlib.util.spec_from_file_location("stock_identification", SURVEY_PATH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _row(fitted, std, reference, quantity="zeta", flags=()):
    percent = 100.0 * (fitted - reference) / reference
    return {"flags": list(flags), "reference_describes_flight": True, "linearized": reference, "quantity": quantity,
            "fitted": fitted, "fitted_std": std, "difference_percent": percent,
            "difference_in_std": abs(fitted - reference) / std if std else None}


def test_a_quantity_whose_bar_is_wider_than_the_limit_is_not_counted_wrong():
    survey = _survey()
    # the MD11's phugoid zeta (seed 5): 0.00456 +- 0.00203 against 0.00527, 0.35 standard errors but 13 %
    # off: 200 s at an 88-s period decays the mode by 6 %, which does not hold zeta to 10 %
    assert survey.classify(_row(0.004564, 0.002033, 0.005272)) == "bar wider than the limit"
    # the same miss with a bar inside the limit is wrong, and so is a miss beyond three standard errors
    assert survey.classify(_row(0.004564, 0.0002, 0.005272)) == "wrong"
    assert survey.classify(_row(0.0658, 0.0009, 0.0772)) == "wrong"
    assert survey.classify(_row(0.0770, 0.0009, 0.0772)) == "right"


def test_flag_reasons_are_tallied_by_kind_without_their_numbers_or_channels():
    survey = _survey()
    row = _row(0.5, None, 0.5, flags=("aileron is moved by feedback (40 % of its travel with its command still): x",
                                      "not determined: 199 s of response from the input's start, less than two",
                                      ("the linear model's own response to these inputs, fitted as the trace was, "
                                      "refuses the roll (poor fit: ...)")))
    assert survey.flag_kinds(row) == ["is moved by feedback", "not determined",
                                      "the linear model's own response refuses it"]


def test_a_flagged_quantity_is_binned_by_whether_its_reference_could_tell():
    survey = _survey()
    flags = ("poor fit: the model explains 80 % of q's variance",)
    assert survey.flag_bin(_row(0.505, None, 0.5, flags=flags)) == 0  # within 10 % anyway
    assert survey.flag_bin(_row(0.70, None, 0.5, flags=flags)) == 1
    no_reference = dict(_row(0.70, None, 0.5, flags=flags), linearized=None, difference_percent=None)
    assert survey.flag_bin(no_reference) == 2  # a mode the linearization has none of by that name


def test_a_reference_the_linearization_does_not_determine_is_counted_apart():
    survey = _survey()
    # the c172p's phugoid zeta (seed 5): 0.0658 +- 0.0009 against JSBSim's 0.0772, whose columns
    # differentiated again gives 0.0651: neither right nor wrong against that reference
    unreliable = dict(_row(0.0658, 0.0009, 0.0772), reference_reliable=False)
    assert survey.classify(unreliable) == "reference not reliable"
    assert survey.classify(dict(unreliable, reference_reliable=True)) == "wrong"
    assert survey.classify(dict(unreliable, flags=["not excited: x"])) == "flagged"  # a flag comes first


def test_a_flight_that_leaves_its_trim_is_counted_apart_from_a_replay_that_fails():
    survey = _survey()
    # the DHC6's phugoid zeta (seed 61): 0.0951 +- 0.011 against 0.1294, its flight without inputs banked 29 deg
    row = dict(_row(0.0951, 0.011, 0.1294), reference_describes_flight=False)
    assert survey.classify(dict(row, left_the_trim=True)) == "left the trim"
    assert survey.classify(dict(row, left_the_trim=False)) == "no reference"
    # a mode whose response is over before the flight without inputs leaves is compared as any other
    assert survey.classify(dict(row, left_the_trim=False, reference_describes_flight=True)) == "wrong"
