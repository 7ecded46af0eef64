"""sortie.io's JSON policy: one form for every number it writes."""

import json
import math

import numpy as np

from sortie.io import json_complex, json_number, jsonable, to_json


def test_complex_numbers_have_one_form():
    assert json_complex(1.5 - 2j) == {"real": 1.5, "imag": -2.0}
    assert json_complex(np.complex128(3 + 0j)) == {"real": 3.0, "imag": 0.0}
    assert json_complex(complex(math.nan, math.inf)) == {"real": None, "imag": None}
    # jsonable (and so every file and --json) writes complex numbers the same way
    assert jsonable({"poles": [1 + 2j, np.complex128(-1j)]}) == {"poles": [{"real": 1.0, "imag": 2.0},
                                                                          {"real": 0.0, "imag": -1.0}]}
    assert json.loads(to_json(2j)) == {"real": 0.0, "imag": 2.0}


def test_non_finite_numbers_are_null():
    assert [json_number(v) for v in (1.25, math.nan, math.inf, -math.inf, np.float64(2.0))] == [1.25, None, None, None, 2.0]
