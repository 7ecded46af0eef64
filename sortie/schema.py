"""One reader for every TOML file sortie reads: tables, numbers, strings, choices, arrays, key paths.

A :class:`Reader` checks the data of one file and raises the file's own error class (a
:class:`~sortie.errors.SortieError`). Every message has one shape::

    <file>: <key path>: value <value> <problem>; expected <what was expected>
    <file>: <key path>: unknown key <key> (value <value>); did you mean <nearest>? valid keys in <table>: ...

Scenario, sweep, reference-manifest, CSV column-mapping and aircraft-table files are read through
it (and the reference store's ``meta.json``, whose JSON has the same shape).
"""

from __future__ import annotations

import difflib
import json
import math
import re
import reprlib
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from sortie.errors import SortieError
from sortie.limits import Limit

MISSING: Any = object()  # the default of a required key
# A name that is also a folder name (scenarios, sweeps, stores, references): one path component,
# never "." or "..", no separator, markup, space or control character, short enough for any file
# system once suffixes (sweep case numbers, ".rrd") are added.
FOLDER_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.\-]*")
FOLDER_NAME_MAX_CHARS = 100
FOLDER_NAME_EXPECTED = (f"a folder name of at most {FOLDER_NAME_MAX_CHARS} letters, digits, '_', '-' and '.', "
                        "starting with a letter or digit")


def folder_name_problem(name: Any) -> str | None:
    """Why ``name`` cannot name a folder (None when it can); see :data:`FOLDER_NAME_EXPECTED`."""
    if not isinstance(name, str):
        return "is not a string"
    if len(name) > FOLDER_NAME_MAX_CHARS:
        return f"is too long ({len(name)} characters)"
    if not FOLDER_NAME_RE.fullmatch(name):
        return "is not a folder name"
    return None


def quote_key(key: str) -> str:
    """``key`` as it is written in a TOML key path: bare when it can be, else quoted (control characters escaped)."""
    if re.fullmatch(r"[A-Za-z0-9_\-]+", key):
        return key
    return json.dumps(key, ensure_ascii=False)  # a TOML basic string: quotes, backslashes, \n, \u0000 escaped


def key_path(where: str, key: str) -> str:
    """The key path of ``key`` inside the table at ``where`` ("" at the top)."""
    key = quote_key(key)
    return f"{where}.{key}" if where else key


def show_value(value: Any) -> str:
    """``repr(value)``, cut to 80 characters (a value nested too deeply for ``repr`` is abridged)."""
    try:
        text = repr(value)
    except RecursionError:
        text = reprlib.repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def range_text(low: float | None, high: float | None, low_open: bool = False, high_open: bool = False) -> str:
    """`` in [low, high]``, `` > low``, `` <= high``... (empty without bounds): what a number must be."""
    if low is not None and high is not None:
        return f" in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    if low is not None:
        return f" {'>' if low_open else '>='} {low:g}"
    if high is not None:
        return f" {'<' if high_open else '<='} {high:g}"
    return ""


def join_names(names: Iterable[Any]) -> str:
    """``'a', 'b', 'c'``."""
    return ", ".join(repr(n) for n in names)


def read_text(path: Path | str, error: type[SortieError], what: str) -> str:
    """A UTF-8 file's text; ``what`` names the kind of file in messages ("scenario file").

    Raises
    ------
    error
        The file is missing, unreadable or not UTF-8.
    """
    path = Path(path)
    try:
        if path.exists() and not path.is_file():  # a FIFO or a device would block or never end
            kind = "a folder" if path.is_dir() else "not a regular file (a FIFO, socket or device)"
            raise error(f"{path}: cannot read the {what}: it is {kind}; expected a {what}")
        return path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise error(f"{path}: no such {what}") from None
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except ValueError as exc:  # a NUL in the path
        raise error(f"{path!r}: not a file name ({exc}); expected the path of a {what}") from None
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None


def read_toml(path: Path | str, error: type[SortieError], what: str) -> tuple[str, dict[str, Any]]:
    """The text and data of a TOML file; raises as :func:`read_text`, and ``error`` when it is not TOML."""
    text = read_text(path, error, what)
    return text, parse_toml(text, str(path), error)


