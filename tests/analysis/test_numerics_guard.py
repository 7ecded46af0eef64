"""numpy's floating-point warnings are counted into diagnostics, not shown to the user."""

from __future__ import annotations

import warnings

import numpy as np

from sortie.analysis.numerics_guard import describe_guarded, guarded_numerics


def test_overflow_and_invalid_divide_are_counted_not_warned():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning that escapes fails the test
        with guarded_numerics() as seen:
            np.exp(np.array([1000.0]))
            np.array([0.0]) / np.array([0.0])
    assert seen == {"overflow in test_overflow_and_invalid_divide_are_counted_not_warned": 1,
                    "invalid value in test_overflow_and_invalid_divide_are_counted_not_warned": 1}
    (line,) = describe_guarded(seen)
    assert "overflow in test_overflow_and_invalid_divide_are_counted_not_warned (1x)" in line


def test_nothing_guarded_says_nothing():
    with guarded_numerics() as seen:
        np.exp(np.array([1.0]))
    assert describe_guarded(seen) == []
