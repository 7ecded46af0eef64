"""``references/manifest.toml``: the tolerances and wrap-around angles of reference checks.

The file's keys are documented in ``docs/regression.md``; it is read strictly by
:class:`sortie.schema.Reader` (an unknown key is an AnalysisError naming it and the nearest
valid one). The comparison itself is :func:`sortie.analysis.regression.compare_traces`. No JSBSim.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from sortie import project
from sortie.analysis.multi_source import KnownOutside
from sortie.analysis.regression import (
    DEFAULT_KIND_TOLERANCES,
    DEFAULT_TOLERANCE,
    Tolerance,
    ToleranceTable,
)
from sortie.errors import AnalysisError
from sortie.schema import ArrayOf, Key, MapOf, Number, Reader, String, Table, key_path, read_toml

MANIFEST_NAME = "manifest.toml"
# The declared keys of a manifest (sortie.schema's vocabulary): read by them, and `sortie schema manifest`.
_TOLERANCE_KEYS = Table("a tolerance", {"abs": Key(Number(low=0.0), default=0.0), "rel": Key(Number(low=0.0), default=0.0)},
                        extra={"minProperties": 1})
_TOLERANCE_MAP = MapOf(_TOLERANCE_KEYS, what="a table of name = { abs, rel }")
_KNOWN_OUTSIDE_KEYS = Table("a known-outside entry", {
    "by": Key(Number(low=0.0, low_open=True), True, doc="how far outside the band the signal may lie"),
    "cause": Key(String(what="a non-empty string (the cause)"), True),
})
_PROPERTY_NAMES = ArrayOf(String(non_empty=False, what="a property name"))
_TOLERANCES_KEYS = Table("[tolerances]", {
    "default": Key(_TOLERANCE_KEYS), "kinds": Key(_TOLERANCE_MAP, doc="by unit suffix"), "signals": Key(_TOLERANCE_MAP),
})
_SCENARIO_KEYS = Table("[scenarios.NAME]", {
    "default": Key(_TOLERANCE_KEYS), "kinds": Key(_TOLERANCE_MAP), "tolerances": Key(_TOLERANCE_MAP),
    "wrap_angles": Key(_PROPERTY_NAMES, doc="further signals compared as angles (every -deg/-rad name already is)"),
    "known_outside": Key(MapOf(_KNOWN_OUTSIDE_KEYS, what='a table of signal = { by = <how far outside, > 0>, cause = "..." }')),
    "known_early_end": Key(_KNOWN_OUTSIDE_KEYS),
})
MANIFEST_FILE = Table("the manifest", {
    "wrap_angles": Key(_PROPERTY_NAMES, doc="further signals compared as angles (every -deg/-rad name already is)"),
    "tolerances": Key(_TOLERANCES_KEYS),
    "scenarios": Key(MapOf(_SCENARIO_KEYS, what="a table of scenario name = { default, kinds, tolerances, "
                                                  "wrap_angles, known_outside, known_early_end }")),
})
_MANIFEST_KEYS = MANIFEST_FILE


@dataclass(frozen=True)
class Manifest:
    """``references/manifest.toml``: tolerances and wrap-around angles, with per-scenario overrides."""

    default: Tolerance = DEFAULT_TOLERANCE
    kinds: Mapping[str, Tolerance] = field(default_factory=lambda: DEFAULT_KIND_TOLERANCES)
    signals: Mapping[str, Tolerance] = field(default_factory=lambda: MappingProxyType({}))
    wrap_angles: tuple[str, ...] = ()  # besides every angle (is_angle): names that are angles by other units
    scenarios: Mapping[str, Mapping[str, Any]] = field(default_factory=lambda: MappingProxyType({}))
    source: str = "<defaults>"

    def tolerances_for(self, scenario: str) -> ToleranceTable:
        """The tolerance table of one scenario: the manifest's, then the scenario's overrides."""
        own = self.scenarios.get(scenario, {})
        return ToleranceTable(
            default=own.get("default", self.default),
            kinds=MappingProxyType({**self.kinds, **own.get("kinds", {})}),
            signals=MappingProxyType({**self.signals, **own.get("tolerances", {})}),
        )

    def wrap_angles_for(self, scenario: str) -> tuple[str, ...]:
        return tuple(self.scenarios.get(scenario, {}).get("wrap_angles", self.wrap_angles))

    def known_outside_for(self, scenario: str) -> Mapping[str, KnownOutside]:
        """The signals of one scenario declared known outside its multi-source band (signal -> bound, cause)."""
        return self.scenarios.get(scenario, {}).get("known_outside", MappingProxyType({}))

    def known_early_end_for(self, scenario: str) -> KnownOutside | None:
        """How far [s] the run of one scenario may end before the last source of its multi-source reference, and why."""
        return self.scenarios.get(scenario, {}).get("known_early_end")


def load_manifest(path: Path | str | None = None) -> Manifest:
    """Read a manifest of tolerances; a missing file gives the defaults.

    Parameters
    ----------
    path
        The manifest (default the project's ``references/manifest.toml``).

    Raises
    ------
    AnalysisError
        Not TOML, an unknown key, a tolerance that is not a number >= 0, or a known-outside entry
        without a bound ``by`` > 0 or a non-empty ``cause``; the message names the file, the key
        path, the value and what was expected.
    """
    path = Path(path) if path is not None else project.references_dir() / MANIFEST_NAME
    if not path.is_file():
        return Manifest(source=str(path))
    _, data = read_toml(path, AnalysisError, "manifest")
    reader = Reader(str(path), AnalysisError)
    reader.table(data, "", _MANIFEST_KEYS, "the manifest")
    tolerances = reader.table(data.get("tolerances", {}), "tolerances", _TOLERANCES_KEYS, "[tolerances]")
    scenarios = {}
    for name, entry in reader.mapping(data.get("scenarios", {}), "scenarios", "a table of scenario name = "
                                      "{ default, kinds, tolerances, wrap_angles, known_outside, known_early_end }").items():
        where = key_path("scenarios", name)
        entry = reader.table(entry, where, _SCENARIO_KEYS, f"[{where}]")
        own: dict[str, Any] = {}
        if "default" in entry:
            own["default"] = _tolerance(reader, entry["default"], f"{where}.default")
        for key in ("kinds", "tolerances"):
            if key in entry:
                own[key] = _tolerance_map(reader, entry, key, where)
        if "wrap_angles" in entry:
            own["wrap_angles"] = reader.strings(entry, "wrap_angles", where, "a property name")
        if "known_outside" in entry:
            own["known_outside"] = _known_outside_map(reader, entry["known_outside"], key_path(where, "known_outside"))
        if "known_early_end" in entry:
            own["known_early_end"] = _known(reader, entry["known_early_end"], key_path(where, "known_early_end"))
        scenarios[name] = MappingProxyType(own)
    return Manifest(
        default=_tolerance(reader, tolerances["default"], "tolerances.default") if "default" in tolerances
        else DEFAULT_TOLERANCE,
        kinds=MappingProxyType({**DEFAULT_KIND_TOLERANCES, **_tolerance_map(reader, tolerances, "kinds", "tolerances")}),
        signals=_tolerance_map(reader, tolerances, "signals", "tolerances"),
        wrap_angles=reader.strings(data, "wrap_angles", "", "a property name", ()),
        scenarios=MappingProxyType(scenarios), source=str(path),
    )


def _tolerance(reader: Reader, value: Any, where: str) -> Tolerance:
    entry = reader.table(value, where, _TOLERANCE_KEYS, "a tolerance")
    if not entry:
        raise reader.bad_value(where, entry, "is empty", "abs, rel or both (a missing one is 0)")
    return Tolerance(**{key: reader.read(entry, key, where, _TOLERANCE_KEYS) for key in _TOLERANCE_KEYS})


def _tolerance_map(reader: Reader, table: Mapping[str, Any], key: str, where: str) -> Mapping[str, Tolerance]:
    where = key_path(where, key)
    entries = reader.mapping(table.get(key, {}), where, "a table of name = { abs, rel }")
    return MappingProxyType({name: _tolerance(reader, entry, key_path(where, name)) for name, entry in entries.items()})


def _known_outside_map(reader: Reader, value: Any, where: str) -> Mapping[str, KnownOutside]:
    entries = reader.mapping(value, where, 'a table of signal = { by = <how far outside, > 0>, cause = "..." }')
    return MappingProxyType({signal: _known(reader, entry, key_path(where, signal)) for signal, entry in entries.items()})


def _known(reader: Reader, value: Any, where: str) -> KnownOutside:
    entry = reader.table(value, where, _KNOWN_OUTSIDE_KEYS, "a known-outside entry")
    return KnownOutside(by=reader.read(entry, "by", where, _KNOWN_OUTSIDE_KEYS),
                        cause=reader.read(entry, "cause", where, _KNOWN_OUTSIDE_KEYS))
