"""``sortie modes RUN_DIR``: modes identified from a run's trace, beside JSBSim's linearization,
with flying-qualities levels; ``sortie modes FILE --mapping MAP``: the same from a CSV or Parquet
history sortie did not fly (measured data: gaps, uneven sampling, a time offset)."""

from __future__ import annotations

import argparse
import sys

from sortie.formatting import format_number
from sortie.io import to_json
from sortie.runner.cli.options import (
    ERROR_BARS,
    MAX_OFFSET_S,
    POSITIVE,
    RUN_DIR,
    WEIGHTINGS,
    add_flying_qualities_options,
    add_measured_options,
    measured_mapping,
)
from sortie.runner.cli.status import EXIT_OK


def add_commands(subparsers) -> None:
    modes = subparsers.add_parser("modes", help="identify a run's modes and compare them with the linearization")
    modes.add_argument("run_dir", type=RUN_DIR, metavar="RUN_DIR|FILE",
                       help="a run directory (from sortie run), or a CSV or Parquet file with --mapping or --map")
    add_flying_qualities_options(modes)
    add_measured_options(modes)
    modes.add_argument("--time-offset", action="store_true",
                       help="FILE: estimate the outputs' time offset against the inputs (fcs/ columns) with the modes")
    modes.add_argument("--max-offset", type=POSITIVE, default=MAX_OFFSET_S, metavar="S",
                       help=f"FILE: search the time offset in +-S seconds (default {MAX_OFFSET_S:g})")
    modes.add_argument("--error-bars", choices=ERROR_BARS, default="residual",
                       help="FILE: 'residual' (default): the Cramer-Rao bound corrected for coloured residuals; "
                            "'with-structure': plus the model-structure bound, as for a run")
    modes.add_argument("--weighting", choices=WEIGHTINGS, default="signal",
                       help="FILE: the fit's output weights: 'signal' (default): 1 / each output's standard "
                            "deviation, so the result does not move with the noise level; 'residual': 1 / its "
                            "residual, as for a run (for a noise-free history, e.g. another simulator's)")
    modes.add_argument("--bare-airframe", action="store_true",
                       help="identify the airframe alone, from the surface positions (default: the aircraft as the "
                            "pilot flies it, from the pilot commands where a control system moves a surface)")
    modes.add_argument("--no-linearize", action="store_true", help="skip JSBSim's linearization")
    modes.add_argument("--amplitude-check", action="store_true",
                       help="RUN_DIR: fly the scenario again at half its input amplitudes and put each quantity's "
                            "amplitude bias into its bar (the flight-test linearity check)")
    modes.add_argument("--rate-check", action="store_true",
                       help="RUN_DIR: fly the scenario again at twice its frame rate and put each quantity's "
                            "frame-rate bias into the bar its difference from the linearization is measured in "
                            "(the simulation's discretisation, e.g. a control system reading the state a frame old)")
    modes.add_argument("--json", action="store_true", help="print the result as JSON")
    modes.set_defaults(handler=_modes)


def print_reference_check(check: dict | None) -> None:
    """The linear model flown with the trace's inputs: its fit fraction per output, and the verdict."""
    from sortie.analysis.linear_replay import format_fraction

    if check is None:
        return
    replay = check["replay"]
    fractions = ", ".join(f"{name} {format_fraction(value)}" for name, value in replay["fit_fraction"].items())
    print(f"\nlinear model flown with the trace's inputs: fit {fractions}")
    frozen = check["frozen_replay"]
    if frozen is not None:
        fractions = ", ".join(f"{name} {format_fraction(value)}" for name, value in frozen["fit_fraction"].items())
        print(f"  with {', '.join(replay['extra_states'])} frozen: fit {fractions}")
    print(f"  reference: {check['reference']}")
    for reason in replay["reasons"]:
        print(f"  ! {reason}")


