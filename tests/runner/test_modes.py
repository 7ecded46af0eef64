"""Modes identified from JSBSim runs against JSBSim's linearization, and the `sortie modes` command."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from sortie.analysis.flying_qualities import estimate_n_alpha
from sortie.analysis.linear_modes import classify_modes
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_OK
from sortie.runner.flight.fdm import scenario_aircraft
from sortie.runner.flight.linearize import linearize_scenario, stateful_fcs_components
from sortie.runner.record.trace_writer import read_trace
from sortie.runner.run import fly_baseline, run_scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.mode_analysis import analyse_run

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
# (scenario, modes whose frequency [rad/s] / time constant [s] and damping are compared)
CASES = [
    ("f18-elevator-pulse.toml", ("short period", "phugoid")),
    ("f18-aileron-pulse.toml", ("dutch roll", "roll")),
    ("pss-elevator-doublet.toml", ("short period", "phugoid")),
    ("pss-aileron-doublet.toml", ("dutch roll", "roll", "spiral")),
    ("c172p-elevator-pulse.toml", ("short period", "phugoid")),  # a stock JSBSim model
    # the stock 737 with its yaw damper in the loop: identified as the pilot flies it (pedal command)
    ("737-rudder-pulse.toml", ("dutch roll", "roll", "spiral")),
    ("737-aileron-pulse.toml", ("dutch roll", "roll", "spiral")),
    # more stock aircraft: two with a yaw damper, one open loop (whose logged rudder position
    # stays still: it moves another surface, so the pedal command is the input), one in pitch
    ("b747-rudder-pulse.toml", ("dutch roll", "roll", "spiral")),
    ("787-8-rudder-pulse.toml", ("dutch roll", "roll", "spiral")),
    ("t38-rudder-pulse.toml", ("dutch roll", "roll", "spiral")),
    ("787-8-elevator-pulse.toml", ("short period",)),
]


pytestmark = pytest.mark.jsbsim  # every test here flies or linearizes


@pytest.fixture(scope="module")
def analysed(tmp_path_factory, flown_scenario):
    out = tmp_path_factory.mktemp("modes")
    results = {}
    for name, _ in CASES:
        run = flown_scenario(name.removesuffix(".toml"), copy_to=out)  # analyse_run writes modes.json
        results[name] = analyse_run(run.run_dir).to_dict()
    return results


@pytest.mark.parametrize(("name", "modes"), CASES, ids=[c[0].removesuffix(".toml") for c in CASES])
def test_fitted_modes_agree_with_the_linearization(analysed, name, modes):
    rows = {(r["mode"], r["quantity"]): r for r in analysed[name]["comparison"]["rows"]}
    for mode in modes:
        frequency = rows.get((mode, "omega_n_rad_s")) or rows[(mode, "time_constant_s")]
        assert abs(frequency["difference_percent"]) < 2.0, frequency  # the 2 %
        if (mode, "zeta") in rows:
            assert abs(rows[(mode, "zeta")]["difference_percent"]) < 10.0, rows[(mode, "zeta")]
    # measured (jsbsim 1.3.3, fourth-order integrators): F-18 short period +1.5 % / +2.5 %, Dutch
    # roll +0.08 % / +0.14 %; PSS short period +0.02 % / -0.04 %, Dutch roll -0.003 % / +0.01 %;
    # c172p short period +1.2 % / +3.3 %; 737 rudder pulse Dutch roll +0.08 % / +0.17 %, roll
    # +0.40 %, spiral -0.01 %; 737 aileron pulse Dutch roll -0.19 % / +0.36 %, roll +0.12 %;
    # B747 Dutch roll -0.03 % / -0.00 %; 787-8 -0.02 % / -0.01 %; T38 -0.01 % / +0.03 %.


def _beyond_three_standard_errors(result):
    return [(r["mode"], r["quantity"], r["difference_in_std"]) for r in result["comparison"]["rows"]
            if not r["flags"] and r["linearized"] is not None and r["difference_in_std"] > 3.0]


@pytest.mark.parametrize("name", [c[0] for c in CASES], ids=[c[0].removesuffix(".toml") for c in CASES])
def test_no_unflagged_mode_lies_beyond_three_standard_errors(analysed, name):
    """The standard errors hold the model-structure bound, and the scenarios fly with fourth-order
    integrators (at 480 Hz where a control system is in the loop), so the trace's modes are the
    continuous aircraft's: every unflagged mode lies within three standard errors of the linearization."""
    assert not _beyond_three_standard_errors(analysed[name])
    assert not [n for n in analysed[name]["notes"] if "rectangular" in n or "one frame" in n]


