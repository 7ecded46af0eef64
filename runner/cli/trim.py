"""``sortie trim AIRCRAFT``: trim an aircraft in straight flight and print the equilibrium."""

from __future__ import annotations

import argparse

from sortie.io import to_json
from sortie.runner.cli.options import FINITE, number
from sortie.runner.cli.status import EXIT_OK


def add_commands(subparsers) -> None:
    trim = subparsers.add_parser("trim", help="trim an aircraft in straight flight and print the equilibrium")
    trim.add_argument("aircraft", metavar="AIRCRAFT", help="sortie aircraft (f18, pss) or stock JSBSim aircraft")
    trim.add_argument("--mach", type=number(0.0, 10.0, low_open=True), required=True, help="Mach number")
    trim.add_argument("--altitude-ft", type=FINITE, required=True, help="altitude above sea level [ft]")
    trim.add_argument("--gamma-deg", type=FINITE, default=0.0, help="flight-path angle [deg] (default 0)")
    trim.add_argument("--heading-deg", type=FINITE, default=0.0, help="true heading [deg] (default 0)")
    trim.add_argument("--json", action="store_true", help="print the result as JSON")
    trim.set_defaults(handler=_trim)


def _trim(args: argparse.Namespace) -> int:
    from sortie.runner.flight.trim import trim_aircraft

    result = trim_aircraft(args.aircraft, args.mach, args.altitude_ft, args.gamma_deg, args.heading_deg)
    if args.json:
        print(to_json(result.to_dict()), end="")
        return EXIT_OK
    print(f"{result.aircraft}: {result.mode} trim")
    for title, values in (("state", result.state), ("commands", result.commands),
                          ("surfaces", result.surfaces), ("residuals", result.residuals)):
        print(f"  {title}:")
        for key, value in values.items():
            print(f"    {key:28s} {value: .6g}")
    return EXIT_OK
