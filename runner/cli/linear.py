"""The linear toolkit's subcommands: quartic, tf-response, bode, rlocus, pzmap, b747, smd, servo.

Each parses, calls one function of :mod:`analysis`, writes its plot (PNG) under ``--out`` and
prints the numbers (``--json``: only JSON on stdout). A bad argument is an
:class:`~sortie.errors.AnalysisError`, reported on stderr with exit status 2.

Coefficient lists take negative numbers as they are (``--num -1.2 0.5``): none of these
parsers has an option that looks like a negative number, so argparse reads ``-1.2`` as a value.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sortie.formatting import format_number
from sortie.io import to_json
from sortie.runner.cli.options import FINITE, OUTPUT_DIR, POSITIVE, ExactlyN, ExactlyNFormatter
from sortie.runner.cli.status import EXIT_OK

DEFAULT_OUT = "runs/linear"


def _margin(value: float | None, spec: str) -> str:
    """A stability margin; one the response does not have is "nan", as the docs' examples show."""
    return format_number(value, spec, "nan")


def add_commands(commands) -> None:
    """Add the linear-toolkit subcommands to ``commands`` (an argparse subparsers object)."""
    from sortie.analysis.input_kinds import InputKind

    quartic = commands.add_parser(
        "quartic", help="factor a characteristic quartic into its modes (longitudinal, or --lateral)",
        formatter_class=ExactlyNFormatter)
    quartic.add_argument("coefficients", action=ExactlyN, type=FINITE, metavar=("C4", "C3", "C2", "C1", "C0"),
                         help="the five coefficients C4 C3 C2 C1 C0 of s⁴ … s⁰ (any nonzero C4; negative values as they are)")
    quartic.add_argument("--lateral", action="store_true",
                         help="lateral-directional: Dutch roll, roll and spiral (default: short period and phugoid)")
    _common(quartic)
    quartic.set_defaults(handler=_quartic)

    response = commands.add_parser("tf-response", help="time response of a transfer function num/den")
    _num_den(response)
    response.add_argument("--input", choices=[k.value for k in InputKind], default=InputKind.STEP.value,
                          help="input signal (default step); ideal-doublet is the manual's impulse of s·G")
    response.add_argument("--duration", type=POSITIVE, default=None, help="simulated time [s] (default: from the poles)")
    response.add_argument("--amplitude", type=FINITE, default=1.0, help="input amplitude (default 1)")
    response.add_argument("--doublet-width", type=POSITIVE, default=1.0, help="width of each doublet pulse [s] (default 1)")
    _common(response)
    response.set_defaults(handler=_tf_response)

    bode = commands.add_parser("bode", help="Bode plot of num/den with gain and phase margins")
    _num_den(bode)
    _common(bode)
    bode.set_defaults(handler=_bode)

    rlocus = commands.add_parser("rlocus", help="root locus of the loop num/den (gain k >= 0, negative feedback)")
    _num_den(rlocus)
    _common(rlocus)
    rlocus.set_defaults(handler=_rlocus)

    pzmap = commands.add_parser("pzmap", help="pole-zero map of num/den")
    _num_den(pzmap)
    _common(pzmap)
    pzmap.set_defaults(handler=_pzmap)

    b747 = commands.add_parser("b747", help="the lab manual's B747 u/δe and θ/δe cases at static margins 0.2211, 0.6633")
    b747.add_argument("--duration", type=POSITIVE, default=None, help="simulated time [s] (default: phugoid settled)")
    b747.add_argument("--doublet-width", type=POSITIVE, default=1.0, help="width of each finite-doublet pulse [s] (default 1)")
    _common(b747)
    b747.set_defaults(handler=_b747)

    smd = commands.add_parser("smd", help="the lab manual's spring-mass-damper: free, step and ramp responses")
    smd.add_argument("--mass", type=FINITE, default=2.0, help="M [kg] (default 2)")
    smd.add_argument("--stiffness", type=FINITE, default=2.0, help="K [N/m] (default 2)")
    smd.add_argument("--damping", type=FINITE, default=2.0, help="B [N·s/m] (default 2)")
    smd.add_argument("--x0", type=FINITE, default=1.0, help="initial displacement of the free response [m] (default 1)")
    smd.add_argument("--duration", type=POSITIVE, default=20.0, help="simulated time [s] (default 20)")
    _common(smd)
    smd.set_defaults(handler=_smd)

    servo = commands.add_parser("servo", help="the lab manual's servomechanism: closed-loop step response and margins")
    servo.add_argument("--amplifier-gain", type=FINITE, default=1.0, help="A [-] (default 1)")
    servo.add_argument("--k1", type=FINITE, default=1.0, help="load gain K1 [-] (default 1)")
    servo.add_argument("--k2", type=FINITE, default=1.0, help="motor gain K2 [-] (default 1)")
    servo.add_argument("--tl", type=FINITE, default=1.0, help="load time constant T_L [s] (default 1)")
    servo.add_argument("--tm", type=FINITE, default=1.0, help="motor time constant T_M [s] (default 1)")
    servo.add_argument("--duration", type=POSITIVE, default=None, help="simulated time [s] (default: from the poles)")
    _common(servo)
    servo.set_defaults(handler=_servo)


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON (only JSON on stdout)")
    parser.add_argument("--out", type=OUTPUT_DIR, default=DEFAULT_OUT, metavar="DIR", help=f"folder for the PNG (default {DEFAULT_OUT}/)")


