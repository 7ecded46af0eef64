"""One reader for every TOML file sortie reads: tables, numbers, strings, choices, arrays, key paths.

A :class:`Reader` checks the data of one file and raises the file's own error class (a
:class:`~sortie.errors.SortieError`). Every message has one shape::

    <file>: <key path>: value <value> <problem>; expected <what was expected>
    <file>: <key path>: unknown key <key> (value <value>); did you mean <nearest>? valid keys in <table>: ...

Scenario, sweep, reference-manifest, CSV column-mapping and aircraft-table files are read through
it (and the reference store's ``meta.json``, whose JSON has the same shape).

A file kind's keys are declared once, as :class:`Table` specs of :class:`Key` kinds
(:class:`Number`, :class:`String`, :class:`Choice`...): :meth:`Reader.table` and
:meth:`Reader.read` check a file by them, and :func:`json_schema` turns them into the JSON Schema
that editors (Taplo, Even Better TOML) validate and complete with (docs/schemas.md).
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import re
import reprlib
import tomllib
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sortie.bounds import ALTITUDE_FT_RANGE, GAMMA_DEG_RANGE, MACH_RANGE, range_text  # noqa: F401 -- re-exported: the readers import them from here
from sortie.errors import SortieError
from sortie.limits import Limit

MISSING: Any = object()  # the default of a required key
DECLARED: Any = object()  # the default of Reader.read: the key's declared one
# A name that is also a folder name (scenarios, sweeps, stores, references): one path component,
# never "." or "..", no separator, markup, space or control character, short enough for any file
# system once suffixes (sweep case numbers, ".rrd") are added.
FOLDER_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.\-]*")
FOLDER_NAME_MAX_CHARS = 100
# A scenario's description is a paragraph or a page; run.json keeps it (and the scenario's text) once
DESCRIPTION_MAX_CHARS = 10_000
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
        irregular = path.exists() and not path.is_file()  # a FIFO or a device would block or never end
        if not irregular:
            return path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise error(f"{path}: no such {what}") from None
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except ValueError as exc:  # a NUL in the path
        raise error(f"{str(path)!r}: not a file name ({exc}); expected the path of a {what}") from None
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None
    kind = "a folder" if path.is_dir() else "not a regular file (a FIFO, socket or device)"
    raise error(f"{path}: cannot read the {what}: it is {kind}; expected a {what}")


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


# -- declared keys: what a file may hold, read by the Reader and turned into JSON Schema ------------


def _anchored(pattern: str) -> str:
    """A Python ``fullmatch`` pattern as a JSON Schema ``pattern`` (which searches)."""
    return f"^(?:{pattern})$"


@dataclass(frozen=True)
class Number:
    """A number (ints become floats), finite unless ``allow_inf``, within the bounds."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    allow_inf: bool = False

    def expected(self) -> str:
        return ("a finite number" if not self.allow_inf else "a number (inf allowed)") + range_text(
            self.low, self.high, self.low_open, self.high_open)

    def json_schema(self) -> dict[str, Any]:
        # Taplo hands a TOML nan or inf to the schema as null: a number excludes both, and "inf allowed" lets null through.
        schema: dict[str, Any] = {"type": ["number", "null"] if self.allow_inf else "number"}
        if self.low is not None:
            schema["exclusiveMinimum" if self.low_open else "minimum"] = self.low
        if self.high is not None:
            schema["exclusiveMaximum" if self.high_open else "maximum"] = self.high
        return schema


@dataclass(frozen=True)
class Integer:
    """An integer (not a boolean), at least ``low``."""

    low: int | None = None

    def expected(self) -> str:
        return "an integer" + (f" >= {self.low}" if self.low is not None else "")

    def json_schema(self) -> dict[str, Any]:
        return {"type": "integer", **({"minimum": self.low} if self.low is not None else {})}


@dataclass(frozen=True)
class String:
    """A string: not blank unless ``non_empty`` is false; ``pattern`` (a full match) and length when given."""

    non_empty: bool = True
    pattern: str | None = None
    max_length: int | None = None
    what: str = "a string"  # what it names, in messages: "a JSBSim property name"

    def expected(self) -> str:
        return self.what

    def json_schema(self) -> dict[str, Any]:
        schema: dict[str, Any] = {"type": "string"}
        if self.pattern is not None:
            schema["pattern"] = _anchored(self.pattern)
        elif self.non_empty:
            schema["pattern"] = r"\S"
        if self.max_length is not None:
            schema["maxLength"] = self.max_length
        return schema


@dataclass(frozen=True)
class Choice:
    """One of ``choices``."""

    choices: tuple[str, ...]

    def expected(self) -> str:
        return f"one of {join_names(self.choices)}"

    def json_schema(self) -> dict[str, Any]:
        return {"type": "string", "enum": list(self.choices)}


