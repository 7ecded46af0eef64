"""argparse types of the commands' options: each checks its value and says what was expected.

A bad value becomes argparse's one-line ``sortie CMD: error: argument --OPTION: ...`` with exit 2,
before anything runs.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def number(low: float | None = None, high: float | None = None, *, low_open: bool = False,
           high_open: bool = False) -> Callable[[str], float]:
    """The type of a finite number option in [low, high] (open ends as asked)."""
    expected = "a finite number"
    if low is not None and high is not None:
        expected += f" in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    elif low is not None:
        expected += f" {'>' if low_open else '>='} {low:g}"
    elif high is not None:
        expected += f" {'<' if high_open else '<='} {high:g}"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"value {text!r} is not a number; expected {expected}") from None
        if not math.isfinite(value) or (low is not None and (value < low or (low_open and value == low))) or (
                high is not None and (value > high or (high_open and value == high))):
            raise argparse.ArgumentTypeError(f"value {text!r} is out of range; expected {expected}")
        return value

    parse.__name__ = "number"  # argparse names the type in "invalid number value"
    return parse


def integer(low: int, high: int | None = None) -> Callable[[str], int]:
    """The type of an integer option in [low, high]."""
    expected = f"an integer in [{low}, {high}]" if high is not None else f"an integer >= {low}"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"value {text!r} is not an integer; expected {expected}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"value {text!r} is out of range; expected {expected}")
        return value

    parse.__name__ = "integer"
    return parse


FINITE = number()  # any finite number
POSITIVE = number(0.0, low_open=True)  # a duration, a mass, a rate
NON_NEGATIVE = number(0.0)
PORT = integer(1, 65535)  # a TCP port on 127.0.0.1
worker_count = integer(1)  # local worker processes
