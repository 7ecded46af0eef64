"""The names of an aircraft's dynamic modes, spelled as every result shows them."""

from __future__ import annotations

import enum


class ModeName(enum.StrEnum):
    """A mode's name. Members are strings: JSON, tables and messages show the value ("short period")."""

    SHORT_PERIOD = "short period"
    SHORT_PERIOD_REAL = "short period (real)"  # an overdamped short period: two real roots
    PHUGOID = "phugoid"
    DUTCH_ROLL = "dutch roll"
    LATERAL_PHUGOID = "lateral phugoid"  # roll and spiral coupled into an oscillation
    ROLL = "roll"  # roll subsidence
    SPIRAL = "spiral"

    def __repr__(self) -> str:
        return repr(self.value)  # as the plain string: messages that quote a name keep today's text