# the other shipped scenarios `sortie modes` is run on: sweeps, a doublet, and two steps
OTHER_SHIPPED = ("f18-elevator-doublet", "f18-pitch-chirp", "f18-roll-chirp", "f18-yaw-chirp", "c172p-pitch-chirp",
                 "f18-elevator-step", "f18-harv-elevator-step")


@pytest.mark.slow  # about 25 s: seven flights and linearizations
@pytest.mark.parametrize("name", OTHER_SHIPPED)
def test_other_shipped_cases_have_no_unflagged_mode_beyond_three_standard_errors(flown_scenario, tmp_path, name):
    result = analyse_run(flown_scenario(name, copy_to=tmp_path).run_dir).to_dict()
    assert not _beyond_three_standard_errors(result)
    if name.endswith("-step"):  # flown to another equilibrium: every mode is flagged
        modes = [m for e in result["estimates"] if e["axis"] == "longitudinal" for m in e["modes"]]
        assert modes and all(any(f.startswith("another equilibrium") for f in m["flags"]) for m in modes)
    if name == "f18-elevator-step":  # JSBSim's default attitude integration: said in the notes
        assert any("rotational_position with rectangular" in n for n in result["notes"]), result["notes"]


def test_the_737_yaw_damper_is_found_and_the_pedal_command_is_the_input(analysed):
    (estimate,) = analysed["737-rudder-pulse.toml"]["estimates"]
    (loop,) = estimate["feedback"]
    assert loop["channel"] == "rudder" and loop["follows"] == "r" and loop["r_squared"] > 0.95
    assert estimate["input_columns"] == {"rudder": "fcs/rudder-cmd-norm"} and estimate["identifies"] == "pilot"
    assert any("control system in the loop" in d for d in estimate["diagnostics"])
    (estimate,) = analysed["737-aileron-pulse.toml"]["estimates"]  # pedals still: the rudder is no input
    assert estimate["input_columns"] == {"aileron": "fcs/left-aileron-pos-deg"}
    assert [f["channel"] for f in estimate["feedback"]] == ["rudder"]
    (estimate,) = analysed["f18-aileron-pulse.toml"]["estimates"]  # open loop: no feedback, surfaces in
    assert estimate["feedback"] == [] and estimate["input_columns"] == {"aileron": "fcs/aileron-pos-deg"}


@pytest.mark.parametrize(("name", "fed_back", "follows", "column"), [
    ("b747-rudder-pulse.toml", ["rudder"], ["p"], "fcs/rudder-cmd-norm"),
    ("787-8-rudder-pulse.toml", ["rudder"], ["r"], "fcs/rudder-cmd-norm"),
    ("t38-rudder-pulse.toml", [], [], "fcs/rudder-cmd-norm"),
])
def test_stock_aircraft_control_systems_are_found(analysed, name, fed_back, follows, column):
    (estimate,) = analysed[name]["estimates"]
    assert [f["channel"] for f in estimate["feedback"]] == fed_back
    assert [f["follows"] for f in estimate["feedback"]] == follows
    assert estimate["input_columns"]["rudder"] == column
    if not fed_back:  # the T38's logged rudder position never moves
        assert any("did not move while the pilot command" in d for d in estimate["diagnostics"])


def test_bare_airframe_of_the_737_from_the_rudder_position(flown_scenario, tmp_path):
    run = flown_scenario("737-rudder-pulse", copy_to=tmp_path)
    result = analyse_run(run.run_dir, inputs="bare-airframe").to_dict()
    (estimate,) = result["estimates"]
    assert estimate["input_columns"] == {"rudder": "fcs/rudder-pos-deg"}
    assert any("correlated with the outputs" in d for d in estimate["diagnostics"])
    assert any("includes the control system" in n for n in result["notes"])
    # the bare airframe's linear model: the linearization with the yaw damper (rudder sum =
    # pedals + r, both in the pedal command's unit) taken out, A_bare = A - B_pedals e_r'
    linear = linearize_scenario(parse_scenario((SCENARIOS / "737-rudder-pulse.toml").read_text()))
    a = linear.A.copy()
    a[:, linear.state_names.index("velocities/r-rad_sec")] -= linear.B[:, linear.input_names.index("fcs/rudder-cmd-norm")]
    bare = classify_modes(dataclasses.replace(linear, A=a)).by_name("dutch roll")  # 2.042 rad/s, zeta 0.109
    fitted = {m["name"]: m for m in estimate["modes"]}["dutch roll"]
    assert fitted["omega_n_rad_s"] == pytest.approx(bare.omega_n_rad_s, rel=0.02)  # measured +0.2 %
    assert fitted["zeta"] == pytest.approx(bare.zeta, rel=0.10)  # measured +1.1 %


