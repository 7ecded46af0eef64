"""Key paths into a scenario's TOML data, as a sweep file names what it varies.

``initial.mach``, ``inputs[0].amplitude_deg``, ``initial.properties."ic/gamma-deg"``: keys joined
by ``.``, array indexes as ``[N]``, keys that are not bare quoted as in TOML.
"""

from __future__ import annotations

import json
import re
from typing import Any

from sortie.errors import SweepError
from sortie.schema import join_names

_SEGMENT_RE = re.compile(r'(?:(?P<bare>[A-Za-z0-9_\-]+)|"(?P<quoted>(?:[^"\\]|\\.)*)")(?P<index>(?:\[\d+\])*)(?P<dot>\.|$)')


def parse_key_path(key_path: str, where: str = "", source: str = "<sweep>") -> list[str | int]:
    """``initial.cg_shift_x_in`` -> ["initial", "cg_shift_x_in"]; ``inputs[0].amplitude_deg`` ->
    ["inputs", 0, "amplitude_deg"]; quoted keys (``initial.properties."ic/gamma-deg"``) as in TOML."""
    steps: list[str | int] = []
    position = 0
    while position < len(key_path):
        match = _SEGMENT_RE.match(key_path, position)
        if not match or (match.group("dot") == "." and match.end() == len(key_path)):
            raise SweepError(f"{source}: {where or 'key path'}: {key_path!r} is not a key path "
                             "(keys joined by '.', array indexes as [N], e.g. inputs[0].amplitude_deg)")
        steps.append(match.group("bare") if match.group("bare") is not None
                     else json.loads(f'"{match.group("quoted")}"'))
        steps += [int(i) for i in re.findall(r"\[(\d+)\]", match.group("index"))]
        position = match.end()
    if not steps:
        raise SweepError(f"{source}: {where or 'key path'}: empty key path")
    return steps


def set_key_path(data: dict, key_path: str, value: Any, source: str = "<sweep>", *, where: str = "",
                 scenario: str = "the scenario") -> None:
    """Set ``value`` at ``key_path`` in TOML data; every table and array on the way must exist.

    Raises
    ------
    SweepError
        A step of the path is not in the data; the message names the step and what is there.
    """
    steps = parse_key_path(key_path, where, source)
    node: Any = data
    walked = ""
    for i, step in enumerate(steps):
        last = i == len(steps) - 1
        label = f"{source}: {where or key_path}: key path {key_path!r}"
        if isinstance(step, int):
            if not isinstance(node, list):
                raise SweepError(f"{label}: {walked or 'the top'} is not an array in {scenario}")
            if step >= len(node):
                raise SweepError(f"{label}: {walked} has {len(node)} element(s) in {scenario}; "
                                 f"valid indexes 0-{len(node) - 1}" if node else f"{label}: {walked} is empty in {scenario}")
        else:
            if not isinstance(node, dict):
                raise SweepError(f"{label}: {walked} is not a table in {scenario}")
            if step not in node and not last:
                raise SweepError(f"{label}: no {step!r} in {walked or 'the scenario'} of {scenario}; "
                                 f"keys there: {join_names(node)}")
        if last:
            node[step] = value
        else:
            node = node[step]
            walked += f"[{step}]" if isinstance(step, int) else (f".{quote_key_path(step)}" if walked else quote_key_path(step))


def quote_key_path(key: str) -> str:
    """``key`` (a key path or one of its keys) as messages show it: bare when it can be, else quoted."""
    return key if re.fullmatch(r"[A-Za-z0-9_\-\[\].]+", key) else json.dumps(key)
