"""Floating-point trouble kept from the user's terminal and reported as a result's diagnostic.

A fit's trial poles far in the right half-plane overflow ``exp``; a still signal divides by a
zero variance. Those are handled where they arise (a non-finite trial is a bad trial, a zero
variance is no correlation), so numpy's RuntimeWarnings are noise to the user; but silently
hiding them would hide a real failure too. :func:`guarded_numerics` records each one (its kind
and the function it arose in) instead, and :func:`describe_guarded` turns the record into one
line for the result's diagnostics.
"""

from __future__ import annotations

import sys
import warnings
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np


@contextmanager
def guarded_numerics() -> Iterator[Counter]:
    """Within the block, numpy's floating-point errors and RuntimeWarnings are counted, not shown.

    Yields a Counter of ``"<kind> in <function>"`` -> occurrences.
    """
    seen: Counter = Counter()

    def record(kind: str, _flag: int) -> None:
        frame = sys._getframe(1)
        seen[f"{kind} in {frame.f_code.co_name}"] += 1

    with warnings.catch_warnings(record=True) as caught, np.errstate(all="call", under="ignore", call=record):
        warnings.simplefilter("always", RuntimeWarning)
        yield seen
    for warning in caught:
        if issubclass(warning.category, RuntimeWarning):
            seen[f"{str(warning.message).split(':')[0]} (from {warning.filename.rsplit('/', 1)[-1]})"] += 1
        else:  # not ours to judge: pass it on as it came
            warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)


def describe_guarded(seen: Counter) -> list[str]:
    """One diagnostic line for what :func:`guarded_numerics` recorded (none if nothing was)."""
    if not seen:
        return []
    listed = ", ".join(f"{what} ({count}x)" for what, count in seen.most_common())
    return [f"numerics guarded (counted, not shown as warnings): {listed}"]
