"""Link a parsed scenario to an aircraft: every property it names must be in the model's catalogue."""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Iterable
from types import MappingProxyType

from sortie.errors import ScenarioError
from sortie.runner.scenario.model import Scenario, TrimmedValue
from sortie.runner.scenario.pilot_models import MEASURED
from sortie.schema import quote_key


def validate_properties(scenario: Scenario, known: Iterable[str]) -> None:
    """Check every JSBSim property the scenario names against the aircraft's property catalogue.

    Checked: ``initial.properties`` keys (anything under ``ic/`` is always allowed there), input
    targets, event ``set`` keys, event condition properties and log signals. An index ``[0]``
    is dropped before the check (JSBSim's catalogue omits it), as is a catalogue entry's access
    suffix such as `` (RW)``.

    Parameters
    ----------
    scenario
        A parsed scenario.
    known
        Property names of the loaded aircraft (e.g. from ``FGFDMExec.query_property_catalog("")``).

    Raises
    ------
    ScenarioError
        One line per unknown property, each with its key path and the nearest known names.
    """
    catalogue = {_catalogue_name(name) for name in known}
    catalogue.discard("")
    named: list[tuple[str, str]] = []  # (key path, property)
    for prop in scenario.initial.properties:
        if not prop.startswith("ic/"):
            named.append((f"initial.properties.{quote_key(prop)}", prop))
    for i, signal in enumerate(scenario.inputs):
        named.append((f"inputs[{i}].{'channel' if signal.channel else 'property'}", signal.target))
    for i, event in enumerate(scenario.events):
        for prop in event.set_properties:
            named.append((f"events[{i}].set.{quote_key(prop)}", prop))
        for prop, trimmed in event.set_trimmed.items():
            named.append((f"events[{i}].set_trimmed.{quote_key(prop)}", prop))
            named.append((f"events[{i}].set_trimmed.{quote_key(prop)}", trimmed.property))
        if event.when is not None:
            named.append((f"events[{i}].when", event.when.property))
    for i, controller in enumerate(scenario.controllers):
        for prop in dict.fromkeys((controller.command, *MEASURED[controller.kind])):
            named.append((f"controllers[{i}].kind ({controller.kind!r} uses it)", prop))
    for key, signals in (("signals", scenario.log.signals), ("add", scenario.log.extra_signals)):
        for i, prop in enumerate(signals):
            named.append((f"log.{key}[{i}]", prop))

    sorted_catalogue = sorted(catalogue)
    problems = []
    for where, prop in named:
        if strip_zero_index(prop) in catalogue:
            continue
        near = difflib.get_close_matches(strip_zero_index(prop), sorted_catalogue, n=3, cutoff=0.6)
        hint = f"nearest: {', '.join(near)}" if near else "no similar name"
        problems.append(f"{where}: value {prop!r} is not a property of aircraft {scenario.aircraft!r}; {hint}")
    if problems:
        source = str(scenario.source_path) if scenario.source_path else f"<scenario {scenario.name!r}>"
        raise ScenarioError(f"{source}: " + f"\n{source}: ".join(problems))


DAVEML_PREFIX = "daveml:"  # a DAVE-ML variable by its name: daveml:VARID or daveml:MODEL/VARID


def daveml_names(known: Iterable[str]) -> dict[str, tuple[str, ...]]:
    """DAVE-ML names -> the JSBSim properties of sortie-built DAVE-ML models that carry them.

    sortie's DAVE-ML builder makes each variable ``daveml/<model>/<varID>-<units>`` (no suffix for
    ``nd``); a limited input is set there and read through ``daveml/<model>/limited/...``, which is
    left out. Each variable is listed under ``MODEL/VARID`` and ``VARID`` (several properties when
    models share a varID).
    """
    names: dict[str, list[str]] = {}
    for prop in sorted({_catalogue_name(name) for name in known}):
        parts = prop.split("/")
        if len(parts) < 3 or parts[0] != "daveml" or "limited" in parts[2:-1]:
            continue
        var_id = parts[-1].split("-", 1)[0]
        for name in ("/".join(parts[1:-1] + [var_id]), var_id):
            names.setdefault(name, []).append(prop)
    return {name: tuple(props) for name, props in names.items()}