def parse_toml(text: str, source: str, error: type[SortieError]) -> dict[str, Any]:
    """TOML text as data; ``source`` names it in the message of ``error``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        hint = ("; the file starts with a UTF-8 byte-order mark (U+FEFF), which TOML does not allow: "
                "save it as UTF-8 without BOM") if text.startswith("\ufeff") else ""
        raise error(f"{source}: not valid TOML ({exc}){hint}") from None
    except RecursionError:
        raise error(f"{source}: not valid TOML (nested too deeply)") from None


class Reader:
    """Checks the data of one file; every failure is an ``error`` naming ``source`` and the key path.

    Parameters
    ----------
    source
        The file (or ``<string>``, ``<sweep 'name'>``...) as named in messages.
    error
        The error class raised, e.g. :class:`~sortie.errors.ScenarioError`.

    The methods that take ``(table, key, where)`` read ``table[key]`` of the table at key path
    ``where`` and return ``default`` when the key is absent (a required key has no default).
    """

    def __init__(self, source: str, error: type[SortieError]) -> None:
        self.source = source
        self.error = error

    # -- messages ------------------------------------------------------------------------------

    def fail(self, where: str, message: str) -> SortieError:
        """The error ``<source>: <where>: <message>`` (to raise)."""
        return self.error(f"{self.source}: {where}: {message}" if where else f"{self.source}: {message}")

    def bad_value(self, where: str, value: Any, problem: str, expected: str) -> SortieError:
        """The error ``<source>: <where>: value <value> <problem>; expected <expected>`` (to raise)."""
        return self.fail(where, f"value {show_value(value)} {problem}; expected {expected}")

    def within(self, limit: Limit, amount: float, where: str, value: Any, expected: str) -> None:
        """Raise ``<where>: value <value> makes <amount> <what>, over the limit ...`` when ``amount`` exceeds ``limit``."""
        problem = limit.problem(amount)
        if problem:
            raise self.bad_value(where, value, problem, expected)

    def _absent(self, where: str, key: str, default: Any, hint: str = "") -> Any:
        if default is MISSING:
            raise self.fail(key_path(where, key), f"missing required key {key!r}{hint}")
        return default

    # -- tables --------------------------------------------------------------------------------

    def mapping(self, value: Any, where: str, expected: str = "a table") -> dict[str, Any]:
        """``value`` when it is a table (any keys)."""
        if not isinstance(value, dict):
            raise self.bad_value(where, value, "is not a table", expected)
        return value

    def table(self, value: Any, where: str, keys: Mapping[str, bool], label: str,
              others: bool = False) -> dict[str, Any]:
        """``value`` when it is a table with only ``keys`` (name -> required) and every required one.

        ``label`` names the table in messages (``[initial]``, ``the sweep file``); with ``others``
        keys beyond ``keys`` are allowed (another reader checks them).
        """
        self.mapping(value, where, f"a table with keys {', '.join(keys)}")
        for key, item in value.items() if not others else ():
            if key not in keys:
                near = difflib.get_close_matches(key, list(keys), n=1, cutoff=0.6)
                hint = f"did you mean {near[0]!r}? " if near else ""
                raise self.fail(key_path(where, key), f"unknown key {key!r} (value {show_value(item)}); "
                                                      f"{hint}valid keys in {label}: {', '.join(map(quote_key, keys))}")
        for key, required in keys.items():
            if required and key not in value:
                raise self.fail(key_path(where, key), f"missing required key {key!r} in {label}")
        return value

    def exactly_one(self, table: Mapping[str, Any], keys: tuple[str, ...], where: str,
                    required: bool = True) -> str | None:
        """Which one of ``keys`` the table gives (None when none is given and none is required)."""
        given = [k for k in keys if k in table]
        if len(given) > 1:
            shown = ", ".join(f"{k} = {show_value(table[k])}" for k in given)
            raise self.fail(where, f"give exactly one of {', '.join(keys)}; got {shown}")
        if not given:
            if required:
                raise self.fail(where, f"missing key: give exactly one of {', '.join(keys)}")
            return None
        return given[0]

    # -- scalars -------------------------------------------------------------------------------

    def number(self, table: Mapping[str, Any], key: str, where: str, default: Any = MISSING, *,
               low: float | None = None, high: float | None = None, low_open: bool = False,
               high_open: bool = False, allow_inf: bool = False) -> Any:
        """A number (ints become floats) within the bounds; see :meth:`as_number`."""
        if key not in table:
            return self._absent(where, key, default)
        return self.as_number(table[key], key_path(where, key), low=low, high=high, low_open=low_open,
                              high_open=high_open, allow_inf=allow_inf)

    def as_number(self, value: Any, where: str, *, low: float | None = None, high: float | None = None,
                  low_open: bool = False, high_open: bool = False, allow_inf: bool = False) -> float:
        """``value`` as a float: finite (unless ``allow_inf``), in [low, high] (open ends as asked)."""
        expected = ("a finite number" if not allow_inf else "a number (inf allowed)") + range_text(
            low, high, low_open, high_open)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            kind = "is a boolean, not a number" if isinstance(value, bool) else "is not a number"
            raise self.bad_value(where, value, kind, expected)
        try:
            number = float(value)
        except OverflowError:
            raise self.bad_value(where, value, "is too large", expected) from None
        if math.isnan(number) or (math.isinf(number) and not allow_inf):
            raise self.bad_value(where, value, "is not finite", expected)
        if low is not None and (number < low or (low_open and number == low)):
            raise self.bad_value(where, value, "is out of range", expected)
        if high is not None and (number > high or (high_open and number == high)):
            raise self.bad_value(where, value, "is out of range", expected)
        return number

    def integer(self, table: Mapping[str, Any], key: str, where: str, default: Any = MISSING, *,
                low: int | None = None) -> Any:
        """An integer, at least ``low``."""
        if key not in table:
            return self._absent(where, key, default)
        value = table[key]
        expected = "an integer" + (f" >= {low}" if low is not None else "")
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.bad_value(key_path(where, key), value, "is not an integer", expected)
        if low is not None and value < low:
            raise self.bad_value(key_path(where, key), value, "is out of range", expected)
        return value

    def string(self, table: Mapping[str, Any], key: str, where: str, default: Any = MISSING, *,
               non_empty: bool = True, expected: str = "a string") -> Any:
        """A string (not blank, unless ``non_empty`` is false); ``expected`` says what it names."""
        if key not in table:
            return self._absent(where, key, default)
        return self.as_string(table[key], key_path(where, key), non_empty=non_empty, expected=expected)

    def as_string(self, value: Any, where: str, *, non_empty: bool = True, expected: str = "a string") -> str:
        if not isinstance(value, str):
            raise self.bad_value(where, value, "is not a string", expected)
        if non_empty and not value.strip():
            raise self.bad_value(where, value, "is empty", "a non-empty string" if expected == "a string" else expected)
        return value

    def folder_name(self, table: Mapping[str, Any], key: str, where: str) -> str:
        """A required string that can name a folder (see :func:`folder_name_problem`)."""
        name = self.string(table, key, where)
        problem = folder_name_problem(name)
        if problem:
            raise self.bad_value(key_path(where, key), name, problem, FOLDER_NAME_EXPECTED)
        return name

    def choice(self, table: Mapping[str, Any], key: str, where: str, choices: Iterable[str],
               default: Any = MISSING) -> Any:
        """One of ``choices``; the message lists them and the nearest."""
        choices = tuple(choices)
        if key not in table:
            return self._absent(where, key, default, f"; one of {join_names(choices)}")
        value = table[key]
        if not isinstance(value, str) or value not in choices:
            near = difflib.get_close_matches(value, choices, n=1, cutoff=0.6) if isinstance(value, str) else []
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise self.bad_value(key_path(where, key), value, "is not a valid choice",
                                 f"one of {join_names(choices)}{hint}")
        return value

    def boolean(self, table: Mapping[str, Any], key: str, where: str, default: Any = MISSING) -> Any:
        """``true`` or ``false`` (not 0 or 1)."""
        if key not in table:
            return self._absent(where, key, default)
        value = table[key]
        if not isinstance(value, bool):
            raise self.bad_value(key_path(where, key), value, "is not a boolean", "true or false")
        return value

    # -- arrays --------------------------------------------------------------------------------

    def array(self, table: Mapping[str, Any], key: str, where: str, default: Any = ()) -> list[Any]:
        """An array (absent: ``default``, an empty one unless told)."""
        if key not in table:
            return list(self._absent(where, key, default))
        return self.as_array(table[key], key_path(where, key))

    def as_array(self, value: Any, where: str, expected: str = "an array [...]") -> list[Any]:
        if not isinstance(value, list):
            raise self.bad_value(where, value, "is not an array", expected)
        return value

    def strings(self, table: Mapping[str, Any], key: str, where: str, what: str = "a string",
                default: Any = ()) -> tuple[str, ...]:
        """An array of strings, each ``what`` (e.g. "the name of an input")."""
        items = self.array(table, key, where, default)
        where = key_path(where, key)
        return tuple(self.as_string(item, f"{where}[{i}]", non_empty=False, expected=what)
                     for i, item in enumerate(items))

    def numbers(self, value: Any, where: str, count: int, expected: str) -> tuple[float, ...]:
        """A fixed-length array of finite numbers: a pair ``[low, high]``, a vector ``[x, y, z]``."""
        if not isinstance(value, list) or len(value) != count:
            raise self.bad_value(where, value, f"is not an array of {count} numbers", expected)
        return tuple(self.as_number(v, f"{where}[{i}]") for i, v in enumerate(value))
