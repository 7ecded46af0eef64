"""Did the aircraft come back: the equilibrium check on the states the modes describe, and a
surface left off trim (an offset) told apart from feedback."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from sortie.analysis.control_inputs import select_inputs
from sortie.analysis.equilibrium_check import check_equilibrium

DT = 0.05


def _lateral(bank_end_deg, aileron_end_deg, feedback=False, duration_s=120.0):
    """A lateral trace: an aileron pulse, then the bank settling to ``bank_end_deg`` and the
    surface to ``aileron_end_deg`` (or, with ``feedback``, following the roll rate)."""
    time_s = np.arange(0.0, duration_s, DT)
    pulse = np.where((time_s > 1.0) & (time_s < 3.0), 0.05, 0.0)
    settle = 1.0 - np.exp(-np.maximum(time_s - 3.0, 0.0) / 5.0)
    phi = np.radians(bank_end_deg) * settle + np.radians(5.0) * np.sin(time_s) * np.exp(-time_s / 4.0) * (time_s > 1)
    p = np.gradient(phi, time_s)
    r = 9.81 / 50.0 * np.tan(phi)  # a coordinated turn at 50 m/s
    aileron = np.radians(10.0) * pulse + np.radians(aileron_end_deg) * (time_s >= 3.0)
    if feedback:
        aileron = aileron + 0.5 * p
    return pd.DataFrame({
        "time_s": time_s, "fcs/aileron-cmd-norm": pulse, "fcs/left-aileron-pos-rad": aileron,
        "fcs/rudder-cmd-norm": 0.0 * time_s, "fcs/rudder-pos-rad": 0.0 * time_s,
        "attitude/phi-rad": phi, "velocities/p-rad_sec": p, "velocities/r-rad_sec": r,
        "attitude/psi-rad": np.cumsum(r) * DT, "aero/beta-rad": 0.0 * time_s,
    })


def test_a_steady_turn_with_the_aileron_off_trim_is_another_equilibrium_caused_by_an_offset():
    check = check_equilibrium(_lateral(15.0, 0.14), "lateral")
    assert check.moved
    np.testing.assert_allclose(math.degrees(check.end_offsets["phi"]), 15.0, rtol=1e-3)
    assert check.steady["phi"] and check.steady["r"]
    (surface,) = check.surfaces
    assert surface.channel == "aileron" and surface.kind == "offset"
    np.testing.assert_allclose(surface.offset_deg, 0.14, rtol=1e-6)
    assert "bank +15.00 deg" in check.reasons[0] and "aileron +0.14 deg off its trim" in check.reasons[0]
    assert "heading rate" in check.reasons[0] and "yaw rate" in check.reasons[0]


def test_a_response_that_returns_is_not_flagged():
    check = check_equilibrium(_lateral(0.0, 0.0), "lateral")
    assert not check.moved and not check.surfaces


def test_a_surface_that_follows_the_roll_rate_is_feedback_not_an_offset():
    trace = _lateral(15.0, 0.0, feedback=True, duration_s=20.0)  # the roll still moving at the end
    check = check_equilibrium(trace, "lateral")
    assert all(s.kind == "feedback" for s in check.surfaces)


def test_an_offset_is_not_reported_as_feedback_by_the_input_selection():
    trace = _lateral(15.0, 0.14)
    outputs = {n: trace[c].to_numpy() - trace[c].iloc[0] for n, c in
               (("p", "velocities/p-rad_sec"), ("phi", "attitude/phi-rad"))}
    selection = select_inputs(trace, {"aileron": "rad"}, outputs, DT)
    assert not selection.feedback
    assert selection.columns["aileron"] == "fcs/left-aileron-pos-rad"  # the surface, offset and all, is the input
    looped = _lateral(0.0, 0.0, feedback=True)
    assert select_inputs(looped, {"aileron": "rad"}, outputs, DT).feedback


def test_a_steady_bank_with_every_surface_back_is_a_near_neutral_spiral_not_another_equilibrium():
    check = check_equilibrium(_lateral(4.0, 0.0), "lateral")
    assert not check.moved
    assert "near-neutral spiral" in check.notes[0]
