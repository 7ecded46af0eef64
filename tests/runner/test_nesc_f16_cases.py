"""The NESC F-16 cases (11, 12, 13.1 to 13.4) against the NESC simulations' histories.

As tests/runner/test_nesc_cases.py does for the other cases: each shipped ``nesc-*-f16-*``
scenario is flown and checked as ``sortie check`` does; a signal outside the band the three
simulations span (widened by the manifest's default tolerances) must be declared known outside
in the manifest, with its cause (docs/validation/nesc-f16.md) and a bound on how
far outside it may be; none declared may be within.
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest

from sortie.runner.flight.fdm import create_fdm, scenario_aircraft
from sortie.runner.flight.loop import US1976_SEA_LEVEL_PRESSURE_PSF, apply_initial_condition
from sortie.runner.flight.trim import trim_fdm
from sortie.runner.record.manifest import MANIFEST_NAME, load_manifest
from sortie.runner.record.sources import read_sources_reference
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import load_scenario, parse_scenario
from sortie.runner.studies.check import check_run
from sortie.trace import TIME_COLUMN

ROOT = Path(__file__).resolve().parents[2]
REFERENCES = ROOT / "references"
CASES = sorted(path.stem for path in (ROOT / "scenarios").glob("nesc-*-f16-*.toml"))
MANIFEST = load_manifest(REFERENCES / MANIFEST_NAME)  # its known_outside: signal -> bound, cause


def test_the_f16_cases_are_shipped_with_their_sources():
    assert [name.split("-")[1] for name in CASES] == ["11", "12", "13p1", "13p2", "13p3", "13p4"]
    for name in CASES:
        reference = read_sources_reference(REFERENCES, name)
        assert sorted(reference.traces) == ["sim-02", "sim-04", "sim-05"]  # the three that flew the F-16
        assert all("70754e6916afc206e8c0abb386d1a9c98bf8f561" in entry.origin for entry in reference.meta.sources)
        assert (reference.folder / "PROVENANCE.md").is_file()


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("name", CASES)
def test_f16_case_lies_within_the_nesc_spread_except_where_known(name, tmp_path, flown_scenario):
    store = tmp_path / "references"  # a copy: a signal outside its band writes the obtained history beside it
    shutil.copytree(REFERENCES / name, store / name, ignore=shutil.ignore_patterns("obtained*", "*.png"))
    shutil.copy(REFERENCES / MANIFEST_NAME, store / MANIFEST_NAME)
    result = check_run(flown_scenario(name), store,  # the session's flight, only read
                       plots=False)  # the plots cost 1 s per signal outside; bench/nesc_report.py draws them
    report = result.report
    assert not report.missing_signals
    assert report.span_result == "known outside"  # sims that wrote more than the case's duration
    outside = {row.signal: row.outside_max for row in report.rows if not row.within}
    known = MANIFEST.known_outside_for(name)
    assert known and set(outside) == set(known), report.format_table(failing_only=True)  # none unlisted, none stale
    for signal, entry in known.items():
        assert outside[signal] <= entry.by, report.format_table(failing_only=True)
    assert result.passed, report.format_table(failing_only=True)


def _trimmed_pitch_and_density(scenario, sea_level_pressure_scale: float) -> tuple[float, float]:
    pressure = {"atmosphere/P-sl-psf": US1976_SEA_LEVEL_PRESSURE_PSF * sea_level_pressure_scale}
    scenario = dataclasses.replace(scenario, initial=dataclasses.replace(scenario.initial, properties=pressure))
    model = scenario_aircraft(scenario)
    fdm = create_fdm(model, scenario.rate_hz)
    apply_initial_condition(fdm, scenario, model)
    trim_fdm(fdm, scenario.trim, model.name, scenario.name, scenario.initial.refine_with)
    return fdm["attitude/theta-deg"], fdm["atmosphere/rho-slugs_ft3"]


@pytest.mark.jsbsim
@pytest.mark.parametrize("name", ["nesc-11-f16-trim-subsonic", "nesc-12-f16-trim-supersonic"])
def test_the_trimmed_pitch_lies_above_sim_05s_by_the_density_alone(name):
    # the cause of cases 11 and 12's known-outside pitch (docs/validation/nesc-f16.md):
    # JSBSim's US 1976 density lies below sim-05's (2.5e-6 of itself at 10 013 ft, 7.4e-6 at 30 013 ft),
    # so the trim needs more angle of attack; with sim-05's density the trim is sim-05's
    scenario = load_scenario(ROOT / "scenarios" / f"{name}.toml")
    sim_05 = read_sources_reference(REFERENCES, name).traces["sim-05"]
    theta_05, rho_05 = sim_05["attitude/theta-deg"].iloc[0], sim_05["atmosphere/rho-slugs_ft3"].iloc[0]
    theta, rho = _trimmed_pitch_and_density(scenario, 1.0)
    assert 2e-6 < rho_05 / rho - 1.0 < 1e-5
    assert 3e-6 < theta - theta_05 < 1.2e-5  # measured: 1.0e-5 deg (case 11), 4.3e-6 deg (case 12)
    theta_matched, rho_matched = _trimmed_pitch_and_density(scenario, rho_05 / rho)
    assert rho_matched == pytest.approx(rho_05, rel=1e-12)
    assert abs(theta_matched - theta_05) < 1e-7  # measured: 2e-8 deg and 1.2e-8 deg


@pytest.mark.jsbsim
@pytest.mark.slow
def test_case_11s_vertical_speed_is_sim_05s_with_sim_05s_pitch_trim_residual(tmp_path):
    # the cause of case 11's known-outside vertical speed (docs/validation/nesc-f16.md):
    # sim-05's trim leaves a pitch acceleration of -3.9e-8 rad/s^2 (sortie's 1e-15), as sortie's does with
    # its pitch trim 8.8e-9 further nose-down (fitted to sim-05 over the 180 s); its phugoid is then sim-05's
    # (over 30 s: the largest difference is there by 20 s)
    name = "nesc-11-f16-trim-subsonic"
    text = (ROOT / "scenarios" / f"{name}.toml").read_text(encoding="utf-8").replace("duration_s = 180.0", "duration_s = 30.0")
    scenario = load_scenario(ROOT / "scenarios" / f"{name}.toml")
    model = scenario_aircraft(scenario)
    fdm = create_fdm(model, scenario.rate_hz)
    apply_initial_condition(fdm, scenario, model)
    trim_fdm(fdm, scenario.trim, model.name, name, scenario.initial.refine_with)
    pitch_trim = fdm["fcs/pitch-trim-cmd-norm"] + 8.8e-9
    residual = f'\n[[events]]\nname = "sim-05 trim residual"\nat_s = 0.0\nset = {{ "fcs/pitch-trim-cmd-norm" = {pitch_trim!r} }}\n'
    sim_05 = read_sources_reference(REFERENCES, name).traces["sim-05"]
    sim_05 = sim_05[sim_05[TIME_COLUMN] <= 30.0]
    largest = {}
    for key, variant in (("as shipped", text), ("with the residual", text + residual)):
        trace = run_scenario(parse_scenario(variant, name), tmp_path / key.replace(" ", "-")).trace
        flown = np.interp(sim_05[TIME_COLUMN], trace[TIME_COLUMN], trace["velocities/v-down-fps"])
        largest[key] = np.max(np.abs(flown - sim_05["velocities/v-down-fps"]))
    assert largest["as shipped"] > 2e-5  # measured: 3.5e-5 ft/s
    assert largest["with the residual"] < 3e-6  # measured: 1.7e-6 ft/s


AB4 = 'rotational = "adams-bashforth-4", translational = "adams-bashforth-4"'
AB2 = 'rotational = "adams-bashforth-2", translational = "adams-bashforth-2"'


@pytest.mark.jsbsim
@pytest.mark.parametrize(("name", "ab2_rate_hz"), [("nesc-11-f16-trim-subsonic", 90.0), ("nesc-12-f16-trim-supersonic", 170.0)])
def test_sim_05s_roll_and_yaw_rates_are_sortie_flown_with_a_second_order_integrator(name, ab2_rate_hz, tmp_path):
    # the cause of cases 11 and 12's known-outside roll and yaw rates (docs/validation/nesc-f16.md):
    # sim-05's lateral transient differs from sortie's (1000 Hz, 4th-order Adams-Bashforth: converged) as a
    # second-order integrator's leading error; flown with JSBSim's 2nd-order Adams-Bashforth at 90 Hz (case 11) and
    # 170 Hz (case 12) sortie follows sim-05 to 4-13 % of the difference (first 12 s: the transient)
    text = (ROOT / "scenarios" / f"{name}.toml").read_text(encoding="utf-8").replace("duration_s = 180.0", "duration_s = 12.0")
    assert AB4 in text and "rate_hz = 1000.0" in text
    coarse = text.replace(AB4, AB2).replace("rate_hz = 1000.0", f"rate_hz = {ab2_rate_hz}")
    sim_05 = read_sources_reference(REFERENCES, name).traces["sim-05"]
    sim_05 = sim_05[sim_05[TIME_COLUMN] <= 12.0]
    rms = {}
    for key, variant in (("as shipped", text), ("second order", coarse)):
        trace = run_scenario(parse_scenario(variant, name), tmp_path / key.replace(" ", "-")).trace
        for signal in ("velocities/pi-rad_sec", "velocities/ri-rad_sec"):
            flown = np.interp(sim_05[TIME_COLUMN], trace[TIME_COLUMN], trace[signal])
            rms[key, signal] = np.sqrt(np.mean((flown - sim_05[signal]) ** 2))
    for signal in ("velocities/pi-rad_sec", "velocities/ri-rad_sec"):
        assert rms["as shipped", signal] > 2e-8  # measured (case 11, 12): p 9.9e-8, 2.1e-7; r 4.1e-8, 1.1e-7 rad/s
        assert rms["second order", signal] < 0.2 * rms["as shipped", signal]  # measured: p 0.10, 0.037; r 0.13, 0.045 of it
