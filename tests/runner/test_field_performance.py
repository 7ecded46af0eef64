"""Take-off and landing: the shipped scenarios fly to completion and their figures lie within
stated bounds of the lab manual's estimates; a tail strike stops a run."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sortie.errors import ScenarioError, SweepError
from sortie.runner.flight.fdm import resolve_aircraft
from sortie.runner.flight.gear import tail_strike_alpha_deg
from sortie.runner.pipeline import run_steps
from sortie.runner.record.run_record import RunRecord, read_run_record
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import load_scenario, parse_scenario
from sortie.runner.studies.after_flight import add_field_figures
from sortie.runner.studies.field_performance import model_cl_max, summary_line
from sortie.runner.studies.sweep import run_sweep
from sortie.runner.studies.sweep_file import load_sweep

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
M_PER_FT = 0.3048


@pytest.fixture(scope="module")
def flown(flown_scenario):
    names = ("f18-takeoff", "f18-landing", "f18-landing-reverse-thrust")
    return {name: flown_scenario(name) for name in names}


@pytest.mark.jsbsim
def test_tail_strike_angle_and_cl_max_come_from_the_model():
    model = resolve_aircraft("f18")
    # TAIL 1.75 m above the extended main wheels and 7.25 - 0.12 * 5.42 m behind them
    assert tail_strike_alpha_deg(model) == pytest.approx(math.degrees(math.atan2(1.75, 7.25 - 0.12 * 5.42)), abs=1e-9)
    # C_L = -0.00148 a^2 + 0.106 a + 0.569 (Table 2.2, elevator neutral) at that angle
    alpha = tail_strike_alpha_deg(model)
    assert model_cl_max(model, alpha) == pytest.approx(-0.00148 * alpha**2 + 0.106 * alpha + 0.569, rel=1e-6)
    assert tail_strike_alpha_deg(resolve_aircraft("pss")) is None  # no gear


@pytest.mark.jsbsim
@pytest.mark.parametrize("name", ["f18-takeoff", "f18-landing", "f18-landing-reverse-thrust"])
def test_run_json_reads_back_as_the_flown_record(flown, name):
    """The typed report (measured, estimates, ratios), events, trim and provenance come back as flown."""
    record = flown[name].record
    assert RunRecord.from_dict(record.to_dict()) == record
    assert read_run_record(flown[name].run_dir) == record


@pytest.mark.jsbsim
def test_takeoff_flies_through_50_ft_and_reports_its_figures(flown):
    result = flown["f18-takeoff"]
    assert (result.record.status, result.record.stop_reason) == ("stopped", "event: climb-out")
    report = result.record.field_performance
    stored = json.loads((result.run_dir / "run.json").read_text())["field_performance"]
    assert stored == report.to_dict()  # run.json holds the typed report's data
    assert stored["measured"]["distance_to_clear_m"]["50.0"] == report.measured.distance_to_clear_m[50.0]
    measured, estimate, ratios = report.measured, report.estimate, report.ratios
    # the ground roll is where the trace's distance is when the last wheel leaves the ground
    trace = result.trace
    airborne = trace[(trace["gear/unit/WOW"] == 0) & (trace["gear/unit[1]/WOW"] == 0) & (trace["gear/unit[2]/WOW"] == 0)]
    first_air = airborne.iloc[0]
    release = trace[trace["time_s"] >= 1.0].iloc[0]["position/distance-from-start-mag-mt"]
    assert measured.ground_roll_m <= first_air["position/distance-from-start-mag-mt"] - release + 1e-9
    assert measured.ground_roll_m > first_air["position/distance-from-start-mag-mt"] - release - 3.0  # < 1 sample
    assert measured.distance_to_clear_m[35.0] < measured.distance_to_clear_m[50.0]
    assert measured.heights_not_cleared_ft == () and measured.bounce_count == 0
    # the estimate uses the simulation's own forces at 0.7 V_LO; thrust is sigma * Tm at full throttle
    assert estimate.thrust_n == pytest.approx(49817.6 * estimate.rho_kg_m3 / 1.225, rel=2e-3)
    assert estimate.liftoff_speed_mps == pytest.approx(1.2 * estimate.stall_speed_mps, rel=1e-12)
    # V_LO: rotation is elevator-limited (C_m0 = -0.1885, thrust line above the wheels), so the
    # aircraft lifts off 5-20 % above the manual's 1.2 V_stall (measured: 1.11)
    assert 1.05 <= ratios["liftoff_speed"] <= 1.2
    # S_LO ~ V_LO^2: the faster lift-off alone gives 1.11^2 = 1.23; measured 1.34
    assert 1.2 <= ratios["ground_roll"] <= 1.5
    assert ratios["ground_roll"] == pytest.approx(ratios["liftoff_speed"] ** 2, rel=0.12)
    # with the simulated V_LO, only the formula's constant-force average is left: within 5 %
    assert ratios["ground_roll_at_simulated_liftoff_speed"] == pytest.approx(1.0, abs=0.05)
    assert "take-off: ground roll" in summary_line(report)


@pytest.mark.jsbsim
def test_takeoff_holds_the_centre_line(flown):
    trace = flown["f18-takeoff"].trace
    assert trace["position/distance-from-start-lon-mt"].abs().max() < 1.0
    assert trace["contact/unit[3]/AGL-ft"].min() > 1.0  # the tail never comes near the runway


@pytest.mark.jsbsim
def test_landing_touches_down_on_the_aim_point_and_stops(flown):
    result = flown["f18-landing"]
    assert (result.record.status, result.record.stop_reason) == ("stopped", "event: stopped")
    report = result.record.field_performance
    measured, ratios = report.measured, report.ratios
    assert measured.stopped and measured.bounce_count == 0
    trace = result.trace
    touchdown = trace[trace["gear/unit[1]/WOW"] > 0.5].iloc[0]
    # the glide path aims 2908 m from the start; the flare floats the touchdown 100-200 m long
    assert 2908.0 + 100.0 < touchdown["position/distance-from-start-mag-mt"] < 2908.0 + 200.0
    sink_fps = -trace[trace["time_s"] < touchdown["time_s"]].iloc[-1]["velocities/h-dot-fps"]
    assert 0.0 < sink_fps < 6.0  # flared: the approach came down at 13.3 ft/s
    # the flare bleeds speed: V_T 5-12 % below the manual's 1.3 V_stall (measured 0.92)
    assert 0.88 <= ratios["touchdown_speed"] <= 0.95
    # the slow touchdown alone would make the roll 15 % shorter than the formula's; measured 1.14
    assert 1.0 <= ratios["ground_roll"] <= 1.3
    # the brakes move load onto the unbraked nose wheel: effective friction about 0.55 where the
    # formula takes 0.8 for the whole weight, so the formula with the simulated V_T is 20-50 %
    # short (measured 1.36)
    assert 1.2 <= ratios["ground_roll_at_simulated_touchdown_speed"] <= 1.5
    roll = trace[trace["time_s"] > measured.touchdown_time_s + 1.0]
    v_fps, weight = roll["velocities/vg-fps"].to_numpy(), roll["inertia/weight-lbs"].to_numpy()
    deceleration = -np.gradient(v_fps, roll["time_s"].to_numpy())
    mu = ((weight / 32.174) * deceleration - roll["forces/fwx-aero-lbs"]) / (weight - roll["forces/fwz-aero-lbs"])
    assert 0.5 < float(np.interp(100.0, v_fps[::-1], mu.to_numpy()[::-1])) < 0.62
    assert report.estimate.braking_friction == pytest.approx(0.8)  # brakes full on: static friction


@pytest.mark.jsbsim
def test_reverse_thrust_shortens_the_landing_roll(flown):
    plain, reverse = (flown[n].record.field_performance for n in ("f18-landing", "f18-landing-reverse-thrust"))
    assert reverse.measured.ground_roll_m < 0.85 * plain.measured.ground_roll_m
    # the estimate's T_R: half of sigma * Tm forward, less nothing (idle thrust is 0 in this model)
    t_r = reverse.estimate.reverse_thrust_n
    assert t_r == pytest.approx(0.5 * 49817.6 * reverse.estimate.rho_kg_m3 / 1.225, rel=2e-3)
    assert plain.estimate.reverse_thrust_n == 0.0
    assert 1.0 <= reverse.ratios["ground_roll"] <= 1.3
    # the estimate at the simulated speed has the landing's fields only
    assert set(reverse.estimate_at_simulated_speed.to_dict()) == {
        "speed_mps", "average_speed_mps", "reverse_thrust_n", "drag_n", "lift_n", "braking_friction",
        "decelerating_force_n", "ground_roll_m"}


@pytest.mark.jsbsim
def test_the_figures_are_a_step_the_caller_asks_for_with_or_without_the_plot(flown, tmp_path):
    without_plot = run_scenario(load_scenario(SCENARIOS / "f18-takeoff.toml"), tmp_path, after=run_steps(plot=False))
    assert not (without_plot.run_dir / "plot.png").exists()
    stored = json.loads((without_plot.run_dir / "run.json").read_text())["field_performance"]
    assert stored == without_plot.record.field_performance.to_dict() == flown["f18-takeoff"].record.field_performance.to_dict()
    assert add_field_figures(replace(without_plot, plan=None)).record is without_plot.record  # a script: none
    bare = run_scenario(without_plot.plan.scenario, tmp_path / "bare")  # no steps: the trace and run.json alone
    assert bare.record.field_performance is None and bare.trace.equals(without_plot.trace)


@pytest.mark.jsbsim
def test_tail_strike_stops_the_run_and_keeps_the_trace(tmp_path):
    # 1.5 times heavier, rotated to 20 deg: at 150 kt it needs more lift than 14.85 deg gives
    text = (SCENARIOS / "f18-takeoff.toml").read_text().replace("target = 12.0", "target = 20.0")
    text = text.replace('name = "f18-takeoff"', 'name = "over-rotation"').replace(
        "vt_fps = 0.0", "vt_fps = 0.0\nmass_scale = 1.5")
    result = run_scenario(parse_scenario(text, "over-rotation.toml"), tmp_path)
    assert result.record.status == "stopped"
    assert result.record.stop_reason.startswith("tail strike: contact TAIL touched the ground (pitch 1")
    assert json.loads((result.run_dir / "run.json").read_text())["stop_reason"] == result.record.stop_reason
    assert result.trace["time_s"].iloc[-1] == pytest.approx(result.record.end_time_s, abs=0.05)
    # struck before the nose reached 20 deg, near the 14.85 deg of the geometry (the struts
    # compress, and the check runs at the 40 Hz samples: measured 15.8 deg)
    assert 14.0 < result.trace["attitude/theta-deg"].iloc[-1] < 17.0
    assert result.trace["contact/unit[3]/AGL-ft"].iloc[-1] == 0.0


def test_field_performance_keys_are_checked():
    base = (SCENARIOS / "f18-takeoff.toml").read_text()
    bad = [
        (base.replace('kind = "takeoff"', 'kind = "touch-and-go"'), "field_performance.kind"),
        (base.replace('brake_release_event = "brake release"', 'brake_release_event = "brakes"'),
         "field_performance.brake_release_event"),
        (base.replace("obstacle_heights_ft = [35.0, 50.0]", "obstacle_heights_ft = [-5.0]"),
         "field_performance.obstacle_heights_ft"),
        (base.replace("[field_performance]\n", "[field_performance]\nsurface = 'wet'\n"), "surface"),
    ]
    for text, where in bad:
        with pytest.raises(ScenarioError, match=where.replace(".", r"\.")):
            parse_scenario(text, "bad.toml")


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("name, expected, low, high", [
    # the manual's W^2 holds at constant net force; mu_r (W - L) grows with W: 2.23 measured
    ("f18-takeoff-weight", 2.0, 2.1, 2.4),
    # the manual's 1/rho^2 needs T - D - mu_r (W - L) ~ rho; at a fixed calibrated rotation speed
    # the drag stays the same while thrust falls with rho: -2.31 measured
    ("f18-takeoff-density", -2.0, -2.45, -2.15),
])
def test_takeoff_sweeps_show_the_manual_trends(tmp_path, name, expected, low, high):
    result = run_sweep(load_sweep(ROOT / "sweeps" / f"{name}.toml"), tmp_path, workers=2)
    assert set(result.table["status"]) == {"stopped"}
    scaling = result.record.scaling
    assert scaling.expected_exponent == expected
    assert low <= scaling.fit.exponent <= high and scaling.fit.r_squared > 0.99
    assert scaling.plot_path.is_file()
    assert json.loads((result.out_dir / "sweep.json").read_text())["scaling"] == scaling.to_dict()
    # the manual's formula, given the same forces, scales the same way (within 0.1)
    formula = result.table["field_performance.estimate.ground_roll_m"].to_numpy()
    x = result.table[scaling.x].to_numpy()
    formula_exponent = math.log(formula[-1] / formula[0]) / math.log(x[-1] / x[0])
    assert formula_exponent == pytest.approx(scaling.fit.exponent, abs=0.1)


@pytest.mark.parametrize("edit, match", [
    (("field_performance.measured.liftoff_speed_mps", "field_performance.measrued.liftoff_speed_mps"),
     "no 'measrued'"),
    (("field_performance.ratios.ground_roll", "field_performance.ratios.touchdown_speed"), "no 'touchdown_speed'"),
])
def test_field_performance_results_are_checked_when_the_sweep_loads(tmp_path, edit, match):
    text = (ROOT / "sweeps" / "f18-takeoff-weight.toml").read_text()
    assert edit[0] in text
    path = tmp_path / "sweep.toml"
    path.write_text(text.replace(*edit).replace("../scenarios/", f"{SCENARIOS}/"))
    with pytest.raises(SweepError, match=match):
        load_sweep(path)


def test_field_performance_results_need_a_base_scenario_that_reports_them(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(f"""[sweep]
name = "pulse"
scenario = "{SCENARIOS / 'f18-elevator-pulse.toml'}"
[parameters]
"initial.mach" = [0.3]
[collect]
results = ["field_performance.measured.ground_roll_m"]
""")
    with pytest.raises(SweepError, match=r"collect\.results\[0\].*has no \[field_performance\]"):
        load_sweep(path)


def test_scaling_table_is_checked(tmp_path):
    text = (ROOT / "sweeps" / "f18-takeoff-weight.toml").read_text()
    bad = text.replace('y = "field_performance.measured.ground_roll_m"', 'y = "field_performance.measured.foo"')
    path = tmp_path / "bad.toml"
    path.write_text(bad.replace("../scenarios/", f"{SCENARIOS}/"))
    with pytest.raises(SweepError, match=r"scaling\.y"):
        load_sweep(path)


def test_controller_keys_for_landing_are_checked():
    base = (SCENARIOS / "f18-landing.toml").read_text()
    parse_scenario(base, "ok.toml")  # the event setting the throttle also stops the airspeed hold
    bad = [
        (base.replace('stop_controllers = ["speed"]', 'stop_controllers = ["sped"]'),
         r"events\[0\]\.stop_controllers\[0\].*names no controller"),
        (base.replace('stop_controllers = ["speed"]\n', ""), r"fcs/throttle-cmd-norm.*stop_controllers"),
        (base.replace('kind = "glide-path"', 'kind = "glide-path"\ntarget = 3.0'),
         r"controllers\[0\]\.target.*takes no target"),
        (base.replace("gains = { aim_distance_m = 2908.0 }", "gains = { aim_point_m = 2908.0 }"), "aim_point_m"),
    ]
    for text, match in bad:
        with pytest.raises(ScenarioError, match=match):
            parse_scenario(text, "bad.toml")


@pytest.mark.jsbsim
def test_field_performance_needs_gear_and_is_checked_before_flying(tmp_path):
    text = (ROOT / "scenarios" / "pss-aileron-roll.toml").read_text() + '\n[field_performance]\nkind = "takeoff"\n'
    scenario = parse_scenario(text, "pss-takeoff.toml")
    with pytest.raises(ScenarioError, match=r"field_performance: aircraft pss has no landing gear"):
        run_scenario(scenario, tmp_path)
    assert not any(tmp_path.iterdir())  # nothing flown
    # a stock model with gear and a tail skid: its tail-strike angle comes from its XML
    assert tail_strike_alpha_deg(resolve_aircraft("c172p")) == pytest.approx(10.26, abs=0.01)


def test_a_report_that_could_not_be_measured_says_why():
    from sortie.analysis.field_performance_report import FieldPerformanceFailure

    failure = FieldPerformanceFailure("landing", "the run ends before the aircraft stops")
    assert failure.to_dict() == {"kind": "landing", "error": "the run ends before the aircraft stops"}
    assert summary_line(failure) == "landing: not measured (the run ends before the aircraft stops)"
