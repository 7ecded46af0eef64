"""JSBSim's linear model at a scenario's trim: its modes, its bookkeeping, and the CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.signal import lsim

from sortie.analysis.linear_modes import classify_modes
from sortie.analysis.mode_names import ModeName
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_OK
from sortie.runner.flight.fdm import create_fdm, resolve_aircraft
from sortie.runner.flight.linearize import linearize_fdm, linearize_scenario
from sortie.runner.flight.loop import apply_initial_condition
from sortie.runner.flight.trim import trim_fdm
from sortie.runner.scenario.parse import load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[2]
F18_SCENARIO = ROOT / "scenarios" / "f18-elevator-pulse.toml"
PSS_SCENARIO = ROOT / "scenarios" / "pss-aileron-roll.toml"
KINEMATIC = ("attitude/psi-rad", "position/lat-gc-rad", "position/long-gc-rad")


@pytest.fixture(scope="module")
def f18_model():
    return linearize_scenario(load_scenario(F18_SCENARIO))


@pytest.fixture(scope="module")
def pss_model():
    return linearize_scenario(load_scenario(PSS_SCENARIO))


def _trimmed_fdm(scenario_path: Path):
    scenario = load_scenario(scenario_path)
    model = resolve_aircraft(scenario.aircraft)
    fdm = create_fdm(model, scenario.rate_hz)
    apply_initial_condition(fdm, scenario, model)
    trim_fdm(fdm, scenario.trim, model.name, "test")
    return fdm, scenario


@pytest.mark.jsbsim
def test_states_are_named_by_property_and_cover_the_modes(f18_model):
    assert f18_model.state_names == (
        "velocities/vt-fps", "aero/alpha-rad", "attitude/theta-rad", "velocities/q-rad_sec", "aero/beta-rad",
        "attitude/phi-rad", "velocities/p-rad_sec", "attitude/psi-rad", "velocities/r-rad_sec",
        "position/lat-gc-rad", "position/long-gc-rad", "position/h-sl-ft",
    )
    assert f18_model.input_names == ("fcs/throttle-cmd-norm", "fcs/aileron-cmd-norm", "fcs/elevator-cmd-norm",
                                     "fcs/rudder-cmd-norm")
    assert_allclose(f18_model.C, np.eye(12), atol=1e-4)  # outputs are the states (C by finite differences)
    condition = f18_model.condition
    assert condition["scenario_name"] == "f18-elevator-pulse" and condition["aircraft"] == "f18"
    assert condition["provenance"]["scenario_hash"] == load_scenario(F18_SCENARIO).scenario_hash()
    assert_allclose(condition["x0"]["velocities/vt-fps"], condition["trim"]["state"]["vt_fps"], rtol=1e-9)
    # Z-force and pitching moment from angle of attack have the signs of a stable airplane
    i_alpha, i_q = f18_model.state_index("aero/alpha-rad"), f18_model.state_index("velocities/q-rad_sec")
    assert f18_model.A[i_alpha, i_alpha] < 0 and f18_model.A[i_q, i_alpha] < 0 and f18_model.A[i_q, i_q] < 0


@pytest.mark.jsbsim
def test_f18_modes(f18_model):
    modes = classify_modes(f18_model)
    assert modes.names() == (ModeName.SHORT_PERIOD, ModeName.PHUGOID, ModeName.DUTCH_ROLL, ModeName.ROLL, ModeName.SPIRAL,
                             "other: position/h-sl-ft")
    assert modes.dropped_states == KINEMATIC
    # Measured (jsbsim 1.3.3): short period -0.5005 +- 0.9196j (wn 1.047 rad/s, zeta 0.478);
    # phugoid -0.01348 +- 0.1227j (period 51.2 s, zeta 0.109); Dutch roll -0.1405 +- 0.9502j
    # (wn 0.961, zeta 0.146); roll -2.285 (tau 0.438 s); spiral -0.00163 (tau 613 s); height
    # mode -0.00177. Reference ranges (aircraft-data.md): short period 0.8-1.3 / 0.4-0.6, phugoid
    # 40-65 s, Dutch roll 0.7-1.5 / 0.05-0.3. The bounds below are ~5 % around the measurement.
    sp, ph, dr = (modes.by_name(n) for n in (ModeName.SHORT_PERIOD, ModeName.PHUGOID, ModeName.DUTCH_ROLL))
    assert 1.00 < sp.omega_n_rad_s < 1.10 and 0.45 < sp.zeta < 0.50
    assert 49.0 < ph.period_s < 54.0 and 0.09 < ph.zeta < 0.13
    assert 0.92 < dr.omega_n_rad_s < 1.00 and 0.13 < dr.zeta < 0.16
    roll, spiral = modes.by_name(ModeName.ROLL), modes.by_name(ModeName.SPIRAL)
    assert not roll.is_complex and 0.41 < roll.time_constant_s < 0.46
    # the spiral root is tiny and sensitive (neutral-ish): real, stable, time constant of minutes
    assert not spiral.is_complex and 300.0 < spiral.time_constant_s < 1200.0
    assert sp.participation["alpha_q"] > 0.9 and ph.participation["u_theta"] > 0.85
    assert dr.participation["beta_r"] > 0.8 and roll.participation["p"] > 0.9 and spiral.participation["phi"] > 0.7


@pytest.mark.jsbsim
def test_pss_modes(pss_model):
    modes = classify_modes(pss_model)
    assert set(modes.names()) >= {ModeName.SHORT_PERIOD, ModeName.PHUGOID, ModeName.DUTCH_ROLL, ModeName.ROLL,
                                  ModeName.SPIRAL}
    # Measured (jsbsim 1.3.3, Mach 0.6, 25 000 ft): short period -1.321 +- 2.984j (wn 3.263,
    # zeta 0.405); phugoid period 84.5 s (zeta 0.082); Dutch roll -0.1696 +- 1.683j (wn 1.692,
    # zeta 0.100); roll -11.72 (tau 0.0853 s, the large C_l_delta_a / C_lp airplane); spiral
    # -0.01173 (tau 85 s). Bounds ~5 % around these.
    sp, ph, dr = (modes.by_name(n) for n in (ModeName.SHORT_PERIOD, ModeName.PHUGOID, ModeName.DUTCH_ROLL))
    assert 3.10 < sp.omega_n_rad_s < 3.43 and 0.385 < sp.zeta < 0.425
    assert 80.0 < ph.period_s < 89.0
    assert 1.61 < dr.omega_n_rad_s < 1.78 and 0.09 < dr.zeta < 0.11
    assert 0.081 < modes.by_name(ModeName.ROLL).time_constant_s < 0.090
    assert 70.0 < modes.by_name(ModeName.SPIRAL).time_constant_s < 100.0


@pytest.mark.jsbsim
def test_time_step_and_state_are_restored():
    fdm, scenario = _trimmed_fdm(F18_SCENARIO)
    props = ("aero/alpha-rad", "velocities/vt-fps", "attitude/theta-rad", "position/h-sl-ft", "velocities/q-rad_sec")
    before = [fdm[p] for p in props]
    model = linearize_fdm(fdm)
    assert fdm.get_delta_t() == pytest.approx(1.0 / scenario.rate_hz, rel=1e-15)  # FGLinearization leaves 0
    assert_allclose([fdm[p] for p in props], before, rtol=1e-9, atol=1e-9)
    t0 = fdm.get_sim_time()
    for _ in range(120):
        fdm.run()
    assert fdm.get_sim_time() - t0 == pytest.approx(1.0, rel=1e-9)  # it flies on at the scenario's rate
    assert abs(fdm["aero/alpha-rad"] - before[0]) < 1e-4  # and stays trimmed
    assert model.A.shape == (12, 12)


@pytest.mark.jsbsim
def test_linear_model_matches_a_small_nonlinear_response():
    """Cross-consistency: a 0.01 elevator-command pulse of 0.5 s, 20 s, linear vs JSBSim.

    Measured differences, as fractions of each signal's peak: alpha 1.3 %, q 2.3 %, theta 1.6 %,
    vt 4.3 %, h 3.7 % (sample-and-hold timing of the pulse and residual nonlinearity).
    """
    fdm, scenario = _trimmed_fdm(F18_SCENARIO)
    props = ("aero/alpha-rad", "velocities/q-rad_sec", "attitude/theta-rad", "velocities/vt-fps", "position/h-sl-ft")
    trim_values = np.array([fdm[p] for p in props])
    model = linearize_fdm(fdm)
    elevator = fdm["fcs/elevator-cmd-norm"]
    amplitude, duration_s, end_s, dt = 0.01, 0.5, 20.0, 1.0 / scenario.rate_hz
    steps = round(end_s / dt)
    time_s = np.arange(steps + 1) * dt
    nonlinear = []
    for k in range(steps + 1):
        nonlinear.append([fdm[p] for p in props])
        fdm["fcs/elevator-cmd-norm"] = elevator + (amplitude if (k + 1) * dt <= duration_s + 1e-9 else 0.0)
        fdm.run()
    nonlinear = np.array(nonlinear) - trim_values
    kept = [s for s in model.state_names if s not in KINEMATIC]
    sub = model.subsystem(kept)
    u = np.zeros((steps + 1, len(model.input_names)))
    u[:, model.input_names.index("fcs/elevator-cmd-norm")] = np.where(time_s < duration_s - 1e-9, amplitude, 0.0)
    n = len(kept)
    _, _, x = lsim((sub.A, sub.B, np.eye(n), np.zeros((n, u.shape[1]))), u, time_s)
    for i, prop in enumerate(props):
        peak = np.max(np.abs(nonlinear[:, i]))
        error = np.max(np.abs(x[:, kept.index(prop)] - nonlinear[:, i]))
        assert error < 0.06 * peak, f"{prop}: linear vs nonlinear differ by {error / peak:.1%} of the peak"


@pytest.mark.jsbsim
def test_stock_aircraft_linearizes_and_classifies():
    scenario = parse_scenario("""
