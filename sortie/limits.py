"""Upper bounds on what one input may ask for, each raised on purpose by an environment variable.

A scenario of ``duration_s = 1e12`` or a sweep of ``cases = 1e12`` is valid TOML, but it would run
for ever or allocate terabytes; each limit below is checked while the file is read, and the
message says the limit, what reached it and the variable that raises it::

    SORTIE_MAX_STEPS=1e9 sortie run long.toml
"""

from __future__ import annotations

import os
from dataclasses import dataclass


@dataclass(frozen=True)
class Limit:
    """An upper bound with its default and the environment variable that overrides it."""

    variable: str
    default: float
    what: str  # "integration steps in one run (scenario.duration_s x scenario.rate_hz)"

    def value(self) -> float:
        """The limit in force: the variable's value when it is set (a positive number), else the default."""
        text = os.environ.get(self.variable)
        if text is None:
            return self.default
        try:
            value = float(text)
        except ValueError:
            value = float("nan")
        if not value > 0:
            from sortie.errors import SettingError

            raise SettingError(f"environment variable {self.variable}: value {text!r} is not a positive number; "
                              f"expected the limit on {self.what} (default {self.default:g})")
        return value

    def problem(self, amount: float) -> str | None:
        """Why ``amount`` is over the limit (None when it is not): for the message's "value ... <problem>"."""
        limit = self.value()
        if amount <= limit:
            return None
        return (f"makes {amount:.4g} {self.what}, over the limit of {limit:g} "
                f"(set {self.variable} to raise it on purpose)")


MAX_STEPS = Limit("SORTIE_MAX_STEPS", 1e7, "integration steps (duration x rate)")  # 23 h at 120 Hz
MAX_LOG_SAMPLES = Limit("SORTIE_MAX_LOG_SAMPLES", 2e6, "logged samples (duration x log rate)")  # 11 h at 50 Hz
MAX_SWEEP_CASES = Limit("SORTIE_MAX_SWEEP_CASES", 1e5, "sweep cases")
