"""``sortie linearize SCENARIO | RUN_DIR``: JSBSim's linear model at the scenario's trim, and its modes;
given a run directory, the scenario it flew, and the linear model flown with the run's inputs against its trace."""

from __future__ import annotations

import argparse
from pathlib import Path

from sortie.io import to_json
from sortie.runner.cli.options import name_problem
from sortie.runner.cli.status import EXIT_OK


def add_commands(subparsers) -> None:
    """Add ``linearize`` to the ``sortie`` command's subparsers."""
    parser = subparsers.add_parser(
        "linearize",
        help="trim at a scenario's initial condition, take JSBSim's linear model and print its modes",
    )
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario file (.toml) or the name of one (scenarios/, the "
                        "examples), or a run directory: its scenario, and the linear model checked against its trace")
    parser.add_argument("--json", action="store_true", help="print the linear model's matrices and the modes as JSON")
    parser.set_defaults(handler=_linearize)


def _linearize(args: argparse.Namespace) -> int:
    from sortie.analysis.linear_modes import TABLE_COLUMNS, classify_modes
    from sortie.project import resolve_file
    from sortie.runner.cli.modes import print_redifferentiated_columns, print_reference_check, print_smoothness
    from sortie.runner.flight.linearize import linearize_scenario
    from sortie.runner.record.run_record import RUN_RECORD_FILE
    from sortie.runner.scenario.parse import load_scenario
    from sortie.runner.studies.mode_analysis import check_run_reference

    run_dir = Path(args.scenario)
    if name_problem(run_dir) is None and (run_dir / RUN_RECORD_FILE).is_file():  # else a name: resolve_file says why
        model, check, smoothness, column = check_run_reference(run_dir)
    else:
        model, check, smoothness, column = linearize_scenario(load_scenario(resolve_file(args.scenario))), None, None, None
    modes = classify_modes(model)
    if args.json:
        print(to_json({"model": model.to_dict(), "modes": modes.to_dict(),
                       "reference_check": check.to_dict() if check is not None else None,
                       "smoothness": smoothness.to_dict() if smoothness is not None else None,
                       "redifferentiated_columns": column.to_dict() if column is not None else None}), end="")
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
    print_reference_check(check.to_dict() if check is not None else None)
    print_smoothness(smoothness.to_dict() if smoothness is not None else None)
    print_redifferentiated_columns(column.to_dict() if column is not None else None)
    return EXIT_OK
