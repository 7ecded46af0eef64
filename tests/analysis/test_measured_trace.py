"""Measured histories onto a fixed step: jitter, missing samples and NaN bridged; what cannot be, refused."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from sortie.analysis.measured_trace import regularise_trace
from sortie.errors import AnalysisError


def history(n=200, dt=0.05):
    time_s = dt * np.arange(n)
    return pd.DataFrame({"time_s": time_s, "aero/alpha-deg": np.sin(time_s), "fcs/elevator-pos-deg": 0.5 * time_s})


def test_a_fixed_step_trace_comes_back_as_it_was():
    trace = history()
    regular = regularise_trace(trace)
    assert not regular.resampled and regular.bridged == {} and regular.notes == ()
    pd.testing.assert_frame_equal(regular.trace, trace)


def test_rounded_time_stamps_are_resampled_onto_the_mean_step():
    trace = history(dt=0.025)
    exact = trace.copy()
    trace["time_s"] = np.round(trace["time_s"], 2)  # a clock printed to 10 ms: steps of 0.02 and 0.03 s
    regular = regularise_trace(trace)
    assert regular.resampled and "resampled" in regular.notes[0]
    steps = np.diff(regular.trace["time_s"])
    np.testing.assert_allclose(steps, steps[0], rtol=1e-9)
    # the stamps are off by up to 5 ms: the values on the grid are off by about as much times the slope (<= 1)
    np.testing.assert_allclose(regular.trace["time_s"], exact["time_s"], atol=5e-3)
    np.testing.assert_allclose(regular.trace["aero/alpha-deg"], exact["aero/alpha-deg"], atol=1e-2)
    assert len(regular.trace) == len(exact)


def test_nan_runs_and_missing_samples_are_bridged_and_counted():
    trace = history()
    trace.loc[50:53, "aero/alpha-deg"] = np.nan
    trace = trace.drop(index=[100, 101]).reset_index(drop=True)
    regular = regularise_trace(trace, max_gap_s=0.25)
    assert regular.bridged == {"aero/alpha-deg": 6, "fcs/elevator-pos-deg": 2}
    assert len(regular.trace) == 200 and np.isfinite(regular.trace.to_numpy()).all()
    np.testing.assert_allclose(regular.trace["fcs/elevator-pos-deg"], 0.5 * regular.trace["time_s"], atol=1e-12)
    assert "2 samples missing" in regular.notes[0]


def test_leading_and_trailing_nan_rows_are_cut():
    trace = history()
    trace.loc[:4, "aero/alpha-deg"] = np.nan
    regular = regularise_trace(trace)
    assert regular.trace["time_s"].iloc[0] == pytest.approx(0.25) and "cut to" in regular.notes[0]


@pytest.mark.parametrize("change, message", [
    (lambda t: t.assign(**{"aero/alpha-deg": t["aero/alpha-deg"].where((t.index < 20) | (t.index > 40))}),
     "column 'aero/alpha-deg' has no value from 1 to 2 s (21 samples"),
    (lambda t: t.drop(index=range(20, 40)).reset_index(drop=True), "no value from"),
    (lambda t: t.assign(time_s=np.r_[t["time_s"][:100], t["time_s"][100:] * 0 + 5 + 0.01 * np.arange(100)]),
     "mixed sample rates"),
    (lambda t: t.assign(time_s=t["time_s"].where(t.index != 7)), "'time_s' is NaN at row 7"),
    (lambda t: t.assign(**{"aero/alpha-deg": np.nan}), "has no finite value"),
], ids=["long-nan-gap", "long-missing-gap", "mixed-rates", "nan-time", "all-nan"])
def test_what_cannot_be_bridged_is_refused_naming_column_and_time(change, message):
    trace = change(history())
    with pytest.raises(AnalysisError, match="measured: .*") as error:
        regularise_trace(trace)
    assert message in str(error.value)
