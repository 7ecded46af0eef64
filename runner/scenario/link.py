"""Link a parsed scenario to an aircraft: every property it names must be in the model's catalogue."""

from __future__ import annotations

import difflib
from collections.abc import Iterable

from sortie.errors import ScenarioError
from sortie.runner.scenario.model import Scenario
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


def _catalogue_name(name: str) -> str:
    name = name.strip()
    if name.endswith(")") and " (" in name:  # query_property_catalog lists "name (RW)"
        name = name[: name.rindex(" (")]
    return strip_zero_index(name)


def strip_zero_index(name: str) -> str:
    return name.replace("[0]", "")


# ----------------------------------------------------------------------------------------------
# Parsing