def resolve_daveml_names(scenario: Scenario, known: Iterable[str]) -> Scenario:
    """``scenario`` with every ``daveml:VARID`` (or ``daveml:MODEL/VARID``) replaced by its JSBSim property.

    Resolved wherever a scenario names a property: ``initial.properties`` and ``refine_with``, input
    properties, events' ``set``, ``set_trimmed`` and ``when``, log signals.

    Raises
    ------
    ScenarioError
        A name no DAVE-ML variable of the aircraft has, or one that several models share; one line
        per name, with its key path and the nearest names.
    """
    problems: list[str] = []
    names: dict[str, tuple[str, ...]] | None = None

    def resolve(prop: str, where: str) -> str:
        nonlocal names
        if not prop.startswith(DAVEML_PREFIX):
            return prop
        names = daveml_names(known) if names is None else names
        name = prop[len(DAVEML_PREFIX):]
        found = names.get(name, ())
        if len(found) == 1:
            return found[0]
        if found:
            problems.append(f"{where}: value {prop!r} is a variable of several models ({', '.join(found)}); "
                            f"expected daveml:MODEL/{name}")
        else:
            near = difflib.get_close_matches(name, sorted(names), n=3, cutoff=0.6)
            problems.append(f"{where}: value {prop!r} is not a DAVE-ML variable of aircraft {scenario.aircraft!r}; "
                            + (f"nearest: {', '.join(DAVEML_PREFIX + n for n in near)}" if near else
                               "its DAVE-ML variables: `sortie properties " + scenario.aircraft + "`"))
        return prop

    def mapping(values, where: str):
        return MappingProxyType({resolve(k, f"{where}.{quote_key(k)}"): v for k, v in values.items()})

    ic = scenario.initial
    initial = dataclasses.replace(ic, properties=mapping(ic.properties, "initial.properties"),
                                  refine_with=mapping(ic.refine_with, "initial.refine_with"))
    inputs = tuple(signal if signal.channel else dataclasses.replace(
        signal, target=resolve(signal.target, f"inputs[{i}].property")) for i, signal in enumerate(scenario.inputs))
    events = []
    for i, event in enumerate(scenario.events):
        where = f"events[{i}]"
        trimmed = MappingProxyType({
            resolve(k, f"{where}.set_trimmed.{quote_key(k)}"):
                TrimmedValue(resolve(v.property, f"{where}.set_trimmed.{quote_key(k)}"), v.add)
            for k, v in event.set_trimmed.items()})
        when = event.when and dataclasses.replace(event.when, property=resolve(event.when.property, f"{where}.when"))
        events.append(dataclasses.replace(event, set_properties=mapping(event.set_properties, f"{where}.set"),
                                          set_trimmed=trimmed, when=when))
    log = dataclasses.replace(
        scenario.log, signals=tuple(resolve(s, f"log.signals[{i}]") for i, s in enumerate(scenario.log.signals)),
        extra_signals=tuple(resolve(s, f"log.add[{i}]") for i, s in enumerate(scenario.log.extra_signals)))
    if problems:
        source = str(scenario.source_path) if scenario.source_path else f"<scenario {scenario.name!r}>"
        raise ScenarioError(f"{source}: " + f"\n{source}: ".join(problems))
    if names is None:  # no DAVE-ML name: the scenario as it is
        return scenario
    return dataclasses.replace(scenario, initial=initial, inputs=inputs, events=tuple(events), log=log)


def _catalogue_name(name: str) -> str:
    name = name.strip()
    if name.endswith(")") and " (" in name:  # query_property_catalog lists "name (RW)"
        name = name[: name.rindex(" (")]
    return strip_zero_index(name)


def strip_zero_index(name: str) -> str:
    return name.replace("[0]", "")


# ----------------------------------------------------------------------------------------------
# Parsing