@dataclass(frozen=True)
class Boolean:
    """``true`` or ``false``."""

    def expected(self) -> str:
        return "true or false"

    def json_schema(self) -> dict[str, Any]:
        return {"type": "boolean"}


@dataclass(frozen=True)
class ArrayOf:
    """An array of ``items``: exactly ``count`` of them when given, else at least ``min_items``."""

    items: Any  # a kind
    count: int | None = None
    min_items: int = 0
    what: str = ""

    def expected(self) -> str:
        return self.what or f"an array of {self.count or 'any number of'} items, each {self.items.expected()}"

    def json_schema(self) -> dict[str, Any]:
        schema: dict[str, Any] = {"type": "array", "items": self.items.json_schema()}
        if self.count is not None:
            schema.update(minItems=self.count, maxItems=self.count)
        elif self.min_items:
            schema["minItems"] = self.min_items
        return schema


@dataclass(frozen=True)
class MapOf:
    """A table of any keys (each a full match of ``key_pattern`` when given) whose values are ``values``."""

    values: Any  # a kind
    key_pattern: str | None = None
    what: str = "a table"

    def expected(self) -> str:
        return self.what

    def json_schema(self) -> dict[str, Any]:
        schema: dict[str, Any] = {"type": "object", "additionalProperties": self.values.json_schema()}
        if self.key_pattern is not None:
            schema["propertyNames"] = {"pattern": _anchored(self.key_pattern)}
        return schema


@dataclass(frozen=True)
class Anything:
    """Any value (another reader checks it: a swept scenario key's values)."""

    what: str = "any value"

    def expected(self) -> str:
        return self.what

    def json_schema(self) -> dict[str, Any]:
        return {}


@dataclass(frozen=True)
class Key:
    """One key of a table: its kind, whether it is required, its default (None: none, or computed)."""

    kind: Any
    required: bool = False
    default: Any = None
    doc: str = ""  # what the key is for, shown by editors beside the expected value


@dataclass(frozen=True)
class Variant:
    """The keys a table takes when its discriminator key has one value (an input's ``shape``)."""

    keys: tuple[str, ...]
    required: tuple[str, ...] = ()
    exactly_one: tuple[tuple[str, ...], ...] = ()
    kinds: Mapping[str, Any] = field(default_factory=dict)  # keys whose kind differs in this variant


@dataclass(frozen=True, eq=False)
class Table(Mapping[str, bool]):
    """A table's keys, declared once; as a mapping, key -> required (what :meth:`Reader.table` takes).

    ``exactly_one`` and ``at_most_one`` are groups of keys of which one (or at most one) is given;
    ``variants`` is a discriminator key and, per value of it, the keys beyond ``common`` it takes;
    ``others`` is the kind of keys beyond ``keys`` (None: none are allowed).
    """

    label: str
    keys: Mapping[str, Key]
    exactly_one: tuple[tuple[str, ...], ...] = ()
    at_most_one: tuple[tuple[str, ...], ...] = ()
    variants: tuple[str, Mapping[str, Variant]] | None = None
    common: tuple[str, ...] = ()
    others: Any = None
    doc: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)  # further JSON Schema keywords (a cross-table rule)

    def __getitem__(self, key: str) -> bool:
        return self.keys[key].required

    def __iter__(self) -> Iterator[str]:
        return iter(self.keys)

    def __len__(self) -> int:
        return len(self.keys)

    def expected(self) -> str:
        return f"a table with keys {', '.join(self.keys)}"

    def json_schema(self) -> dict[str, Any]:
        variants = self.variants[1] if self.variants is not None else {}
        varying = {name for variant in variants.values() for name in variant.kinds}  # each variant says their kind
        properties = {}
        for name, key in self.keys.items():
            schema = {} if name in varying else dict(key.kind.json_schema())
            text = key.doc + ("; " if key.doc else "") + key.kind.expected()
            if key.default is not None and _json_plain(key.default):
                schema["default"] = key.default
                text += f" (default {json.dumps(key.default)})"
            schema.setdefault("description", text)
            properties[name] = schema
        schema = {"type": "object", "properties": properties,
                  "additionalProperties": self.others.json_schema() if self.others is not None else False}
        if self.doc:
            schema["description"] = self.doc
        required = [name for name, key in self.keys.items() if key.required]
        if required:
            schema["required"] = required
        rules = [_exactly_one_schema(group) for group in self.exactly_one]
        rules += [{"not": _any_two_schema(group)} for group in self.at_most_one]
        if self.variants is not None:
            discriminator, variants = self.variants
            for value, variant in variants.items():
                then: dict[str, Any] = {"propertyNames": {"enum": [*self.common, *variant.keys]}}
                if variant.required:
                    then["required"] = list(variant.required)
                if variant.exactly_one:
                    then["allOf"] = [_exactly_one_schema(group) for group in variant.exactly_one]
                if varying:
                    then["properties"] = {name: variant.kinds.get(name, self.keys[name].kind).json_schema()
                                          for name in sorted(varying)}
                rules.append({"if": {"properties": {discriminator: {"const": value}}, "required": [discriminator]},
                              "then": then})
        if rules:
            schema["allOf"] = rules
        schema.update(self.extra)
        return schema