def print_smoothness(smoothness: dict | None) -> None:
    """The reference linearized again at stepped trims: the modes that are not smooth in the trim point."""
    if smoothness is None:
        return
    steps = ", ".join(f"{100 * f:+g} %" for f in smoothness["fractions"][1:])
    bad = smoothness["unsmooth"] + [f"{name} (absent at a stepped trim)" for name in smoothness["missing"]]
    verdict = f"not smooth: {', '.join(bad)} (reference not reliable)" if bad else "smooth"
    print(f"\nlinearization at the trim with {smoothness['step']} stepped {steps}: {verdict}")


def print_redifferentiated_columns(columns: dict | None) -> None:
    """The reference with its rigid-body columns differentiated again: the entries of A that moved, and the
    modes that move beyond half their limit."""
    if columns is None:
        return
    moved = [f"{key} {percent:+.1f} %" for key, percent in columns["differences_percent"].items()
             if key in columns["unreliable"]] + [f"{name} (absent)" for name in columns["missing"]]
    verdict = f"moves {', '.join(moved)} (reference not reliable)" if moved else "no mode moves beyond half its limit"
    entries = [f"d({row})/d({state}) {v['jsbsim']:.4g} -> {v['redifferentiated']:.4g}"
               for state, rows in columns["moved"].items() for row, v in rows.items()]
    print(f"linearization with its rigid-body columns differentiated again: {verdict}"
          + (f"\n  moved by over 0.1 %: {', '.join(entries)}" if entries else ""))


def print_amplitude_check(check: dict | None) -> None:
    """Each quantity at the amplitude flown and at the check's, the bias b and the small-amplitude value q0."""
    if check is None:
        return
    print(f"\namplitude check (inputs x{check['scale']:g}): b = amplitude bias to first order, q0 = small-amplitude "
          f"value; ± std above = hypot(± q0 noise, ± ampl., ± floor) (modes.json: amplitude_check.bar)")
    print(f"{'mode':14s} {'quantity':18s} {'fitted':>12s} {'at x' + format(check['scale'], 'g'):>12s} {'b':>10s} "
          f"{'q0':>12s} {'± q0 noise':>10s} {'± ampl.':>10s} {'± floor':>10s}")
    for row in check["rows"]:
        print(f"{row['mode']:14s} {row['quantity']:18s} {row['fitted']:12.5g} "
              f"{format_number(row['fitted_smaller'], '12.5g')} {format_number(row['bias'], '10.2g')} "
              f"{format_number(row['small_amplitude_value'], '12.5g')} {format_number(row['small_amplitude_noise_std'], '10.2g')} "
              f"{format_number(row['amplitude_std'], '10.2g')} {format_number(row['structure_floor_std'], '10.2g')}"
              f"{'  ' + row['note'] if row['note'] else ''}")


def print_frame_rate_check(check: dict | None) -> None:
    """Each quantity at the run's frame rate and at twice it, the bias b and the zero-step value."""
    if check is None:
        return
    print(f"\nframe-rate check ({check['rate_hz']:g} and {check['finer_rate_hz']:g} Hz): b = frame-rate bias to first "
          f"order, in the bar diff/std is measured in (modes.json: frame_rate_check.bar)")
    print(f"{'mode':14s} {'quantity':18s} {'fitted':>12s} {'at ' + format(check['finer_rate_hz'], 'g') + ' Hz':>12s} "
          f"{'b':>10s} {'zero step':>12s}")
    for row in check["rows"]:
        print(f"{row['mode']:14s} {row['quantity']:18s} {row['fitted']:12.5g} "
              f"{format_number(row['fitted_finer'], '12.5g')} {format_number(row['bias'], '10.2g')} "
              f"{format_number(row['continuous_value'], '12.5g')}{'  ' + row['note'] if row['note'] else ''}")


