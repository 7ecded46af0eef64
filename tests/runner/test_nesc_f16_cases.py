"""The NESC F-16 cases (11, 12, 13.1 to 13.4) against the NESC simulations' histories.

As tests/runner/test_nesc_cases.py does for the other cases: each shipped ``nesc-*-f16-*``
scenario is flown and checked as ``sortie check`` does; a signal outside the band the three
simulations span (widened by the manifest's default tolerances) must be listed here with its
cause (README, "DAVE-ML models and the NESC F-16") and a bound on how far outside it may be.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from sortie.runner.record.manifest import MANIFEST_NAME
from sortie.runner.record.sources import read_sources_reference
from sortie.runner.scenario.parse import load_scenario
from sortie.runner.studies.check import check_scenario_reference

ROOT = Path(__file__).resolve().parents[2]
REFERENCES = ROOT / "references"
CASES = sorted(path.stem for path in (ROOT / "scenarios").glob("nesc-*-f16-*.toml"))
# JSBSim's US 1976 density aloft lies about 2e-6 of itself below sim-05's (README, NESC check cases, case 3):
# up to 2.4e-9 slug/ft^3 here
_DENSITY = {"atmosphere/rho-slugs_ft3": 3e-9}
# signal -> how far outside the widened band it may be [its unit]
KNOWN_OUTSIDE = {
    # level flight: sortie follows sim-05 to 1.4e-5 deg of pitch and 1e-3 ft over 180 s; where sims 04 and 05
    # agree to 1e-5 the band is that narrow and sortie lies just beyond it (not explained further)
    "nesc-11-f16-trim-subsonic": {"velocities/v-down-fps": 5e-6, "attitude/theta-deg": 2e-5,
                                  "velocities/pi-rad_sec": 4e-7, "velocities/ri-rad_sec": 2e-7},
    "nesc-12-f16-trim-supersonic": {"velocities/v-down-fps": 1e-5, "attitude/theta-deg": 1e-5,
                                    "velocities/pi-rad_sec": 1e-6, "velocities/ri-rad_sec": 6e-7, **_DENSITY},
    # autopilot steps: the surfaces saturate and the state moves fast just after the step, where a
    # sample-time offset of 1 ms moves pitch by 0.02 deg; ground speed leaves the band by 0.01 to 0.04 ft/s
    # from the start (not explained)
    "nesc-13p1-f16-altitude-change": {
        "velocities/v-north-fps": 0.02, "velocities/v-down-fps": 0.15, "attitude/phi-deg": 2e-4,
        "attitude/theta-deg": 0.025, "attitude/psi-deg": 5e-5, "velocities/pi-rad_sec": 6e-6,
        "velocities/qi-rad_sec": 0.007, "velocities/ri-rad_sec": 6e-6, "velocities/vtrue-kts": 0.06, **_DENSITY},
    "nesc-13p2-f16-airspeed-change": {
        "velocities/v-north-fps": 0.03, "velocities/v-east-fps": 0.03, "velocities/v-down-fps": 1e-4,
        "attitude/theta-deg": 0.004, "velocities/pi-rad_sec": 1e-7, "velocities/qi-rad_sec": 2e-6,
        "velocities/ri-rad_sec": 2e-7, "velocities/vtrue-kts": 0.025, **_DENSITY},
    "nesc-13p3-f16-heading-change": {
        "velocities/v-north-fps": 0.05, "velocities/v-east-fps": 0.06, "velocities/v-down-fps": 0.025,
        "attitude/phi-deg": 0.004, "attitude/theta-deg": 0.006, "attitude/psi-deg": 0.015,
        "velocities/pi-rad_sec": 0.002, "velocities/qi-rad_sec": 4e-4, "velocities/ri-rad_sec": 1e-3,
        "velocities/vtrue-kts": 0.01, **_DENSITY},
    # the course offset: sortie turns onto the new course with sim-05 to 0.7 deg of bank and 0.13 deg of
    # heading; the ground speed leaves the band by up to 0.17 ft/s in the turns (not explained)
    "nesc-13p4-f16-lateral-offset": {
        "velocities/v-north-fps": 0.25, "velocities/v-east-fps": 0.25, "velocities/v-down-fps": 0.05,
        "attitude/phi-deg": 0.15, "attitude/theta-deg": 0.012, "attitude/psi-deg": 0.2,
        "velocities/pi-rad_sec": 0.005, "velocities/qi-rad_sec": 0.006, "velocities/ri-rad_sec": 0.02,
        "velocities/vtrue-kts": 0.01, **_DENSITY},
}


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
def test_f16_case_lies_within_the_nesc_spread_except_where_known(name, tmp_path):
    store = tmp_path / "references"  # a copy: a signal outside its band writes the obtained history beside it
    shutil.copytree(REFERENCES / name, store / name, ignore=shutil.ignore_patterns("obtained*", "*.png"))
    shutil.copy(REFERENCES / MANIFEST_NAME, store / MANIFEST_NAME)
    result = check_scenario_reference(load_scenario(ROOT / "scenarios" / f"{name}.toml"), store, tmp_path / "runs",
                                      plots=False)  # the plots cost 1 s per signal outside; bench/nesc_report.py draws them
    report = result.report
    assert not report.missing_signals
    outside = {row.signal: row.outside_max for row in report.rows if not row.within}
    known = KNOWN_OUTSIDE[name]
    assert set(outside) == set(known), report.format_table(failing_only=True)
    for signal, bound in known.items():
        assert outside[signal] <= bound, report.format_table(failing_only=True)