def _num_den(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--num", type=FINITE, nargs="+", required=True, metavar="B",
                        help="numerator coefficients, highest power of s first (e.g. --num -1.2 0.5)")
    parser.add_argument("--den", type=FINITE, nargs="+", required=True, metavar="A",
                        help="denominator coefficients, highest power of s first")


def _emit(args: argparse.Namespace, result: dict, lines: list[str], plot: Path) -> int:
    result = {**result, "plot": str(plot)}
    if args.json:
        print(to_json(result), end="")
    else:
        print("\n".join(lines))
        print(f"wrote {plot}")
    return EXIT_OK


def _quartic(args: argparse.Namespace) -> int:
    from sortie.analysis.linear_plots import plot_quartic_modes
    from sortie.analysis.quartic import (
        factor_lateral_quartic,
        factor_longitudinal_quartic,
    )

    factor = factor_lateral_quartic if args.lateral else factor_longitudinal_quartic
    result = factor(args.coefficients)
    lines = []
    for mode in result.modes:
        if hasattr(mode, "omega_n"):
            lines.append(f"{mode.name:13s} ωn = {mode.omega_n:.6g} rad/s  ζ = {mode.zeta:.6g}  "
                         f"period = {format_number(mode.period, '.4g')} s  "
                         f"roots {mode.roots[0]:.6g}, {mode.roots[1]:.6g}")
        else:
            timing = (f"time constant = {format_number(mode.time_constant, '.4g')} s" if mode.stable
                      else f"divergent, time to double = {format_number(mode.time_to_double, '.4g')} s")
            lines.append(f"{mode.name:13s} λ = {mode.root:.6g} 1/s  {timing}")
    plot = plot_quartic_modes(result, Path(args.out) / ("quartic-lateral.png" if args.lateral else "quartic.png"))
    return _emit(args, result.to_dict(), lines, plot)


def _tf_response(args: argparse.Namespace) -> int:
    from sortie.analysis.linear_plots import plot_time_responses
    from sortie.analysis.transfer_functions import simulate_response

    result = simulate_response(args.num, args.den, args.input, duration=args.duration, amplitude=args.amplitude,
                               doublet_width=args.doublet_width)
    lines = [f"{args.input} response of {list(result.num)} / {list(result.den)}",
             f"peak |y| = {result.peak_abs:.6g} at t = {result.time_of_peak:.4g} s, "
             f"final value {result.final_value:.6g} at t = {result.time[-1]:.4g} s"]
    if result.impulse_weight_at_zero:
        lines.append(f"plus a Dirac at t = 0 of weight {result.impulse_weight_at_zero:.6g} (not plotted)")
    plot = plot_time_responses([(args.input, result)], Path(args.out) / f"tf-response-{args.input}.png",
                               title=f"{args.input} response of num/den")
    return _emit(args, result.to_dict(), lines, plot)


def _bode(args: argparse.Namespace) -> int:
    from sortie.analysis.linear_plots import plot_bode
    from sortie.analysis.transfer_functions import compute_frequency_response

    result = compute_frequency_response(args.num, args.den)
    m = result.margins
    lines = [f"gain margin {_margin(m.gain_margin, '.6g')} ({_margin(m.gain_margin_db, '.4g')} dB) at "
             f"{_margin(m.phase_crossover_frequency, '.6g')} rad/s",
             (f"phase margin {_margin(m.phase_margin_deg, '.4g')} deg at "
              f"{_margin(m.gain_crossover_frequency, '.6g')} rad/s"),
             (f"stability margin {_margin(m.stability_margin, '.6g')} at "
              f"{_margin(m.stability_margin_frequency, '.6g')} rad/s")]
    plot = plot_bode(result, Path(args.out) / "bode.png")
    return _emit(args, result.to_dict(), lines, plot)


