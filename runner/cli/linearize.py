"""``sortie linearize SCENARIO``: JSBSim's linear model at the scenario's trim, and its modes."""

from __future__ import annotations

import argparse

from sortie.io import to_json
from sortie.runner.cli.status import EXIT_OK


def add_commands(subparsers) -> None:
    """Add ``linearize`` to the ``sortie`` command's subparsers."""
    parser = subparsers.add_parser(
        "linearize",
        help="trim at a scenario's initial condition, take JSBSim's linear model and print its modes",
    )
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario file (.toml) or the name of one (scenarios/, the examples)")
    parser.add_argument("--json", action="store_true", help="print the linear model's matrices and the modes as JSON")
    parser.set_defaults(handler=_linearize)


def _linearize(args: argparse.Namespace) -> int:
    from sortie.analysis.linear_modes import TABLE_COLUMNS, classify_modes
    from sortie.project import resolve_file
    from sortie.runner.flight.linearize import linearize_scenario
    from sortie.runner.scenario.parse import load_scenario

    model = linearize_scenario(load_scenario(resolve_file(args.scenario)))
    modes = classify_modes(model)
    if args.json:
        print(to_json({"model": model.to_dict(), "modes": modes.to_dict()}), end="")
        return EXIT_OK
    condition = model.condition
    trim = condition["trim"]
    print(f"{condition['scenario_name']} ({condition['aircraft']}): {trim['mode']} trim, "
          f"linear model from {condition['linearization']}")
    for key, value in trim["state"].items():
        print(f"  {key:28s} {value: .6g}")
    for key, value in trim["commands"].items():
        print(f"  {key:28s} {value: .6g}")
    rows = [TABLE_COLUMNS, *modes.table()]
    widths = [max(len(row[i]) for row in rows) for i in range(len(TABLE_COLUMNS))]
    print()
    for n, row in enumerate(rows):
        print("  ".join(cell.ljust(width) for cell, width in zip(row, widths)).rstrip())
        if n == 0:
            print("  ".join("-" * width for width in widths))
    for note in modes.notes:
        print(f"note: {note}")
    return EXIT_OK