@pytest.mark.slow  # about 6 s: a 200-s flight and a linearization
def test_the_simulations_own_integration_error_is_explained(tmp_path):
    """The PSS doublet with JSBSim's default (rectangular) attitude integration at 120 Hz: its Dutch
    roll damping comes out 3.5 % below the linearization's (measured; 0.01 % with fourth-order
    integrators), beyond the bounds, and the notes say why."""
    text = (SCENARIOS / "pss-aileron-doublet.toml").read_text()
    integrators = next(line for line in text.splitlines() if line.startswith("integrators = "))
    run = run_scenario(parse_scenario(text.replace(integrators, ""), "pss-aileron-doublet"), tmp_path)
    result = analyse_run(run.run_dir).to_dict()
    zeta = next(r for r in result["comparison"]["rows"] if (r["mode"], r["quantity"]) == ("dutch roll", "zeta"))
    assert -5.0 < zeta["difference_percent"] < -2.0 and zeta["difference_in_std"] > 3.0, zeta
    assert any("beyond three standard errors" in n and "dutch roll zeta" in n for n in result["comparison"]["notes"])
    assert any("integrates rotational_position with rectangular" in n for n in result["notes"]), result["notes"]


def test_flying_qualities_of_the_f18(analysed):
    longitudinal = {c["criterion"]: c for c in analysed["f18-elevator-pulse.toml"]["flying_qualities"]["criteria"]}
    lateral = {c["criterion"]: c for c in analysed["f18-aileron-pulse.toml"]["flying_qualities"]["criteria"]}
    assert longitudinal["short-period damping"]["level"] == 1  # zeta 0.49 in 0.35..1.30
    assert longitudinal["phugoid damping"]["level"] == 1  # zeta 0.11 >= 0.04
    assert lateral["Dutch roll damping"]["level"] == 2  # zeta 0.145: below 0.19 (Level 1, category A)
    assert lateral["roll time constant [s]"]["level"] == 1  # 0.44 s <= 1.0 s


def test_n_alpha_from_the_trace(flown_scenario):
    trace = flown_scenario("f18-elevator-pulse").trace
    n_alpha, std = estimate_n_alpha(trace)
    # qbar S CL_alpha / W at Mach 0.3, 5000 ft = 5.73 g/rad; the regression over the
    # short-period window also sees thrust and drag changes: measured 5.97 (4 %)
    assert n_alpha == pytest.approx(5.73, rel=0.06)
    assert 0 < std < 0.05


def test_baseline_companion_run(tmp_path):
    text = (SCENARIOS / "f18-elevator-pulse.toml").read_text().replace("duration_s = 200.0", "duration_s = 200.0\nbaseline_run = true", 1)
    result = run_scenario(parse_scenario(text), tmp_path, after=(fly_baseline,))
    baseline = result.run_dir / "baseline"
    assert (baseline / "trace.parquet").is_file()
    assert json.loads((baseline / "run.json").read_text())["scenario"]["inputs"] == []
    # the companion run is also in memory, as flown (a sweep's mode results use it from there)
    assert result.baseline.run_dir == baseline and result.baseline.record.scenario["inputs"] == []
    assert result.baseline.trace.equals(read_trace(baseline)) and len(result.baseline.trace) == len(result.trace)
    analysis = analyse_run(result.run_dir, linearize=False).to_dict()
    assert "baseline companion run subtracted" in analysis["notes"]


def test_cli_modes(tmp_path, capsys, flown_scenario):
    run = flown_scenario("f18-elevator-doublet", copy_to=tmp_path)  # the command writes modes.json
    assert main(["modes", str(run.run_dir), "--json"]) == EXIT_OK
    result = json.loads(capsys.readouterr().out)
    assert result["estimates"][0]["axis"] == "longitudinal"
    assert (run.run_dir / "modes.json").is_file()
    assert main(["modes", str(run.run_dir), "--category", "C"]) == EXIT_OK
    out = capsys.readouterr().out
    assert "short period" in out and "Level" in out and "linearized" in out
    assert main(["modes", str(run.run_dir), "--bare-airframe", "--json"]) == EXIT_OK
    assert json.loads(capsys.readouterr().out)["estimates"][0]["identifies"] == "bare-airframe"
    assert main(["modes", str(tmp_path / "nothing-here")]) == EXIT_BAD_INPUT
    assert "not a run directory" in capsys.readouterr().err