def _rlocus(args: argparse.Namespace) -> int:
    from sortie.analysis.linear_plots import plot_root_locus
    from sortie.analysis.transfer_functions import compute_root_locus

    result = compute_root_locus(args.num, args.den)
    lines = [f"open-loop poles {', '.join(f'{p:.6g}' for p in result.open_loop_poles)}",
             f"open-loop zeros {', '.join(f'{z:.6g}' for z in result.open_loop_zeros) or 'none'}"]
    lines += [f"crosses the imaginary axis at k = {k:.6g}, ω = {w:.6g} rad/s"
              for k, w in zip(result.crossing_gains, result.crossing_frequencies)] or ["no imaginary-axis crossing"]
    plot = plot_root_locus(result, Path(args.out) / "rlocus.png")
    return _emit(args, result.to_dict(), lines, plot)


def _pzmap(args: argparse.Namespace) -> int:
    from sortie.analysis.linear_plots import plot_pole_zero_map
    from sortie.analysis.transfer_functions import compute_pole_zero_map

    result = compute_pole_zero_map(args.num, args.den)
    lines = [f"poles {', '.join(f'{p:.6g}' for p in result.poles) or 'none'}",
             f"zeros {', '.join(f'{z:.6g}' for z in result.zeros) or 'none'}",
             f"gain k = {result.gain:.6g}, DC gain = {format_number(result.dc_gain, '.6g')}, stable: {result.stable}"]
    plot = plot_pole_zero_map(result, Path(args.out) / "pzmap.png")
    return _emit(args, result.to_dict(), lines, plot)


def _b747(args: argparse.Namespace) -> int:
    from sortie.analysis.lab_exercises import simulate_b747_cases
    from sortie.analysis.linear_plots import plot_b747

    result = simulate_b747_cases(duration=args.duration, doublet_width=args.doublet_width)
    lines = ["peak |u| per input and static margin:"]
    for name, by_sm in result.peak_u().items():
        cells = "  ".join(f"SM {sm}: {peak:.5g}" for sm, peak in by_sm.items())
        verdict = "reduced" if result.speed_response_reduced[name] else "NOT reduced"
        lines.append(f"  {name:14s} {cells}  -> larger static margin: {verdict}")
    lines.append("peak |θ| per input and static margin:")
    for name in ("impulse", "ideal-doublet", "doublet"):
        cells = "  ".join(f"SM {c.transfer_function.static_margin:g}: {c.responses[name].peak_abs:.5g}"
                          for c in result.cases if c.transfer_function.output == "theta")
        lines.append(f"  {name:14s} {cells}")
    plot = plot_b747(result, Path(args.out) / "b747.png")
    return _emit(args, result.to_dict(), lines, plot)


def _smd(args: argparse.Namespace) -> int:
    from sortie.analysis.lab_exercises import simulate_spring_mass_damper
    from sortie.analysis.linear_plots import plot_spring_mass_damper

    result = simulate_spring_mass_damper(args.mass, args.stiffness, args.damping, args.x0, duration=args.duration)
    lines = [f"ωn = {result.omega_n:.6g} rad/s, ζ = {result.zeta:.6g}, ωd = {result.damped_frequency:.6g} rad/s",
             f"step F = 1 N: steady state {result.step_steady_state:.6g} m, peak {result.step_peak:.6g} m "
             f"({result.step_overshoot_percent:.4g} % overshoot)",
             f"ramp F = t N: lag behind t/K {result.ramp_lag:.6g} m",
             f"free from x0 = {result.initial_displacement:g} m: x({result.time[-1]:g} s) = {result.free[-1]:.3g} m"]
    plot = plot_spring_mass_damper(result, Path(args.out) / "smd.png")
    return _emit(args, result.to_dict(), lines, plot)


def _servo(args: argparse.Namespace) -> int:
    from sortie.analysis.lab_exercises import simulate_servo
    from sortie.analysis.linear_plots import plot_servo
    from sortie.analysis.transfer_functions import compute_frequency_response

    result = simulate_servo(args.amplifier_gain, args.k1, args.k2, args.tl, args.tm, duration=args.duration)
    m = result.margins
    lines = [f"open loop {list(result.open_loop_num)} / {list(result.open_loop_den)} ({result.parameters_source})",
             f"closed-loop poles {', '.join(f'{p:.5g}' for p in result.closed_loop_poles)}; stable: {result.stable}",
             f"gain margin {_margin(m.gain_margin, '.6g')} ({_margin(m.gain_margin_db, '.4g')} dB), "
             f"phase margin {_margin(m.phase_margin_deg, '.4g')} deg"]
    if result.step_info:
        info = result.step_info
        lines.append(f"step: overshoot {info['Overshoot']:.4g} %, rise time {info['RiseTime']:.4g} s, "
                     f"settling time (2 %) {info['SettlingTime']:.4g} s, peak {info['Peak']:.4g} at {info['PeakTime']:.4g} s")
    bode = compute_frequency_response(result.open_loop_num, result.open_loop_den)
    plot = plot_servo(result, bode, Path(args.out) / "servo.png")
    return _emit(args, result.to_dict(), lines, plot)
