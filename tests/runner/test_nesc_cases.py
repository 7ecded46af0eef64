"""The NESC check cases against the NESC simulations' histories: within their spread, except where known.

Each shipped ``nesc-*`` scenario is flown and checked as ``sortie check`` does. A signal outside
the band the simulations span (widened by the manifest's tolerance) must be one the manifest
declares known outside (``[scenarios."NAME".known_outside]``, with its cause:
docs/validation/nesc.md, and a bound on how far outside it may be); any other signal leaving the band, a listed
one moving further out, or a listed one now within, fails.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from sortie.runner.record.manifest import MANIFEST_NAME, load_manifest
from sortie.runner.record.references import list_references
from sortie.runner.record.sources import read_sources_reference
from sortie.runner.studies.check import check_run

ROOT = Path(__file__).resolve().parents[2]
REFERENCES = ROOT / "references"
# the F-16 cases (nesc-1*-f16-*) are checked by tests/runner/test_nesc_f16_cases.py
CASES = sorted(path.stem for path in (ROOT / "scenarios").glob("nesc-*.toml") if "-f16-" not in path.stem)
MANIFEST = load_manifest(REFERENCES / MANIFEST_NAME)  # its known_outside: signal -> bound, cause


def test_the_eight_cases_are_shipped_with_their_sources():
    assert [name.split("-")[1] for name in CASES] == ["01", "02", "03", "06", "07", "08", "09", "10"]
    for name in CASES:
        assert name in list_references(REFERENCES)
        reference = read_sources_reference(REFERENCES, name)
        assert len(reference.traces) >= 5
        assert all("70754e6916afc206e8c0abb386d1a9c98bf8f561" in entry.origin for entry in reference.meta.sources)
        assert (reference.folder / "PROVENANCE.md").is_file()


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("name", CASES)
def test_case_lies_within_the_nesc_spread(name, tmp_path, flown_scenario):
    store = tmp_path / "references"  # a copy: a signal outside its band writes the obtained history beside it
    shutil.copytree(REFERENCES / name, store / name, ignore=shutil.ignore_patterns("obtained*", "*.png"))
    shutil.copy(REFERENCES / MANIFEST_NAME, store / MANIFEST_NAME)
    result = check_run(flown_scenario(name), store)  # the session's flight, only read
    report = result.report
    assert not report.missing_signals and report.span_note is None
    assert len(report.rows) == 14
    outside = {row.signal: row.outside_max for row in report.rows if not row.within}
    known = MANIFEST.known_outside_for(name)
    assert set(outside) == set(known), report.format_table(failing_only=True)  # none unlisted, none stale
    for signal, entry in known.items():
        assert outside[signal] <= entry.by, report.format_table(failing_only=True)
    assert result.passed and report.known_outside_signals == tuple(r.signal for r in report.rows if r.signal in known)
    assert result.plot_paths == () and result.obtained_path is None  # passing: nothing written beside it


@pytest.mark.jsbsim
def test_the_pytest_fixture_checks_a_multi_source_reference(scenario_regression):
    report = scenario_regression.check("nesc-06-sphere-ellipsoid")
    assert report.passed and len(report.sources) == 6
    assert report.row("position/geod-alt-ft").nearest_max_abs < 0.01  # ft, after 30 s and 15 000 ft of fall