def _json_plain(value: Any) -> bool:
    return not (isinstance(value, float) and not math.isfinite(value))


def _exactly_one_schema(group: tuple[str, ...]) -> dict[str, Any]:
    return {"oneOf": [{"required": [key]} for key in group]}


def _any_two_schema(group: tuple[str, ...]) -> dict[str, Any]:
    pairs = [[a, b] for i, a in enumerate(group) for b in group[i + 1:]]
    return {"anyOf": [{"required": pair} for pair in pairs]} if len(pairs) > 1 else {"required": pairs[0]}


def json_schema(table: Table, title: str, schema_id: str | None = None) -> dict[str, Any]:
    """The JSON Schema (draft 07) of a file whose top level is ``table``: what Taplo checks a TOML file by."""
    schema = {"$schema": "http://json-schema.org/draft-07/schema#", "title": title}
    if schema_id:
        schema["$id"] = schema_id
    return {**schema, **table.json_schema()}


FOLDER_NAME = String(pattern=FOLDER_NAME_RE.pattern, max_length=FOLDER_NAME_MAX_CHARS, what=FOLDER_NAME_EXPECTED)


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
               non_empty: bool = True, expected: str = "a string", max_chars: int | None = None) -> Any:
        """A string (not blank, unless ``non_empty`` is false; at most ``max_chars`` long); ``expected``
        says what it names."""
        if key not in table:
            return self._absent(where, key, default)
        return self.as_string(table[key], key_path(where, key), non_empty=non_empty, expected=expected,
                              max_chars=max_chars)

    def as_string(self, value: Any, where: str, *, non_empty: bool = True, expected: str = "a string",
                  max_chars: int | None = None) -> str:
        if not isinstance(value, str):
            raise self.bad_value(where, value, "is not a string", expected)
        if non_empty and not value.strip():
            raise self.bad_value(where, value, "is empty", "a non-empty string" if expected == "a string" else expected)
        if max_chars is not None and len(value) > max_chars:
            raise self.bad_value(where, value, f"is {len(value)} characters long",
                                 f"{expected} of at most {max_chars} characters")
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

    def read(self, table: Mapping[str, Any], key: str, where: str, spec: Table, default: Any = DECLARED,
             **bounds: float) -> Any:
        """``table[key]`` checked by its declaration in ``spec``; absent, ``default`` when given
        (:data:`MISSING`: required here), else the declared default (a required key has none). ``bounds`` narrow a number's declared ones
        with what only the rest of the file says (``high`` = the scenario's duration). Scalars
        only: a kind with its own method (arrays, tables) is read by it."""
        item = spec.keys[key]
        if default is DECLARED:
            default = MISSING if item.required else item.default
        kind = dataclasses.replace(item.kind, **bounds) if bounds else item.kind
        if isinstance(kind, Number):
            return self.number(table, key, where, default, low=kind.low, high=kind.high, low_open=kind.low_open,
                               high_open=kind.high_open, allow_inf=kind.allow_inf)
        if isinstance(kind, Integer):
            return self.integer(table, key, where, default, low=kind.low)
        if isinstance(kind, Choice):
            return self.choice(table, key, where, kind.choices, default)
        if isinstance(kind, Boolean):
            return self.boolean(table, key, where, default)
        if kind is FOLDER_NAME:
            return self.folder_name(table, key, where)
        if isinstance(kind, String) and kind.pattern is None:
            return self.string(table, key, where, default, non_empty=kind.non_empty, expected=kind.what,
                               max_chars=kind.max_length)
        raise TypeError(f"{spec.label}: {key} is {type(kind).__name__}, which Reader.read does not read")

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


SCHEMA_DIRECTIVE = "#:schema "  # an editor's first-line comment (Taplo, Even Better TOML): not part of the file's content


def without_schema_directive(text: str) -> str:
    """``text`` without its leading ``#:schema`` line: what a file says, apart from where its editor schema is."""
    if text.startswith(SCHEMA_DIRECTIVE):
        return text.partition("\n")[2]
    return text

