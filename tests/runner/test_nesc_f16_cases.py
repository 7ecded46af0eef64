"""The NESC F-16 cases (11, 12, 13.1 to 13.4) against the NESC simulations' histories.

As tests/runner/test_nesc_cases.py does for the other cases: each shipped ``nesc-*-f16-*``
scenario is flown and checked as ``sortie check`` does; a signal outside the band the three
simulations span (widened by the manifest's default tolerances) must be declared known outside
in the manifest, with its cause (README, "DAVE-ML models and the NESC F-16") and a bound on how
far outside it may be; none declared may be within.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from sortie.runner.record.manifest import MANIFEST_NAME, load_manifest
from sortie.runner.record.sources import read_sources_reference
from sortie.runner.scenario.parse import load_scenario
from sortie.runner.studies.check import check_scenario_reference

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
def test_f16_case_lies_within_the_nesc_spread_except_where_known(name, tmp_path):
    store = tmp_path / "references"  # a copy: a signal outside its band writes the obtained history beside it
    shutil.copytree(REFERENCES / name, store / name, ignore=shutil.ignore_patterns("obtained*", "*.png"))
    shutil.copy(REFERENCES / MANIFEST_NAME, store / MANIFEST_NAME)
    result = check_scenario_reference(load_scenario(ROOT / "scenarios" / f"{name}.toml"), store, tmp_path / "runs",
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