def test_the_737_aileron_pulse_fitted_from_the_surfaces_is_flagged(flown_scenario, tmp_path, capsys):
    """The yaw damper alone moves the rudder: as an input it gives an unstable Dutch roll
    (measured: 0.53 rad/s, zeta -0.86), which must not come out as a confident answer."""
    run = flown_scenario("737-aileron-pulse", copy_to=tmp_path)
    result = analyse_run(run.run_dir, inputs="bare-airframe").to_dict()
    (estimate,) = result["estimates"]
    modes = {m["name"]: m for m in estimate["modes"]}
    unstable = [m for m in modes.values() if m["eigenvalue_real"] > 0]
    assert unstable and all(m["flags"] for m in unstable)
    # the unstable pole lands in the Dutch roll's slot or (with the roll slot started on ERA's real
    # pole, not on the Dutch roll's lower pole) in the spiral's: flagged as flipped either way
    assert all(any("stability flipped" in f for f in m["flags"]) for m in unstable)
    assert all(m["flags"] and m["omega_n_std_rad_s"] is None and m["time_constant_std_s"] is None
               for m in modes.values())
    assert not any(r["difference_in_std"] for r in result["comparison"]["rows"])
    assert not [c for c in result["flying_qualities"]["criteria"] if c["criterion"].startswith("Dutch roll")]
    assert main(["modes", str(run.run_dir), "--bare-airframe"]) == EXIT_OK
    assert "flagged" in capsys.readouterr().out


def test_the_compared_modes_are_unflagged_and_no_unflagged_mode_is_unstable(analysed):
    for name, compared in CASES:
        for estimate in analysed[name]["estimates"]:
            for mode in estimate["modes"]:
                if mode["name"] in compared:
                    assert not mode["flags"], (name, mode["name"], mode["flags"])
                if not mode["flags"]:
                    assert mode["eigenvalue_real"] < 0, (name, mode["name"])
                else:  # a flagged mode keeps no error bars
                    assert mode["omega_n_std_rad_s"] is None and mode["time_constant_std_s"] is None


def test_stateful_control_system_components_are_found_in_the_aircraft_files():
    def components(aircraft):
        text = F16_RUDDER_PULSE.replace('aircraft = "f16"', f'aircraft = "{aircraft}"')
        return stateful_fcs_components(scenario_aircraft(parse_scenario(text, "probe")).xml_path)

    assert components("f16")[:3] == ("pid fcs/roll-rate-pid", "pid fcs/g-load-pid", "pid fcs/yaw-load-pid")
    assert components("737") == ()  # its yaw damper is pure gains: the linearization holds it
    assert components("f18") == ("actuator fcs/elevator-actuator", "actuator fcs/aileron-actuator",
                                 "actuator fcs/rudder-actuator")


F16_RUDDER_PULSE = """[scenario]
name = "f16-rudder-pulse"
description = "stock F-16, 120 Hz, JSBSim's default attitude integration"
aircraft = "f16"
duration_s = 60.0

[initial]
altitude_ft = 10000.0
mach = 0.6

[[inputs]]
channel = "rudder"
shape = "pulse"
start_s = 1.0
duration_s = 2.0
amplitude_norm = 0.05
"""


@pytest.mark.slow  # about 5 s: a 60-s flight and a linearization
def test_the_notes_say_where_the_simulation_is_not_what_the_linearization_describes(tmp_path):
    """The stock F-16 (roll-rate, g and yaw PIDs in the loop) at 120 Hz with JSBSim's rectangular
    attitude integration: all three reasons why its trace's modes need not be the linearization's
    are in the notes (bench/stock_identification.py, at 480 Hz with fourth-order integrators,
    still finds its roll at 0.90 s against the linearization's 0.127 s)."""
    run = run_scenario(parse_scenario(F16_RUDDER_PULSE, "f16-rudder-pulse"), tmp_path)
    notes = analyse_run(run.run_dir).to_dict()["notes"]
    assert any("integrates rotational_position with rectangular" in n for n in notes), notes
    assert any("one frame (8.3 ms) old" in n and "--rate-check measures it" in n for n in notes), notes
    assert any("pid fcs/roll-rate-pid" in n and "no states" in n for n in notes), notes