[scenario]
name = "c172p-linearize"
description = "Cessna 172P in level cruise, for its linear model"
aircraft = "c172p"
duration_s = 1.0
trim = "level"

[initial]
altitude_ft = 4000.0
airspeed_kts = 100.0
""")
    modes = classify_modes(linearize_scenario(scenario))
    # Measured: short period 6.65 rad/s / 0.606, phugoid 24.9 s / 0.103, Dutch roll 2.31 / 0.188,
    # roll tau 0.155 s, spiral tau 47.7 s; the engine's rpm state gives "other: Rpm0" (7.9 s).
    assert set(modes.names()) >= {ModeName.SHORT_PERIOD, ModeName.PHUGOID, ModeName.DUTCH_ROLL, ModeName.ROLL,
                                  ModeName.SPIRAL}
    assert 6.3 < modes.by_name(ModeName.SHORT_PERIOD).omega_n_rad_s < 7.0
    assert 23.5 < modes.by_name(ModeName.PHUGOID).period_s < 26.5
    assert 2.2 < modes.by_name(ModeName.DUTCH_ROLL).omega_n_rad_s < 2.45
    assert 0.14 < modes.by_name(ModeName.ROLL).time_constant_s < 0.17
    assert modes.condition["aircraft"] == "c172p"


@pytest.mark.jsbsim
def test_cli_json(capsys):
    assert main(["linearize", str(F18_SCENARIO), "--json"]) == EXIT_OK
    data = json.loads(capsys.readouterr().out)  # nothing but JSON on stdout
    assert len(data["model"]["A"]) == 12 and data["model"]["state_names"][1] == "aero/alpha-rad"
    names = [m["name"] for m in data["modes"]["modes"]]
    assert names[:5] == [ModeName.SHORT_PERIOD, ModeName.PHUGOID, ModeName.DUTCH_ROLL, ModeName.ROLL, ModeName.SPIRAL]
    sp = data["modes"]["modes"][0]
    assert 1.00 < sp["omega_n_rad_s"] < 1.10
    assert math.isclose(sp["eigenvalue"]["real"], -sp["zeta"] * sp["omega_n_rad_s"], rel_tol=1e-12)


@pytest.mark.jsbsim
def test_cli_table(capsys):
    assert main(["linearize", str(PSS_SCENARIO)]) == EXIT_OK
    out = capsys.readouterr().out
    assert "pss-aileron-roll (pss)" in out and "alpha_deg" in out
    assert "short period" in out and "dutch roll" in out and "spiral" in out


def test_cli_missing_scenario_is_bad_input(capsys, tmp_path):
    assert main(["linearize", str(tmp_path / "nope.toml")]) == EXIT_BAD_INPUT
    assert "no such scenario file" in capsys.readouterr().err


STOCK_AT = """[scenario]
name = "{aircraft}-column"
description = "the rigid-body columns differentiated again"
aircraft = "{aircraft}"
duration_s = 10.0
rate_hz = 480.0

