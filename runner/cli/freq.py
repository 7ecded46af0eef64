"""``sortie freq RUN_DIR``: frequency responses of a run's outputs to its pilot commands, with coherence,
beside JSBSim's linearization, low-order equivalent systems and their MIL-STD-1797A levels."""

from __future__ import annotations

import argparse
import sys

from sortie.formatting import format_number
from sortie.io import to_json
from sortie.runner.cli.options import (
    RUN_DIR,
    add_flying_qualities_options,
    add_hidden_alias,
    add_measured_options,
    measured_mapping,
)
from sortie.runner.cli.status import EXIT_OK

# the difference columns of the comparison table and their widths
_DIFFERENCE_WIDTHS = (("max_gain_difference_db", 12), ("max_phase_difference_deg", 15), ("rms_gain_difference_db", 7),
                      ("rms_phase_difference_deg", 8))


def add_commands(subparsers) -> None:
    freq = subparsers.add_parser("freq", help="frequency responses of a run (a sweep) beside the linearization, with LOES")
    freq.add_argument("run_dir", type=RUN_DIR, metavar="RUN_DIR|FILE",
                      help="a run directory (from sortie run), best a chirp; or a CSV or Parquet file with --mapping or --map")
    add_flying_qualities_options(freq)
    add_measured_options(freq)
    freq.add_argument("--no-linearize", action="store_true", help="skip JSBSim's linearization")
    freq.add_argument("--no-plot", dest="no_plots", action="store_true", help="write no Bode plots")
    add_hidden_alias(freq, "--no-plots", "no_plots", action="store_true")
    freq.add_argument("--json", action="store_true", help="print the result as JSON")
    freq.set_defaults(handler=_freq)


def _freq(args: argparse.Namespace) -> int:
    from sortie.runner.studies.frequency_analysis import FREQUENCY_FILE, analyse_run_frequency

    mapping = measured_mapping(args)
    if mapping is None:
        out = args.run_dir if args.out is None else args.out
        result = analyse_run_frequency(args.run_dir, args.aircraft_class, args.category, not args.no_linearize,
                                       not args.no_plots, out).to_dict()
        written = out / FREQUENCY_FILE
    else:
        from sortie.runner.studies.measured_analysis import analyse_measured_frequency

        result = analyse_measured_frequency(args.run_dir, mapping, args.aircraft_class, args.category, args.max_gap,
                                            args.out, not args.no_plots).to_dict()
        written = args.out / FREQUENCY_FILE if args.out is not None else None
    for note in result["notes"]:
        if note.startswith("no linearization"):
            print(f"sortie freq: warning: {note}; identified responses only", file=sys.stderr)
    if args.json:
        print(to_json(result), end="")
        return EXIT_OK
    print(f"where coherence >= {result['coherence_usable']}: identified against the linearization")
    print(f"{'response':22s} {'points':>6s} {'band [rad/s]':>14s} {'max |dG| dB':>12s} {'max |dphi| deg':>15s} "
          f"{'rms dG':>7s} {'rms dphi':>8s}")
    for c in result["comparisons"]:
        band = f"{c['band_rad_s'][0]:.2f}-{c['band_rad_s'][1]:.1f}" if c["band_rad_s"] else "-"
        numbers = " ".join(format_number(c[key], f"{width}.3g") for key, width in _DIFFERENCE_WIDTHS)
        print(f"{c['output'] + ' / ' + c['input']:22s} {c['points']:6d} {band:>14s} {numbers}")
    for fit in result["equivalent_systems"]:
        parameters = ", ".join(f"{k} {v:.4g}" for k, v in fit["parameters"].items())
        costs = ", ".join(f"{k} {v:.1f}" for k, v in fit["mismatch_cost"].items())
        print(f"\nLOES {fit['name']} ({fit['band_rad_s'][0]:.2g}-{fit['band_rad_s'][1]:.2g} rad/s): {parameters}")
        print(f"  mismatch cost {costs} (below 10 excellent, above 100 the form does not hold)")
        for note in fit["notes"]:
            print(f"  ! {note}")
    modes = result["time_domain_modes"]
    if modes:
        listed = "; ".join(f"{name} " + (f"{m['omega_n_rad_s']:.4g} rad/s, zeta {m['zeta']:.3g}" if m["omega_n_rad_s"]
                                         else f"lambda {m['eigenvalue_real']:.4g} 1/s") + (" (flagged)" if m["flagged"] else "")
                           for name, m in modes.items())
        print(f"\ntime-domain modes of the same trace: {listed}")
    qualities = result["flying_qualities"]
    print(f"\nflying qualities (MIL-STD-1797A), class {qualities['aircraft_class']}, category {qualities['category']}:")
    for c in qualities["criteria"]:
        level = f"Level {c['level']}" if c["level"] <= 3 else "worse than Level 3"
        print(f"  {c['criterion']:38s} {c['value']:10.4g}  {level:18s} {c['note']}")
    for note in result["notes"]:
        print(f"note: {note}")
    for plot in result["plots"]:
        print(f"wrote {plot}")
    if written is not None:
        print(f"wrote {written}")
    return EXIT_OK
