"""``references/manifest.toml``: known-outside declarations of multi-source references (``docs/regression.md``)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from sortie.analysis.multi_source import KnownOutside
from sortie.errors import AnalysisError
from sortie.runner.record.manifest import MANIFEST_NAME, load_manifest

ROOT = Path(__file__).resolve().parents[2]
HEAD = '[scenarios."nesc-03-tumbling-brick-damped".known_outside]\n'


def test_known_outside_is_read_per_scenario(tmp_path):
    path = tmp_path / MANIFEST_NAME
    path.write_text(HEAD + '"attitude/phi-deg" = { by = 2e-4, cause = "the density aloft" }\n'
                    '"velocities/ri-rad_sec" = { by = 4, cause = "rates" }\n', encoding="utf-8")
    manifest = load_manifest(path)
    assert dict(manifest.known_outside_for("nesc-03-tumbling-brick-damped")) == {
        "attitude/phi-deg": KnownOutside(2e-4, "the density aloft"), "velocities/ri-rad_sec": KnownOutside(4.0, "rates")}
    assert dict(manifest.known_outside_for("nesc-01-dropped-sphere")) == {}


def test_known_early_end_is_read_per_scenario(tmp_path):
    path = tmp_path / MANIFEST_NAME
    path.write_text('[scenarios.nesc-11]\nknown_early_end = { by = 20, cause = "sim-02 wrote 200 s" }\n', encoding="utf-8")
    manifest = load_manifest(path)
    assert manifest.known_early_end_for("nesc-11") == KnownOutside(20.0, "sim-02 wrote 200 s")
    assert manifest.known_early_end_for("nesc-12") is None
    path.write_text('[scenarios.nesc-11]\nknown_early_end = { by = 0, cause = "c" }\n', encoding="utf-8")
    with pytest.raises(AnalysisError, match=rf"^{re.escape(str(path))}: scenarios\.nesc-11\.known_early_end\.by: value 0 "
                                            r"is out of range; expected a finite number > 0$"):
        load_manifest(path)


def test_the_shipped_manifest_declares_the_nesc_known_outside():
    manifest = load_manifest(ROOT / "references" / MANIFEST_NAME)
    known = {name for name in manifest.scenarios if manifest.known_outside_for(name)}
    assert "nesc-03-tumbling-brick-damped" in known and all(name.startswith("nesc-") for name in known)
    assert all(entry.by > 0 and entry.cause.strip() for name in known for entry in manifest.known_outside_for(name).values())


@pytest.mark.parametrize("entry, message", [
    ('"attitude/phi-deg" = { by = 0.0, cause = "c" }',
     r'\.known_outside\."attitude/phi-deg"\.by: value 0\.0 is out of range; expected a finite number > 0$'),
    ('"attitude/phi-deg" = { by = -1e-4, cause = "c" }',
     r'\.known_outside\."attitude/phi-deg"\.by: value -0\.0001 is out of range; expected a finite number > 0$'),
    ('"attitude/phi-deg" = { by = "2e-4", cause = "c" }',
     r"\.known_outside\.\"attitude/phi-deg\"\.by: value '2e-4' is not a number; expected a finite number > 0$"),
    ('"attitude/phi-deg" = { by = 2e-4, cause = "" }',
     r"\.known_outside\.\"attitude/phi-deg\"\.cause: value '' is empty; expected a non-empty string \(the cause\)$"),
    ('"attitude/phi-deg" = { by = 2e-4 }',
     r"\.known_outside\.\"attitude/phi-deg\"\.cause: missing required key 'cause' in a known-outside entry$"),
    ('"attitude/phi-deg" = { by = 2e-4, cause = "c", bound = 1 }',
     r"\.known_outside\.\"attitude/phi-deg\"\.bound: unknown key 'bound' \(value 1\); valid keys in a "
     r"known-outside entry: by, cause$"),
    ('"attitude/phi-deg" = 2e-4',
     r"\.known_outside\.\"attitude/phi-deg\": value 0\.0002 is not a table; expected a table with keys by, cause$"),
])
def test_a_bad_known_outside_entry_is_a_one_line_error(tmp_path, entry, message):
    path = tmp_path / MANIFEST_NAME
    path.write_text(HEAD + entry + "\n", encoding="utf-8")
    with pytest.raises(AnalysisError) as error:
        load_manifest(path)
    text = str(error.value)
    assert "\n" not in text
    assert re.match(f"^{re.escape(str(path))}: scenarios\\.nesc-03-tumbling-brick-damped{message}", text), text


def test_known_outside_must_be_a_table(tmp_path):
    path = tmp_path / MANIFEST_NAME
    path.write_text('[scenarios."nesc-03"]\nknown_outside = ["attitude/phi-deg"]\n', encoding="utf-8")
    with pytest.raises(AnalysisError, match=r"scenarios\.nesc-03\.known_outside: value \['attitude/phi-deg'\] "
                                            r"is not a table; expected a table of signal = \{ by"):
        load_manifest(path)
    path.write_text('[scenarios."nesc-03".known_outsdie]\n', encoding="utf-8")
    with pytest.raises(AnalysisError, match=r"unknown key 'known_outsdie' \(value \{\}\); did you mean 'known_outside'\?"):
        load_manifest(path)
