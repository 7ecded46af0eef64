"""``sortie static-margin``: the lab manual's static-margin study on the F-18, in one command."""

from __future__ import annotations

import argparse
from pathlib import Path

from sortie.io import to_json

_COLUMNS = (("static_margin", "SM [%c]", 100.0, ".1f"), ("cg_shift_in", "CG [in]", 1.0, "+.2f"),
            ("trim_alpha_deg", "trim a [deg]", 1.0, ".2f"), ("cm_zero_alpha_deg", "Cm=0 a [deg]", 1.0, ".2f"))
_MODE_COLUMNS = ("short_period", "phugoid")
from sortie.runner.cli.options import OUTPUT_DIR, number, worker_count
from sortie.runner.cli.status import EXIT_OK

# A static margin to fly, a fraction of the chord: stable (> 0) and with the CG on the airframe.
STATIC_MARGIN = number(0.0, 0.25, low_open=True)


def add_commands(subparsers) -> None:
    study = subparsers.add_parser("static-margin", help="F-18 coefficient curves and elevator pulses at several CG positions")
    study.add_argument("--out", type=OUTPUT_DIR, default=Path("runs/static-margin"), metavar="DIR",
                       help="where runs, plot and table go (default runs/static-margin)")
    study.add_argument("--margins", type=STATIC_MARGIN, nargs="+", metavar="SM",
                       help="static margins to fly, fractions of the chord (default 0.10 0.0582 0.03 0.01)")
    study.add_argument("--pulse-deg", type=number(0.0, 10.0, low_open=True), help="elevator pulse [deg] (default 0.25)")
    study.add_argument("--workers", type=worker_count, metavar="N",
                       help="local processes flying the pulses (default: the CPU count; at most 4 per CPU)")
    study.add_argument("--json", action="store_true", help="print the result as JSON")
    study.set_defaults(handler=_static_margin)


def _static_margin(args: argparse.Namespace) -> int:
    from sortie.runner.studies.static_margin import (
        DEFAULT_STATIC_MARGINS,
        PULSE_DEG,
        run_static_margin_study,
    )

    study = run_static_margin_study(args.out, tuple(args.margins or DEFAULT_STATIC_MARGINS),
                                    PULSE_DEG if args.pulse_deg is None else args.pulse_deg, workers=args.workers)
    if args.json:
        print(to_json(study.to_dict()), end="")
        return EXIT_OK
    neutral = study.neutral_point
    print(f"neutral point {neutral.x_in:.2f} in aft of the reference CG "
          f"(c-bar {neutral.chord_in:.1f} in; CL_alpha {neutral.cl_alpha_per_deg:.4f} /deg)")
    header = [title for _, title, _, _ in _COLUMNS] + [
        f"{mode.replace('_', ' ')} {q} {kind}" for mode in _MODE_COLUMNS for q in ("wn", "zeta") for kind in ("fit", "lin")]
    print("  ".join(f"{h:>12s}" for h in header))
    for row in study.table.to_dict(orient="records"):
        cells = [format(row[key] * scale, spec) if row[key] is not None else "-" for key, _, scale, spec in _COLUMNS]
        cells += [f"{row[f'{mode}_{q}_{kind}']:.4f}" for mode in _MODE_COLUMNS
                  for q in ("omega_n", "zeta") for kind in ("fitted", "linearized")]
        print("  ".join(f"{c:>12s}" for c in cells))
    print(f"wrote {study.plot_path}, {args.out / 'static-margin.json'}, {args.out / 'coefficient-curves.csv'}; "
          f"the pulses in {study.sweep.out_dir}")
    return EXIT_OK
