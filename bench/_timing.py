"""Shared by the benchmarks: wall time spent inside chosen functions, by part."""

from __future__ import annotations

import contextlib
import time
from collections import defaultdict


class Timers:
    """Wall time spent inside chosen functions, by part, while patched in; a part's time excludes
    the parts it calls (the trace writer's close and its last chunk are counted once)."""

    def __init__(self) -> None:
        self.spent: dict[str, float] = defaultdict(float)
        self._inner: list[float] = []  # time of timed calls made inside each open timed call

    def wrap(self, stack: contextlib.ExitStack, owner, name: str, part: str) -> None:
        """Time ``owner.name`` as ``part`` until ``stack`` closes."""
        original = getattr(owner, name)

        def timed(*args, **kwargs):
            started = time.perf_counter()
            self._inner.append(0.0)
            try:
                return original(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - started
                self.spent[part] += elapsed - self._inner.pop()
                if self._inner:
                    self._inner[-1] += elapsed

        setattr(owner, name, timed)
        stack.callback(setattr, owner, name, original)
