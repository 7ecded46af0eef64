"""Steady roll rate against aileron on the F-18 low-alpha model (the roll-coupling continuation), and
aileron steps flown in 6-DOF beside it, at Mach 0.35, 15 000 ft (inside the model's level-flight envelope)."""

from __future__ import annotations

import math

import pytest

from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.steady_roll import roll_continuation_study

pytestmark = [pytest.mark.jsbsim, pytest.mark.slow]  # the continuation takes about 15 s

STEP = """[scenario]
name = "f18-roll-{tag}"
description = "aileron step beside the steady-roll continuation"
aircraft = "f18"
duration_s = 8.0

[initial]
altitude_ft = 15000.0
mach = 0.35

[log]
rate_hz = 60.0

[[inputs]]
channel = "aileron"
shape = "pulse"
start_s = 1.0
duration_s = 5.0
amplitude_deg = {aileron_deg!r}

[stop]
max_rate_rad_s = 20.0
alpha_range_deg = [-30.0, 40.0]  # the rolls pitch the nose down to -7 deg: the formulas' end branches extend
"""


@pytest.fixture(scope="module")
def continuation():
    return roll_continuation_study("f18", 15000.0, 0.35, 35.0)


def flown_roll_rate(tmp_path, aileron_deg):
    scenario = parse_scenario(STEP.format(tag=f"{abs(aileron_deg):g}", aileron_deg=float(aileron_deg)))
    trace = run_scenario(scenario, tmp_path).trace
    held = (trace["time_s"] > 4.0) & (trace["time_s"] < 6.0)  # 3-5 s into the 5-s step
    return float(trace.loc[held, "velocities/p-rad_sec"].mean())


def test_a_fold_pair_makes_a_hysteresis_loop(continuation):
    folds = sorted((j for j in continuation.jumps if j.kind == "fold"), key=lambda j: j.aileron_rad)
    assert len(folds) == 2 and not [j for j in continuation.jumps if j.kind == "hopf"]
    low_end, high_end = folds  # the low-rate branch ends at -12.45 deg, the high-rate one at -11.81 deg
    assert math.degrees(low_end.aileron_rad) == pytest.approx(-12.45, abs=0.02)
    assert math.degrees(high_end.aileron_rad) == pytest.approx(-11.81, abs=0.02)
    both = continuation.predicted_roll_rate(math.radians(-12.1))  # inside the loop: two stable steady rolls
    assert both == pytest.approx([0.696, 1.001], abs=0.01)


@pytest.mark.parametrize("aileron_deg", [-13.5, -15.0, -20.0, -30.0])
def test_high_rate_branch_is_flown(continuation, tmp_path, aileron_deg):
    predicted = continuation.predicted_roll_rate(math.radians(aileron_deg))
    assert len(predicted) == 1
    # measured within 2 % (1.122 / 1.142, 1.279 / 1.269, 1.681 / 1.678, 2.475 / 2.458 rad/s)
    assert flown_roll_rate(tmp_path, aileron_deg) == pytest.approx(predicted[0], rel=0.03)


@pytest.mark.parametrize("aileron_deg", [-8.0, -11.5])
def test_low_rate_branch_is_not_what_flies(continuation, tmp_path, aileron_deg):
    # Before the folds the gravity-free steady roll (lift held at the weight by a steady pitch rate
    # g/V) predicts 0.44 and 0.65 rad/s; flown with gravity the nose drops as the lift vector rolls
    # away from the vertical (alpha 3 -> -3 deg) and the roll rate is 20-45 % higher: no jump is
    # seen across the loop at this low speed (0.94, 1.00, 1.06 rad/s at -11.5, -12.1, -12.8 deg).
    predicted = continuation.predicted_roll_rate(math.radians(aileron_deg))
    assert len(predicted) == 1
    assert flown_roll_rate(tmp_path, aileron_deg) > 1.1 * predicted[0]
