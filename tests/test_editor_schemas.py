"""The editor schemas (``sortie schema``, docs/schemas.md): generated from the declared keys, named by
every shipped file's ``#:schema`` line, and checked with the real ``taplo`` command-line tool.

The schema must accept every file sortie accepts, and reject what sortie rejects wherever JSON
Schema can say it; the rules it cannot (between keys or files) are :data:`CROSS_FIELD_CASES` here
and the list in docs/schemas.md.
"""

from __future__ import annotations

import importlib.util
import json
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sortie.errors import SortieError
from sortie.io import to_json
from sortie.runner.cli import main
from sortie.runner.cli.schema import SCHEMA_DIR, SCHEMA_KINDS, file_schema, schema_file_name
from sortie.runner.scenario.parse import parse_scenario
from sortie.schema import SCHEMA_DIRECTIVE as DIRECTIVE

ROOT = Path(__file__).resolve().parents[1]
TAPLO = shutil.which("taplo") or str(Path(sys.executable).with_name("taplo"))


def load_module(relative: str):
    spec = importlib.util.spec_from_file_location(Path(relative).stem + "_for_schemas", ROOT / relative)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


STAMP = load_module("scripts/stamp_schema_directive.py")
SCENARIO_TESTS = load_module("tests/runner/test_scenario.py")
FUZZ = load_module("tests/test_fuzz_inputs.py")


def shipped_files() -> list[tuple[Path, str]]:
    return [(path, kind) for pattern, kind in STAMP.SHIPPED.items() for path in sorted(ROOT.glob(pattern))]


def taplo_lint(*paths: Path) -> subprocess.CompletedProcess:
    """``taplo lint`` of ``paths``, each against the schema its ``#:schema`` line names."""
    return subprocess.run([TAPLO, "lint", "--no-auto-config", *map(str, paths)], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)


def schema_errors(result: subprocess.CompletedProcess) -> list[str]:
    return sorted({line for line in result.stderr.splitlines() if line.startswith("error")})


def with_directive(text: str, kind: str = "scenario") -> str:
    return f"{DIRECTIVE}{ROOT / SCHEMA_DIR / schema_file_name(kind)}\n{text}"


@pytest.mark.parametrize("kind", SCHEMA_KINDS)
def test_checked_in_schema_is_the_generated_one(kind: str) -> None:
    path = ROOT / SCHEMA_DIR / schema_file_name(kind)
    assert path.read_text(encoding="utf-8") == to_json(file_schema(kind)), \
        f"{path} is stale: regenerate it with `sortie schema --write {SCHEMA_DIR}`"