def _modes(args: argparse.Namespace) -> int:
    from sortie.errors import AnalysisError
    from sortie.runner.studies.mode_analysis import analyse_run

    inputs = "bare-airframe" if args.bare_airframe else "pilot"
    mapping = measured_mapping(args)
    if mapping is None:
        out = args.run_dir if args.out is None else args.out
        result = analyse_run(args.run_dir, args.aircraft_class, args.category, not args.no_linearize, inputs,
                             out, args.amplitude_check, args.rate_check).to_dict()
        written = out / "modes.json"
    elif args.amplitude_check or args.rate_check:
        option = "--amplitude-check" if args.amplitude_check else "--rate-check"
        raise AnalysisError(f"{args.run_dir}: {option} needs a run directory sortie flew (it flies the scenario "
                            f"again); a measured history cannot be flown again")
    else:
        from sortie.runner.studies.measured_analysis import analyse_measured_modes

        result = analyse_measured_modes(args.run_dir, mapping, args.aircraft_class, args.category, inputs,
                                        args.time_offset, args.max_offset, args.error_bars, args.max_gap,
                                        args.out, weighting=args.weighting).to_dict()
        written = args.out / "modes.json" if args.out is not None else None
    if mapping is None and not args.no_linearize and result["linearized"] is None:  # the comparison column stays empty: say so
        reasons = [n for n in result["notes"] if n.startswith("no linearization")] or ["no linearization"]
        print(f"sortie modes: warning: {'; '.join(reasons)}; fitted modes only", file=sys.stderr)
    if args.json:
        print(to_json(result), end="")
        return EXIT_OK
    for estimate in result["estimates"]:
        used = ", ".join(f"{name} ({estimate['input_columns'].get(name, '?')})" for name in estimate["inputs"])
        print(f"{estimate['axis']}: inputs {used}; outputs {', '.join(estimate['outputs'])}; "
              f"window {estimate['window_s'][0]:g}-{estimate['window_s'][1]:g} s")
        for line in estimate["diagnostics"]:
            print(f"  ! {line}")
    print_reference_check(result["reference_check"])
    print_smoothness(result.get("smoothness"))
    print_redifferentiated_columns(result.get("redifferentiated_columns"))
    print(f"\n{'mode':14s} {'quantity':18s} {'fitted':>12s} {'± std':>10s} {'± outputs':>10s} {'linearized':>12s} "
          f"{'lin. resp.':>12s} {'diff %':>8s} {'diff/std':>8s}")
    for row in result["comparison"]["rows"]:
        print(f"{row['mode']:14s} {row['quantity']:18s} {row['fitted']:12.5g} "
              f"{format_number(row['fitted_std'], '10.2g') if not row['flags'] else format('flagged', '>10s')} "
              f"{format_number(row['output_set_spread'], '10.2g')} {format_number(row['linearized'], '12.5g')} "
              f"{format_number(row['linear_response_fitted'], '12.5g')} "
              f"{format_number(row['difference_percent'], '8.2f')} {format_number(row['difference_in_std'], '8.1f')}"
              f"{'' if row['reference_describes_flight'] is not False else '  (reference does not describe the flight)'}"
              f"{'  (response outlasts the trim: see the notes)' if row['left_the_trim'] else ''}"
              f"{'' if row['compared_with'] == 'linearization' else '  (against lin. resp.)'}"
              f"{'  (reference not reliable: see the checks above)' if row['reference_reliable'] is False else ''}")
    print_amplitude_check(result["amplitude_check"])
    print_frame_rate_check(result["frame_rate_check"])
    for note in result["comparison"]["notes"] + result["notes"]:
        print(f"note: {note}")
    qualities = result["flying_qualities"]
    print(f"\nflying qualities, class {qualities['aircraft_class']}, category {qualities['category']}:")
    for c in qualities["criteria"]:
        level = f"Level {c['level']}" if c["level"] <= 3 else "worse than Level 3"
        margin = f"margin {c['margin_std']:.1f} std" if c["margin_std"] is not None else ""
        flag = "" if c["determinate"] else " (indeterminate: a boundary within 2 std)"
        print(f"  {c['criterion']:34s} {format_number(c['value'], '10.4g')}  {level:18s} {margin}{flag} {c['note']}")
    if written is not None:
        print(f"\nwrote {written}")
    return EXIT_OK
