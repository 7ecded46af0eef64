"""format_number: one way to print a number, with a word where there is no value."""

import math

import pytest

from sortie.formatting import format_number


@pytest.mark.parametrize(("value", "spec", "missing", "expected"), [
    (1.23456, ".3g", "-", "1.23"),
    (None, "10.2g", "-", "         -"),
    (math.nan, "8.1f", "-", "       -"),  # NaN is "no value", as JSON stores it
    (None, ".3f", "stable", "stable"),
    (None, ".4g", "", ""),
    (math.inf, ".6g", "-", "inf"),
    (-math.inf, ".6g", "-", "-inf"),
    (3, "6d", "-", "     3"),
], ids=["number", "none-padded", "nan-padded", "word", "empty", "inf", "minus-inf", "int"])
def test_format_number(value, spec, missing, expected):
    assert format_number(value, spec, missing) == expected
