"""The one schema reader: each check's message names the file, key path, value, expectation and nearest name."""

from __future__ import annotations

import math

import pytest

from sortie.errors import ModelError, ScenarioError, SortieError, SweepError
from sortie.schema import MISSING, Reader, key_path, parse_toml, quote_key, read_toml

KEYS = {"duration_s": True, "rate_hz": False}


@pytest.mark.parametrize("error", [ScenarioError, SweepError, ModelError])
def test_the_error_class_is_the_callers(error):
    with pytest.raises(error, match=r"^f\.toml: run\.rate_hz: value 'fast' is not a number; expected a finite number > 0$"):
        Reader("f.toml", error).number({"rate_hz": "fast"}, "rate_hz", "run", low=0.0, low_open=True)


def test_unknown_and_missing_keys():
    reader = Reader("f.toml", SweepError)
    with pytest.raises(SweepError, match=r"^f\.toml: run\.durations: unknown key 'durations' \(value 3\); "
                                         r"did you mean 'duration_s'\? valid keys in \[run\]: duration_s, rate_hz$"):
        reader.table({"durations": 3}, "run", KEYS, "[run]")
    with pytest.raises(SweepError, match=r"^f\.toml: run\.duration_s: missing required key 'duration_s' in \[run\]$"):
        reader.table({"rate_hz": 3}, "run", KEYS, "[run]")
    with pytest.raises(SweepError, match=r"^f\.toml: run: value 3 is not a table; expected a table with keys duration_s, rate_hz$"):
        reader.table(3, "run", KEYS, "[run]")
    assert reader.table({"other": 1, "duration_s": 2}, "", KEYS, "the file", others=True) == {"other": 1, "duration_s": 2}


@pytest.mark.parametrize("value, kwargs, message", [
    (True, {}, r"value True is a boolean, not a number; expected a finite number"),
    (math.nan, {}, r"value nan is not finite; expected a finite number"),
    (math.inf, {"allow_inf": True, "low": 0.0}, None),
    (1.0, {"low": 0.0, "high": 1.0, "high_open": True}, r"value 1\.0 is out of range; expected a finite number in \[0, 1\)"),
    (-1, {"high": -2.0}, r"value -1 is out of range; expected a finite number <= -2"),
    (10**400, {}, r"value 1000.* is too large; expected a finite number"),
])
def test_numbers(value, kwargs, message):
    reader = Reader("f.toml", ScenarioError)
    if message is None:
        assert reader.as_number(value, "x", **kwargs) == value
        return
    with pytest.raises(ScenarioError, match=r"^f\.toml: x: " + message + "$"):
        reader.as_number(value, "x", **kwargs)


def test_choice_integer_string_boolean_and_defaults():
    reader = Reader("f.toml", ScenarioError)
    with pytest.raises(ScenarioError, match=r"^f\.toml: s\.mode: value 'gird' is not a valid choice; "
                                            r"expected one of 'grid', 'list'; did you mean 'grid'\?$"):
        reader.choice({"mode": "gird"}, "mode", "s", ("grid", "list"))
    with pytest.raises(ScenarioError, match=r"s\.mode: missing required key 'mode'; one of 'grid', 'list'$"):
        reader.choice({}, "mode", "s", ("grid", "list"))
    assert reader.choice({}, "mode", "s", ("grid", "list"), "grid") == "grid"
    with pytest.raises(ScenarioError, match=r"s\.seed: value 1\.5 is not an integer; expected an integer >= 0$"):
        reader.integer({"seed": 1.5}, "seed", "s", low=0)
    with pytest.raises(ScenarioError, match=r"s\.name: value ' ' is empty; expected a non-empty string$"):
        reader.string({"name": " "}, "name", "s")
    with pytest.raises(ScenarioError, match=r"s\.name: value 'a b' is not a folder name"):
        reader.folder_name({"name": "a b"}, "name", "s")
    with pytest.raises(ScenarioError, match=r"s\.on: value 1 is not a boolean; expected true or false$"):
        reader.boolean({"on": 1}, "on", "s", False)
    with pytest.raises(ScenarioError, match=r"s\.on: missing required key 'on'$"):
        reader.boolean({}, "on", "s", MISSING)


def test_arrays_and_exactly_one():
    reader = Reader("f.toml", ModelError)
    assert reader.strings({}, "names", "s") == ()
    with pytest.raises(ModelError, match=r"s\.names\[1\]: value 2 is not a string; expected an input's name$"):
        reader.strings({"names": ["a", 2]}, "names", "s", "an input's name")
    with pytest.raises(ModelError, match=r"s\.names: value 'a' is not an array; expected an array \[\.\.\.\]$"):
        reader.array({"names": "a"}, "names", "s")
    with pytest.raises(ModelError, match=r"s\.cg: value \[1, 2\] is not an array of 3 numbers; expected \[x, y, z\]$"):
        reader.numbers([1, 2], "s.cg", 3, "[x, y, z]")
    with pytest.raises(ModelError, match=r"s\.cg\[2\]: value 'z' is not a number"):
        reader.numbers([1, 2, "z"], "s.cg", 3, "[x, y, z]")
    with pytest.raises(ModelError, match=r"^f\.toml: s: give exactly one of mach, vt_fps; got mach = 0\.3, vt_fps = 400$"):
        reader.exactly_one({"mach": 0.3, "vt_fps": 400}, ("mach", "vt_fps"), "s")
    assert reader.exactly_one({}, ("mach", "vt_fps"), "s", required=False) is None


def test_key_paths_and_files(tmp_path):
    assert quote_key("ic/phi-deg") == '"ic/phi-deg"' and key_path("initial.properties", "ic/phi-deg") == \
        'initial.properties."ic/phi-deg"'
    assert key_path("", "stop") == "stop"
    with pytest.raises(SweepError, match=r"^s\.toml: not valid TOML"):
        parse_toml("[a", "s.toml", SweepError)
    with pytest.raises(ModelError, match=r"missing\.toml: no such table file$"):
        read_toml(tmp_path / "missing.toml", ModelError, "table file")
    (tmp_path / "ok.toml").write_text("a = 1\n")
    assert read_toml(tmp_path / "ok.toml", ModelError, "table file") == ("a = 1\n", {"a": 1})
    assert issubclass(ModelError, SortieError)