def test_schema_command_prints_each_kind(capsys) -> None:
    assert main(["schema", "scenario"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == file_schema("scenario")
    assert set(printed["properties"]) >= {"scenario", "initial", "inputs", "events", "stop"}
    assert printed["properties"]["scenario"]["required"] == ["name", "description", "aircraft", "duration_s"]


def test_every_shipped_file_names_its_schema() -> None:
    files = shipped_files()
    assert len(files) > 50
    wrong = [f"{path.relative_to(ROOT)}" for path, kind in files
             if path.read_text(encoding="utf-8").split("\n", 1)[0] != STAMP.directive_line(kind)]
    assert not wrong, f"no '#:schema' first line (run scripts/stamp_schema_directive.py): {wrong}"


def test_the_directive_is_not_part_of_the_scenario_hash() -> None:
    """A reference made before a file named its schema still matches it: the hash leaves the line out."""
    path = ROOT / "scenarios" / "t38-rudder-pulse.toml"
    text = path.read_text(encoding="utf-8")
    meta = json.loads((ROOT / "references" / "t38-rudder-pulse" / "meta.json").read_text(encoding="utf-8"))
    assert text.startswith(DIRECTIVE)
    assert parse_scenario(text, path).scenario_hash() == meta["provenance"]["scenario_hash"]
    edited = text + "\n# one more comment\n"
    assert parse_scenario(edited, path).scenario_hash() != meta["provenance"]["scenario_hash"]


def test_taplo_accepts_every_shipped_file() -> None:
    result = taplo_lint(*(path for path, _ in shipped_files()))
    assert result.returncode == 0, schema_errors(result) or result.stderr[-2000:]


def test_taplo_rejects_a_bad_shipped_file_by_its_directive(tmp_path: Path) -> None:
    """The check above can fail: the same directive, a file with an unknown key and a bad value."""
    (tmp_path / SCHEMA_DIR).mkdir()
    shutil.copy(ROOT / SCHEMA_DIR / "scenario.schema.json", tmp_path / SCHEMA_DIR)
    (tmp_path / "scenarios").mkdir()
    bad = tmp_path / "scenarios" / "bad.toml"
    text = (ROOT / "scenarios" / "f18-elevator-pulse.toml").read_text(encoding="utf-8")
    bad.write_text(text.replace("[initial]", "[initial]\nheadin_deg = 3.0").replace('trim = "level"', 'trim = "levle"'),
                   encoding="utf-8")
    errors = schema_errors(taplo_lint(bad))
    assert any("'headin_deg' was unexpected" in e for e in errors), errors
    assert any('"levle" is not one of' in e for e in errors), errors


def test_copied_examples_carry_schemas_taplo_accepts(tmp_path: Path, capsys) -> None:
    assert main(["examples", "--copy", str(tmp_path)]) == 0
    (tmp_path / "sortie.toml").write_text(f"{DIRECTIVE}{SCHEMA_DIR}/{schema_file_name('project')}\n[run]\nplot = false\n",
                                          encoding="utf-8")
    copies = sorted(tmp_path.glob("*/*.toml")) + [tmp_path / "sortie.toml"]
    assert len(copies) > 50 and all(p.read_text(encoding="utf-8").startswith(DIRECTIVE) for p in copies)
    for kind in SCHEMA_KINDS:
        assert json.loads((tmp_path / SCHEMA_DIR / schema_file_name(kind)).read_text()) == file_schema(kind)
    result = taplo_lint(*copies)
    assert result.returncode == 0, schema_errors(result)
    (tmp_path / "sortie.toml").write_text(f"{DIRECTIVE}{SCHEMA_DIR}/project.schema.json\n[run]\nplot = 0\n")
    assert taplo_lint(tmp_path / "sortie.toml").returncode == 1


# -- the schema rejects what sortie rejects ---------------------------------------------------------

# The bad-file cases of tests/runner/test_scenario.py whose rule is between keys or beyond JSON
# Schema (docs/schemas.md lists them): the schema accepts these files, sortie does not.
CROSS_FIELD_CASES = {
    "start_on missing event": "names that refer to other tables",
    "start_inputs missing input": "names that refer to other tables",
    "input never starts": "who starts an input: its start_s, its start_on or an event",
    "start_s and start_inputs": "start_s and an event's start_inputs",
    "start_s beyond run": "a time within scenario.duration_s",
    "log rate not dividing": "log.rate_hz divides scenario.rate_hz",
    "duplicate input names": "unique names",
    "duplicate event names": "unique names",
    "deg on throttle": "degrees only on surface channels",
    "piecewise not increasing": "increasing breakpoints",
    "piecewise lengths differ": "arrays of equal length",
    "chirp above nyquist": "frequencies below half scenario.rate_hz",
    "alpha range decreasing": "low < high",
}


def error_case_file(tmp_path: Path, case_id: str, change: tuple[str, str]) -> Path:
    path = tmp_path / f"{case_id.replace(' ', '-')}.toml"
    path.write_text(with_directive(SCENARIO_TESTS.edit(SCENARIO_TESTS.VALID, *change)), encoding="utf-8")
    return path


@pytest.mark.parametrize("change", [("duration_s = 200.0", "duration_s = 200.0"), ('shape = "step"\n', 'shape = "step"\nduration_s = inf\n')],
                         ids=["as-is", "step held to the end"])
def test_schema_accepts_the_valid_scenario(tmp_path: Path, change: tuple[str, str]) -> None:
    path = tmp_path / "valid.toml"
    path.write_text(with_directive(SCENARIO_TESTS.edit(SCENARIO_TESTS.VALID, *change)), encoding="utf-8")
    parse_scenario(path.read_text(encoding="utf-8"))
    result = taplo_lint(path)
    assert result.returncode == 0, schema_errors(result)


@pytest.mark.parametrize(("case_id", "change"), [(c[0], c[1]) for c in SCENARIO_TESTS.ERROR_CASES],
                         ids=[c[0] for c in SCENARIO_TESTS.ERROR_CASES])
def test_schema_rejects_what_sortie_rejects(tmp_path: Path, case_id: str, change: tuple[str, str]) -> None:
    path = error_case_file(tmp_path, case_id, change)
    with pytest.raises(SortieError):
        parse_scenario(path.read_text(encoding="utf-8"), str(path))
    rejected = taplo_lint(path).returncode != 0
    assert rejected == (case_id not in CROSS_FIELD_CASES), (
        f"{case_id}: the schema {'rejects' if rejected else 'accepts'} it; "
        + ("drop it from CROSS_FIELD_CASES" if rejected else "a rule the schema should say"))


# Messages of sortie's rules that the schema does not say (docs/schemas.md), by what they contain.
CROSS_FIELD_MESSAGES = (
    "names no", "never starts", "conflicts with", "disagrees with", "does not divide",
    "is also the name of", "degrees are only", "is not after", "entries but", "is not below half",
    "is not increasing", "is out of range; expected a finite number in [0, ", "over the limit",
    "a state given directly", "the attitude follows", "the flight path follows", "a wind needs", "only with",
    "is also the station", "is never released", "writes", "is written by",
    "is too large",  # an integer beyond a float's range
)


@st.composite
def edited_valid_scenarios(draw):
    """The fuzz corpus's edits (a value replaced, a key dropped or added...) of a valid scenario."""
    return FUZZ.toml_text(draw, draw(FUZZ.mutated(tomllib.loads(SCENARIO_TESTS.VALID))))


CORPORA = {"fuzz corpus": FUZZ.scenario_texts(), "edited valid scenario": edited_valid_scenarios()}


@pytest.mark.parametrize("corpus", CORPORA)
@pytest.mark.parametrize("full", FUZZ.MODES)
def test_schema_agrees_with_sortie_on_generated_files(full: bool, corpus: str, tmp_path: Path) -> None:
    """Over generated files: one sortie accepts, the schema accepts; one sortie rejects, the
    schema rejects too unless its rule is one of CROSS_FIELD_MESSAGES'."""
    seen = {"accepted": 0, "rejected by both": 0, "cross-field": 0}

    @settings(max_examples=40 if not full else max(1, int(300 * FUZZ.SCALE)), deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(CORPORA[corpus])
    def check(text: str) -> None:
        path = tmp_path / "fuzz.toml"
        path.write_text(with_directive(text), encoding="utf-8")
        try:
            parse_scenario(text, "fuzz.toml")
        except SortieError as error:
            message = str(error)
            cross = any(part in message for part in CROSS_FIELD_MESSAGES)
            rejected = taplo_lint(path).returncode != 0
            if not cross:
                assert rejected, f"sortie rejects, the schema accepts: {message}"
            seen["cross-field" if cross and not rejected else "rejected by both"] += 1
            return
        result = taplo_lint(path)
        assert result.returncode == 0, f"sortie accepts, the schema rejects: {schema_errors(result)}\n{text}"
        seen["accepted"] += 1

    check()
    print(f"schema vs sortie, {corpus}: {seen}")
    assert seen["rejected by both"] > 0


# -- sweep, manifest and project files: the schema and the reader on the same edits ---------------

PULSE = ROOT / "scenarios" / "f18-elevator-pulse.toml"
SWEEP = f'[sweep]\nname = "t"\nscenario = "{PULSE.as_posix()}"\nmode = "grid"\n[parameters]\n"initial.mach" = [0.3]\n'
MANIFEST = ('wrap_angles = ["attitude/psi-deg"]\n[tolerances.default]\nabs = 1e-9\n'
            '[scenarios.s.known_outside]\n"attitude/phi-deg" = { by = 2e-4, cause = "c" }\n')
PROJECT = "[run]\nplot = false\n"
# kind -> (valid text, {case: (old, new)}), each edit refused by the reader and by the schema.
OTHER_FILES = {
    "sweep": (SWEEP, {
        "unknown sweep key": ('mode = "grid"', 'mode = "grid"\ncolour = "red"'),
        "seed in grid mode": ('mode = "grid"', 'mode = "grid"\nseed = 1'),
        "random without cases": ('mode = "grid"', 'mode = "random"\nseed = 1'),
        "bad mode": ('mode = "grid"', 'mode = "latin"'),
        "name too long for its cases": ('name = "t"', f'name = "{"t" * 93}"'),
        "no parameters": ('[parameters]\n"initial.mach" = [0.3]\n', ""),
    }),
    "embedded sweep": (PULSE.read_text(encoding="utf-8") + '\n[sweep]\nname = "inline"\n[parameters]\n'
                       '"initial.mach" = [0.29, 0.31]\n', {
        "unknown scenario key": ("[initial]", "[initial]\nmachh = 0.3"),
        "unknown sweep key": ('name = "inline"', 'name = "inline"\ncases = 3'),
    }),
    "manifest": (MANIFEST, {
        "negative tolerance": ("abs = 1e-9", "abs = -1e-9"),
        "empty tolerance": ("abs = 1e-9", ""),
        "bound not above 0": ("by = 2e-4", "by = 0.0"),
        "empty cause": ('cause = "c"', 'cause = ""'),
        "unknown key": ("abs = 1e-9", "abs = 1e-9\nrelative = 1e-6"),
    }),
    "project": (PROJECT, {
        "not a boolean": ("plot = false", "plot = 0"),
        "unknown table": ("[run]", "[walk]"),
    }),
}


def read_as(kind: str, path: Path) -> None:
    """Read ``path`` as sortie does its kind; raises the reader's error."""
    if kind in ("sweep", "embedded sweep"):
        from sortie.runner.studies.sweep_file import load_sweep

        load_sweep(path)
    elif kind == "manifest":
        from sortie.runner.record.manifest import load_manifest

        load_manifest(path)
    else:
        from sortie.project import project_settings

        with pytest.MonkeyPatch.context() as patch:
            patch.setenv("SORTIE_PROJECT", str(path.parent))
            project_settings()


@pytest.mark.parametrize(("kind", "case"), [(kind, case) for kind, (_, cases) in OTHER_FILES.items()
                                            for case in (None, *cases)],
                         ids=[f"{kind}-{case or 'valid'}" for kind, (_, cases) in OTHER_FILES.items()
                              for case in (None, *cases)])
def test_schema_and_reader_agree_on_other_files(tmp_path: Path, kind: str, case: str | None) -> None:
    text, cases = OTHER_FILES[kind]
    if case is not None:
        assert cases[case][0] in text
        text = text.replace(*cases[case], 1)
    path = tmp_path / ("sortie.toml" if kind == "project" else "manifest.toml" if kind == "manifest" else "f.toml")
    path.write_text(with_directive(text, kind.removeprefix("embedded ")), encoding="utf-8")
    if case is None:
        read_as(kind, path)
        result = taplo_lint(path)
        assert result.returncode == 0, schema_errors(result)
        return
    with pytest.raises(SortieError):
        read_as(kind, path)
    assert taplo_lint(path).returncode != 0
