"""``sortie compare A B``: two traces (run folders, or CSV/Parquet files with a column mapping)
compared with the reference tolerances, with ``sortie check``'s report and plots.

Exit status 0 when A matches B within the tolerances, 1 when not, 2 on bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sortie.runner.cli.options import OUTPUT_DIR, OUTPUT_FILE, add_hidden_alias


def add_commands(subparsers) -> None:
    compare = subparsers.add_parser(
        "compare", help="compare two traces (run folders or mapped CSV/Parquet files) with the reference tolerances",
        description="Compare trace A with trace B (B plays the reference) signal by signal, as sortie check does.")
    compare.add_argument("a", type=Path, metavar="A", help="a run directory, or a CSV or Parquet file (with --mapping)")
    compare.add_argument("b", type=Path, metavar="B", help="the trace compared with: a run directory or a file")
    compare.add_argument("--mapping", type=Path, metavar="TOML",
                         help="column mapping of the files among A and B (docs/regression.md)")
    compare.add_argument("--map", dest="maps", action="append", default=[], metavar="COL=PROP[:CONV]",
                         help="map a column onto a JSBSim property; 'Time=time_s' names the time column")
    compare.add_argument("--scenario", metavar="NAME",
                         help="the scenario whose tolerances apply (default: A's when A is a run)")
    compare.add_argument("--references", type=OUTPUT_DIR, metavar="DIR",
                         help="the reference store whose manifest.toml holds the tolerances (default references/)")
    compare.add_argument("--out", type=OUTPUT_DIR, default=Path("runs/compare"), metavar="DIR",
                         help="where a failing comparison's history and plots go (default runs/compare)")
    compare.add_argument("--no-plot", dest="no_plots", action="store_true", help="no overlay plots of failing signals")
    add_hidden_alias(compare, "--no-plots", "no_plots", action="store_true")
    compare.add_argument("--verbose", action="store_true", help="print every signal's row, not only failing ones")
    compare.add_argument("--junit", type=OUTPUT_FILE, metavar="FILE", help="also write a JUnit XML report")
    compare.add_argument("--json", action="store_true", help="print the report as JSON")
    compare.set_defaults(handler=_compare)


def _compare(args: argparse.Namespace) -> int:
    from sortie import project
    from sortie.runner.cli.check import column_mapping, finish_check_report, print_check_progress
    from sortie.runner.record.manifest import MANIFEST_NAME, load_manifest
    from sortie.runner.studies.compare import compare_sources

    mapping = column_mapping(args.mapping, args.maps) if args.mapping is not None or args.maps else None
    references = args.references or project.references_dir()
    result = compare_sources(args.a, args.b, mapping, args.scenario, args.out, load_manifest(references / MANIFEST_NAME),
                             plots=not args.no_plots)
    print_check_progress(result, args.json)
    return finish_check_report(args, [result])
