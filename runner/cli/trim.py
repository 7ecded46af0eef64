"""``sortie trim AIRCRAFT``: trim an aircraft in straight flight and print the equilibrium."""

from __future__ import annotations

import argparse

from sortie.io import to_json
from sortie.runner.cli.options import (
    ALTITUDE_FT,
    ALTITUDE_FT_TEXT,
    FINITE,
    GAMMA_DEG,
    GAMMA_DEG_TEXT,
    MACH,
    MACH_TEXT,
    aircraft_choices_text,
)
from sortie.runner.cli.status import EXIT_OK


def add_commands(subparsers) -> None:
    trim = subparsers.add_parser("trim", help="trim an aircraft in straight flight and print the equilibrium")
    trim.add_argument("aircraft", metavar="AIRCRAFT", help=f"an aircraft by name: {aircraft_choices_text()}")
    trim.add_argument("--mach", type=MACH, required=True, help=f"Mach number{MACH_TEXT}")
    trim.add_argument("--altitude-ft", type=ALTITUDE_FT, required=True,
                      help=f"altitude above sea level [ft]{ALTITUDE_FT_TEXT}")
    trim.add_argument("--gamma-deg", type=GAMMA_DEG, default=0.0, help=f"flight-path angle [deg]{GAMMA_DEG_TEXT} (default 0)")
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
