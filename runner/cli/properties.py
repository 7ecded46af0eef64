"""``sortie properties AIRCRAFT``: an aircraft's DAVE-ML variables by name and their JSBSim properties (``--all``: every property)."""

from __future__ import annotations

import argparse

from sortie.runner.cli.status import EXIT_OK


def add_commands(subparsers) -> None:
    properties = subparsers.add_parser(
        "properties", help="list an aircraft's DAVE-ML variables (daveml:NAME in scenarios) and JSBSim properties",
        description="The DAVE-ML variables of an aircraft built from DAVE-ML, each as a scenario addresses it "
                    "(daveml:VARID, or daveml:MODEL/VARID where models share a name) and the JSBSim property it is.")
    properties.add_argument("aircraft", metavar="AIRCRAFT", help="an aircraft name (sortie examples lists them)")
    properties.add_argument("--all", action="store_true", help="also list every JSBSim property of the model")
    properties.set_defaults(handler=_properties)


def _properties(args: argparse.Namespace) -> int:
    from sortie.runner.flight.plan import aircraft_catalogue
    from sortie.runner.scenario.link import DAVEML_PREFIX, daveml_names

    catalogue = aircraft_catalogue(args.aircraft)
    names = daveml_names(catalogue)
    qualified = {name: props[0] for name, props in names.items() if "/" in name}
    unique = {props[0]: name for name, props in names.items() if "/" not in name and len(props) == 1}
    print(f"{args.aircraft}: {len(qualified)} DAVE-ML variables (in scenarios: daveml:MODEL/VARID, or daveml:VARID "
          f"where no other model has it)")
    width = max((len(DAVEML_PREFIX + name) for name in qualified), default=0)
    for name, prop in sorted(qualified.items()):
        short = f"  (daveml:{unique[prop]})" if prop in unique else ""
        print(f"  {DAVEML_PREFIX + name:<{width}}  {prop}{short}")
    if args.all:
        print(f"{args.aircraft}: {len(catalogue)} JSBSim properties")
        for prop in sorted(catalogue):
            print(f"  {prop}")
    return EXIT_OK
