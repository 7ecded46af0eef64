"""sortie.io's JSON policy: one form for every number it writes, one reader with one-line errors."""

import json
import math

import numpy as np
import pytest

from sortie.errors import AnalysisError
from sortie.io import json_complex, json_number, jsonable, read_json, to_json, write_json


def test_complex_numbers_have_one_form():
    assert json_complex(1.5 - 2j) == {"real": 1.5, "imag": -2.0}
    assert json_complex(np.complex128(3 + 0j)) == {"real": 3.0, "imag": 0.0}
    assert json_complex(complex(math.nan, math.inf)) == {"real": None, "imag": None}
    # jsonable (and so every file and --json) writes complex numbers the same way
    assert jsonable({"poles": [1 + 2j, np.complex128(-1j)]}) == {"poles": [{"real": 1.0, "imag": 2.0},
                                                                          {"real": 0.0, "imag": -1.0}]}
    assert json.loads(to_json(2j)) == {"real": 0.0, "imag": 2.0}


def test_non_finite_numbers_are_null():
    values = (1.25, math.nan, math.inf, -math.inf, np.float64(2.0))
    assert [json_number(v) for v in values] == [1.25, None, None, None, 2.0]


def test_read_json_gives_back_what_was_written(tmp_path):
    value = {"a": [1, 2.5, None], "b": {"real": 1.0, "imag": -1.0}, "c": "é"}
    assert read_json(write_json(tmp_path / "x.json", value), AnalysisError, "a test file") == value


@pytest.mark.parametrize(("content", "reason"), [
    (b'{"a": ', "not valid JSON (Expecting value: line 1 column 7 (char 6)); expected a test file"),
    (b"\xff\xfe", ("not valid JSON ('utf-8' codec can't decode byte 0xff in position 0: invalid start byte); "
                   "expected a test file")),
    (b"[" * 100_000 + b"]" * 100_000, "not valid JSON (nested too deeply); expected a test file"),
], ids=["truncated", "not-utf8", "too-deep"])
def test_read_json_errors_name_the_file_in_one_line(tmp_path, content, reason):
    path = tmp_path / "x.json"
    path.write_bytes(content)
    with pytest.raises(AnalysisError) as caught:
        read_json(path, AnalysisError, "a test file")
    assert str(caught.value) == f"{path}: {reason}"


def test_read_json_leaves_a_missing_file_to_the_caller(tmp_path):
    with pytest.raises(FileNotFoundError):
        read_json(tmp_path / "none.json", AnalysisError, "a test file")
    with pytest.raises(AnalysisError, match="cannot read the file .*; expected a test file"):
        read_json(tmp_path, AnalysisError, "a test file")  # a folder
