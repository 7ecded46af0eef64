"""``sortie elevator-continuation``: steady-flight equilibria against elevator at a fixed throttle."""

from __future__ import annotations

import argparse
import math

from sortie.io import to_json, write_json
from sortie.runner.cli.options import ALTITUDE_FT, MACH, OUTPUT_DIR
from sortie.runner.cli.status import EXIT_OK


def add_commands(subparsers) -> None:
    cont = subparsers.add_parser("elevator-continuation", help="steady flight at fixed throttle against elevator: "
                                 "stability, folds and Hopf points")
    cont.add_argument("aircraft", help="a sortie aircraft, e.g. f18-harv")
    cont.add_argument("--mach", type=MACH, required=True, help="Mach number of the level trim the branch starts at")
    cont.add_argument("--altitude-ft", type=ALTITUDE_FT, required=True,
                      help="altitude [ft] of that trim and of every equilibrium (density frozen)")
    cont.add_argument("--json", action="store_true", help="print the result as JSON")
    cont.add_argument("--out", type=OUTPUT_DIR, metavar="DIR", help="write elevator-continuation.json and .png here")
    cont.set_defaults(handler=_elevator_continuation)


def _elevator_continuation(args: argparse.Namespace) -> int:
    from sortie.analysis.figures import save_figure
    from sortie.analysis.roll_coupling import plot_branches
    from sortie.runner.studies.flight_equilibria import elevator_continuation_study

    study = elevator_continuation_study(args.aircraft, args.mach, args.altitude_ft)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        write_json(args.out / "elevator-continuation.json", study.to_dict())
        figure = plot_branches(study.branches, state_index=1, state_label="angle of attack [deg]",
                               param_label="elevator delta_e [deg] (negative: trailing edge up)",
                               param_scale=180 / math.pi, state_scale=180 / math.pi)
        save_figure(figure, args.out / "elevator-continuation.png")
    if args.json:
        print(to_json(study.to_dict()), end="")
        return EXIT_OK
    print(f"{study.aircraft} at {study.altitude_ft:.0f} ft, throttle {study.throttle_norm:.4f} (the level trim at "
          f"Mach {study.start_mach:g}, elevator {math.degrees(study.start_elevator_rad):.3f} deg)")
    print(f"  {'point':5s} {'elevator [deg]':>14s} {'alpha [deg]':>11s} {'beta [deg]':>10s} {'V [ft/s]':>9s} "
          f"{'gamma [deg]':>11s} {'omega [rad/s]':>13s}")
    for p in study.special_points():
        omega = f"{p['omega_rad_s']:.4f}" if p["omega_rad_s"] is not None else "-"
        print(f"  {p['kind']:5s} {p['elevator_deg']:14.4f} {p['alpha_deg']:11.3f} {p['beta_deg']:10.3f} "
              f"{p['vt_fps']:9.1f} {p['gamma_deg']:11.2f} {omega:>13s}")
    if args.out is not None:
        print(f"wrote {args.out / 'elevator-continuation.json'}, {args.out / 'elevator-continuation.png'}")
    return EXIT_OK
