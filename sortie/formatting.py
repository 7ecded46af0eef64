"""One way to print a number in a table or summary line: a format spec, and a word where there is no value."""

from __future__ import annotations

import math
import re


def format_number(value: float | None, spec: str = ".4g", missing: str = "-") -> str:
    """``value`` by the format ``spec``; ``missing`` (padded to the spec's width) when it is None or NaN.

    None and NaN both mean "no value" (JSON stores NaN as ``null``); ±infinity prints as ``inf``.
    """
    if value is None or (isinstance(value, float) and math.isnan(value)):
        width = re.match(r"\d*", spec).group()
        return format(missing, f">{width}")
    return format(value, spec)
