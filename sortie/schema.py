"""One reader for every TOML file sortie reads: tables, numbers, strings, choices, arrays, key paths."""

from __future__ import annotations

import re


def quote_key(key: str) -> str:
    """``key`` as it is written in a TOML key path: bare when it can be, else quoted."""
    return key if re.fullmatch(r"[A-Za-z0-9_\-]+", key) else '"' + key.replace('"', '\\"') + '"'
