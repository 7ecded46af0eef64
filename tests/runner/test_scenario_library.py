"""The shipped scenarios fly and show the behaviour the textbook describes (or this model's, where it differs)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sortie.runner.pipeline import PLOT_STEPS
from sortie.runner.scenario.parse import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.mark.jsbsim
def test_shipped_scenario_flies(flown_scenario, shipped_scenario_name, tmp_path):
    scenario = load_scenario(SCENARIOS / f"{shipped_scenario_name}.toml")
    result = flown_scenario(shipped_scenario_name, copy_to=tmp_path)
    for step in PLOT_STEPS:  # sortie run's plots, drawn on a copy of the session's flight (which has none)
        result = step(result)
    # a scenario may end itself with an end_run event (e.g. the stall approaches stop at the stall)
    ending = {f"event: {e.name}" for e in scenario.events if e.end_run}
    if scenario.stop.after_stores_impact_s is not None and result.record.stop_reason.startswith("stores impacted"):
        ending.add(result.record.stop_reason)  # or shortly after its stores hit the ground (the bomb drops)
    assert (result.record.status == "completed"
            or (result.record.status == "stopped" and result.record.stop_reason in ending)), (
        shipped_scenario_name, result.record.status, result.record.stop_reason)
    assert result.record.scenario_name == shipped_scenario_name
    assert (result.run_dir / "trace.parquet").is_file() and (result.run_dir / "plot.png").is_file()
    assert (result.run_dir / "stores.png").is_file() == bool(scenario.stores)


@pytest.fixture
def flown(flown_scenario):
    """name -> trace of a shipped scenario (flown once per session)."""
    return lambda name: flown_scenario(name).trace


def start_end(trace, column):
    return trace[column].iloc[0], trace[column].iloc[-1]


def zero_crossings(values):
    centred = values - np.mean(values)
    return int(np.sum(np.signbit(centred[1:]) != np.signbit(centred[:-1])))


def test_the_textbook_scenarios_are_shipped():
    shipped = {path.stem for path in SCENARIOS.glob("*.toml")}
    assert shipped >= {"f18-elevator-pulse", "f18-elevator-step", "f18-throttle-step-down",
                       "f18-throttle-step-up", "f18-aileron-pulse", "f18-elevator-doublet", "pss-aileron-roll"}


@pytest.mark.jsbsim
def test_elevator_pulse_shows_both_modes_and_recovers_trim(flown):
    trace = flown("f18-elevator-pulse")
    alpha0, alpha1 = start_end(trace, "aero/alpha-deg")
    mach0, mach1 = start_end(trace, "velocities/mach")
    assert trace["aero/alpha-deg"].min() < alpha0 - 3  # nose-down pulse: alpha drops (short period)
    assert trace["velocities/mach"].max() > mach0 + 0.01  # and speed rises
    late = trace[trace["time_s"] > 20]
    crossings = zero_crossings(late["velocities/mach"].to_numpy())
    period_s = 2 * (late["time_s"].iloc[-1] - late["time_s"].iloc[0]) / crossings
    assert 40 < period_s < 65  # phugoid period of this model
    assert abs(alpha1 - alpha0) < 0.1 and abs(mach1 - mach0) < 0.005  # trim state recovered


@pytest.mark.jsbsim
def test_elevator_step_settles_at_higher_alpha_lower_mach(flown):
    trace = flown("f18-elevator-step")
    alpha0, alpha1 = start_end(trace, "aero/alpha-deg")
    mach0, mach1 = start_end(trace, "velocities/mach")
    assert alpha1 > alpha0 + 3 and mach1 < mach0 - 0.02
    gamma = trace["flight-path/gamma-deg"]
    early, late = gamma[(trace["time_s"] > 100) & (trace["time_s"] < 200)], gamma[trace["time_s"] > 400]
    assert np.ptp(late) < 0.5 * np.ptp(early)  # the phugoid dies out towards a new steady state
    assert 0.0 < late.mean() < 1.5  # this model climbs slightly (the book's HARV descends): see description


@pytest.mark.jsbsim
def test_throttle_step_down_descends_at_nearly_constant_alpha(flown):
    trace = flown("f18-throttle-step-down")
    alpha0, alpha1 = start_end(trace, "aero/alpha-deg")
    mach0, mach1 = start_end(trace, "velocities/mach")
    assert trace["flight-path/gamma-deg"].iloc[-1] < -0.3
    assert abs(alpha1 - alpha0) < 0.05
    assert abs(mach1 - mach0) < 0.03


@pytest.mark.jsbsim
def test_throttle_step_up_climbs(flown):
    trace = flown("f18-throttle-step-up")
    alpha0, alpha1 = start_end(trace, "aero/alpha-deg")
    h0, h1 = start_end(trace, "position/h-sl-ft")
    assert trace["flight-path/gamma-deg"].iloc[-1] > 0.3
    assert h1 > h0 + 500
    assert abs(alpha1 - alpha0) < 0.05


@pytest.mark.jsbsim
def test_aileron_pulse_excites_lateral_modes_only(flown):
    trace = flown("f18-aileron-pulse")
    alpha0 = trace["aero/alpha-deg"].iloc[0]
    mach0 = trace["velocities/mach"].iloc[0]
    assert trace["velocities/p-rad_sec"].max() > 0.02  # stick right: rolls right
    early = trace[(trace["time_s"] > 4) & (trace["time_s"] < 30)]["aero/beta-deg"].to_numpy()
    assert zero_crossings(early) >= 4  # Dutch roll oscillation in sideslip
    late_phi = trace[trace["time_s"] > 60]["attitude/phi-deg"]
    assert np.all(np.abs(np.diff(late_phi)) < 0.05)  # slow, first-order spiral motion of the bank angle
    assert np.max(np.abs(trace["aero/alpha-deg"] - alpha0)) < 0.1
    assert np.max(np.abs(trace["velocities/mach"] - mach0)) < 0.003


@pytest.mark.jsbsim
def test_doublet_is_short_period_dominated_and_returns_to_trim(flown):
    doublet, pulse = flown("f18-elevator-doublet"), flown("f18-elevator-pulse")
    alpha0, alpha1 = start_end(doublet, "aero/alpha-deg")
    mach0, mach1 = start_end(doublet, "velocities/mach")
    assert np.max(np.abs(doublet["aero/alpha-deg"] - alpha0)) > 2
    mach_excursion = np.max(np.abs(doublet["velocities/mach"] - mach0))
    assert mach_excursion < 0.5 * np.max(np.abs(pulse["velocities/mach"] - pulse["velocities/mach"].iloc[0]))
    assert abs(alpha1 - alpha0) < 0.05 and abs(mach1 - mach0) < 0.002


@pytest.mark.jsbsim
def test_pss_rapid_roll_couples_into_alpha_and_beta(flown):
    trace = flown("pss-aileron-roll")
    alpha0 = trace["aero/alpha-deg"].iloc[0]
    assert trace["velocities/p-rad_sec"].max() > 1.5
    assert np.max(np.abs(trace["aero/alpha-deg"] - alpha0)) > 1.0
    assert np.max(np.abs(trace["aero/beta-deg"])) > 3.0