[initial]
altitude_ft = {altitude}
{speed}
"""


@pytest.mark.jsbsim
def test_the_columns_differentiated_again_find_the_thrust_jsbsims_misses_on_the_c172p():
    from sortie.analysis.reference_reliability import check_columns

    # the stock c172p at 7200 ft, 86.82 kt (the survey's seed 5): JSBSim's d(vt)/dt per ft/s carries the
    # propeller's thrust wrongly, and its phugoid zeta (0.0772) is not the flight's (0.0658, fitted)
    c172p = linearize_scenario(parse_scenario(STOCK_AT.format(aircraft="c172p", altitude=7200.0,
                                                              speed="airspeed_kts = 86.82"), "c172p"))
    check = check_columns(c172p, classify_modes(c172p))
    vt = check.moved["velocities/vt-fps"]["velocities/vt-fps"]
    assert abs(vt["redifferentiated"] - vt["jsbsim"]) > 0.1 * abs(vt["jsbsim"])  # measured -0.0517 against -0.0585
    assert "aero/alpha-rad" not in check.moved and "velocities/q-rad_sec" not in check.moved  # no thrust in them
    assert "phugoid zeta" in check.unreliable and check.value("phugoid", "zeta") < 0.9 * \
        check.values["phugoid"]["zeta"][0]
    assert check.reliable("short period") and check.reliable("dutch roll")
    # a jet without a lift that depends on alphadot: the same columns, nothing moved
    b747 = linearize_scenario(parse_scenario(STOCK_AT.format(aircraft="B747", altitude=14300.0,
                                                             speed="mach = 0.5656"), "B747"))
    jet = check_columns(b747, classify_modes(b747))
    assert jet.unreliable == () and jet.moved == {}


F15_AT_SEED_61 = {"altitude": 13400.0, "speed": "mach = 0.575"}


def _f15_without_lift_from_alphadot(folder: Path) -> str:
    """A copy of the stock f15 in ``folder`` with its CLadot coefficient (17.2232) set to zero."""
    from sortie.runner.flight.fdm import JSBSIM_ROOT

    text = (JSBSIM_ROOT / "aircraft" / "f15" / "f15.xml").read_text()
    start = text.index('name="aero/coefficient/CLadot"')
    end = text.index("<value>17.2232</value>", start)
    (folder / "f15-no-cladot").mkdir()
    (folder / "f15-no-cladot" / "f15-no-cladot.xml").write_text(text[:end] + "<value>0.0</value>" +
                                                                 text[end + len("<value>17.2232</value>"):])
    return "f15-no-cladot"


@pytest.mark.jsbsim
def test_the_columns_differentiated_again_converge_the_f15s_lift_from_alphadot(tmp_path, monkeypatch):
    from sortie.analysis.reference_reliability import check_columns
    from sortie.runner.flight import fdm as fdm_module

    # the stock f15's lift depends on alphadot (CLadot 17.2), which depends on the lift: JSBSim's settling
    # stops before that loop converges, and its d(alphadot)/dq comes out 1.064 where it is 1 (alphadot = q
    # + lift terms); its short period 2.81 rad/s, the columns differentiated again 2.724, flown at small
    # amplitude 2.731 (survey seed 61)
    f15 = linearize_scenario(parse_scenario(STOCK_AT.format(aircraft="f15", **F15_AT_SEED_61), "f15"))
    check = check_columns(f15, classify_modes(f15))
    alphadot_per_q = check.moved["velocities/q-rad_sec"]["aero/alpha-rad"]
    assert alphadot_per_q["jsbsim"] > 1.03 and alphadot_per_q["redifferentiated"] == pytest.approx(1.0, abs=1e-6)
    assert "short period omega_n_rad_s" in check.unreliable
    assert check.value("short period", "omega_n_rad_s") == pytest.approx(2.724, abs=0.005)
    # the same aircraft without CLadot: JSBSim's columns and the runner's agree, the short period reliable
    monkeypatch.setattr(fdm_module, "AIRCRAFT_DIR", tmp_path)
    name = _f15_without_lift_from_alphadot(tmp_path)
    plain = linearize_scenario(parse_scenario(STOCK_AT.format(aircraft=name, **F15_AT_SEED_61), name))
    control = check_columns(plain, classify_modes(plain))
    assert "aero/alpha-rad" not in control.moved and "velocities/q-rad_sec" not in control.moved
    assert control.reliable("short period")
    assert abs(control.differences_percent["short period omega_n_rad_s"]) < 1e-4
