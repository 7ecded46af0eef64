"""``sortie steady-roll``, ``sortie roll-continuation``, ``sortie bifurcation-example``: roll coupling."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from sortie.formatting import format_number
from sortie.io import to_json, write_json

# sortie.analysis.roll_coupling.AXES and sortie.runner.studies.steady_roll.P_MAX_RAD_S, written
# out so that building the parser imports no numerics (tests/runner/test_steady_roll.py compares them)
AXIS_CHOICES = ("body", "velocity")
P_MAX_DEFAULT_RAD_S = 7.0
from sortie.runner.cli.options import ALTITUDE_FT, FINITE, MACH, OUTPUT_DIR, POSITIVE
from sortie.runner.cli.status import EXIT_OK


def add_commands(subparsers) -> None:
    steady = subparsers.add_parser("steady-roll", help="steady-roll eigenvalues against roll rate; critical roll rate "
                                   "per angle of attack, body vs velocity axis")
    steady.add_argument("target", metavar="AIRCRAFT|SCENARIO", help="pss, f18, or a scenario file (its condition)")
    steady.add_argument("--axis", choices=(*AXIS_CHOICES, "both"), default="both", help="roll axis (default both)")
    steady.add_argument("--alphas", type=FINITE, nargs="+", metavar="DEG", help="angles of attack [deg] (aircraft only)")
    steady.add_argument("--altitude-ft", type=ALTITUDE_FT, help="altitude [ft] of the alpha series (aircraft only)")
    steady.add_argument("--p-max", type=POSITIVE, default=P_MAX_DEFAULT_RAD_S,
                        help=f"largest roll rate [rad/s] (default {P_MAX_DEFAULT_RAD_S:g})")
    steady.add_argument("--json", action="store_true", help="print the result as JSON")
    steady.add_argument("--out", type=OUTPUT_DIR, metavar="DIR", help="write steady-roll.json and root-locus PNGs here")
    steady.set_defaults(handler=_steady_roll)

    cont = subparsers.add_parser("roll-continuation", help="steady roll rate against aileron: branches, folds, Hopf points")
    cont.add_argument("--aircraft", default="pss", help="the aircraft, pss or f18 (default pss)")
    cont.add_argument("--altitude-ft", type=ALTITUDE_FT, default=25000.0,
                      help="altitude [ft] of the 1-g trim the elevator is held at (default 25000)")
    cont.add_argument("--mach", type=MACH, default=0.6, help="Mach number of that trim (default 0.6)")
    cont.add_argument("--aileron-max-deg", type=FINITE, default=6.0,
                      help="largest aileron (stick right) [deg] the branches are traced to (default 6)")
    cont.add_argument("--json", action="store_true", help="print the result as JSON")
    cont.add_argument("--out", type=OUTPUT_DIR, metavar="DIR", help="write roll-continuation.json and .png here")
    cont.set_defaults(handler=_roll_continuation)

    cubic = subparsers.add_parser("bifurcation-example", help="the thesis's x' = x^3 + C1 x + C2 traced against C2")
    cubic.add_argument("--c1", type=FINITE, default=-3.0, help="C1 (default -3)")
    cubic.add_argument("--json", action="store_true", help="print the result as JSON")
    cubic.add_argument("--out", type=OUTPUT_DIR, metavar="DIR", help="write bifurcation-example.png here")
    cubic.set_defaults(handler=_bifurcation_example)


def _steady_roll(args: argparse.Namespace) -> int:
    from sortie.analysis.figures import save_figure
    from sortie.analysis.roll_coupling import AXES, plot_root_locus
    from sortie.runner.scenario.parse import load_scenario
    from sortie.runner.studies.steady_roll import reference_from_scenario, steady_roll_study

    axes = AXES if args.axis == "both" else (args.axis,)
    if args.target.endswith(".toml") or os.path.isfile(args.target):  # False for a name no file can have
        study = steady_roll_study("", axes=axes, p_max=args.p_max,
                                  references=[reference_from_scenario(load_scenario(Path(args.target)))])
    else:
        study = steady_roll_study(args.target, args.alphas, args.altitude_ft, axes=axes, p_max=args.p_max)
    written = []
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        write_json(args.out / "steady-roll.json", study.to_dict())
        written.append(args.out / "steady-roll.json")
        for ref, by_axis in zip(study.references, study.sweeps):
            alpha = math.degrees(ref.alpha_rad)
            figure = plot_root_locus([by_axis[a] for a in axes],
                                     f"{study.aircraft}: alpha {alpha:.1f} deg, Mach {ref.mach:.3f}, {ref.altitude_ft:.0f} ft")
            written.append(save_figure(figure, args.out / f"root-locus-alpha{alpha:.1f}.png"))
    if args.json:
        print(to_json(study.to_dict()), end="")
        return EXIT_OK
    print(f"{study.aircraft}: critical steady roll rate [rad/s] (first eigenvalue in the right half-plane, or fold)")
    print("  ".join(f"{h:>12s}" for h in ("alpha [deg]", "Mach", "elev [deg]", *(f"{a} axis" for a in axes))))
    for row in study.to_pandas().to_dict(orient="records"):
        cells = [f"{row['alpha_deg']:.2f}", f"{row['mach']:.3f}", f"{row['elevator_deg']:.2f}"]
        cells += [format_number(row[f"critical_p_{a}_rad_s"], ".3f", missing="stable") for a in axes]
        print("  ".join(f"{c:>12s}" for c in cells))
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def _roll_continuation(args: argparse.Namespace) -> int:
    from sortie.analysis.figures import save_figure
    from sortie.analysis.roll_coupling import plot_branches
    from sortie.runner.studies.steady_roll import roll_continuation_study

    study = roll_continuation_study(args.aircraft, args.altitude_ft, args.mach, args.aileron_max_deg)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        write_json(args.out / "roll-continuation.json", study.to_dict())
        figure = plot_branches(study.branches, state_index=2, state_label="steady roll rate p [rad/s]",
                               param_label="aileron delta_a [deg] (negative: stick right)", param_scale=180 / math.pi)
        save_figure(figure, args.out / "roll-continuation.png")
    if args.json:
        print(to_json(study.to_dict()), end="")
        return EXIT_OK
    ref = study.reference
    print(f"{ref.aircraft} at Mach {ref.mach:.3f}, {ref.altitude_ft:.0f} ft, alpha {math.degrees(ref.alpha_rad):.2f} deg, "
          f"elevator {math.degrees(ref.elevator_rad):.2f} deg: {len(study.branches)} branch(es)")
    for jump in study.jumps:
        landing = ", ".join(f"{p:.3f}" for p in jump.stable_p_rad_s) or "none"
        print(f"  {jump.kind:4s} at aileron {math.degrees(jump.aileron_rad):+.3f} deg, p {jump.p_at_point_rad_s:.3f} "
              f"rad/s; stable steady rolls there: {landing} rad/s")
    if args.out is not None:
        print(f"wrote {args.out / 'roll-continuation.json'}, {args.out / 'roll-continuation.png'}")
    return EXIT_OK


def _bifurcation_example(args: argparse.Namespace) -> int:
    from sortie.analysis.continuation import cubic_fold_c2, trace_cubic_example
    from sortie.analysis.figures import save_figure
    from sortie.analysis.roll_coupling import plot_branch

    branch = trace_cubic_example(args.c1)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        figure = plot_branch(branch, 0, "x equilibrium", "C2", title=f"x' = x^3 + C1 x + C2, C1 = {args.c1:g}")
        save_figure(figure, args.out / "bifurcation-example.png")
    if args.json:
        out = branch.to_dict()
        out["analytic_folds_c2"] = list(cubic_fold_c2(args.c1))
        print(to_json(out), end="")
        return EXIT_OK
    print(f"x' = x^3 + C1 x + C2, C1 = {args.c1:g}, C2 from -3 to 3: {len(branch.params)} points")
    for p, x in branch.folds:
        print(f"  fold at C2 = {p:+.6f}, x = {x[0]:+.6f}")
    if not branch.folds:
        print("  no fold")
    print(f"  analytic folds: {', '.join(f'{c:+.6f}' for c in cubic_fold_c2(args.c1)) or 'none'}")
    return EXIT_OK
