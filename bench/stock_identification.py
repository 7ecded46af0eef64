"""Survey: `sortie modes` on JSBSim's stock aircraft at random conditions from their envelopes.

Every stock aircraft with a nominal condition below is tried at ``--conditions`` conditions drawn
at random (seeded: ``--seed``; every condition is printed) from its envelope: altitude 0.4-1.6x the
nominal (at least 1000 ft), airspeed 0.85-1.2x the nominal. An aircraft that does not trim there
is listed as such. Each condition is flown three times (fourth-order integrators at 480 Hz, logged
at 60 Hz; at 240 Hz the 787-8's short period came out +0.29 %, 3.9 standard errors, at 480 Hz +0.15 %:
a control system reads the state one frame old, docs/identification.md): a 1-s elevator pulse (0.02 of the pilot command, 200 s), a 2-s aileron pulse (0.05,
120 s) and a 2-s rudder pulse (0.05, 120 s), each with its baseline companion (the same flight
without the input, whose drift is taken out of the trace: fuel burn, a trim not quite steady);
each run is identified as the pilot flies it and
compared with the linearization that describes it (JSBSim's, checked by flying it with the run's
inputs: docs/identification.md). Counts, over the unflagged quantities compared with a reference
that describes the flight, those beyond 3 standard errors and those beyond 5 % (omega_n) / 10 %
(zeta, time constants); quantities of a mode whose response lasts past the time the flight without inputs
leaves the trim ("left the trim"; a mode whose response is over by then is compared as any other),
those whose linearization does not describe the flight, those whose
reference JSBSim's linearization does not determine ("reference not reliable": not smooth in the
trim point, or moved by its rigid-body columns differentiated again; decided from the linearizations
alone), and those whose bar is itself wider than that limit, are counted apart. Tallies the flag reasons by kind.
With ``--rate-check`` each run is also flown at twice its frame rate, with ``--amplitude-check`` at
half its input amplitude, and every verdict is given a second time with those checks in the bar
(``sortie modes --rate-check --amplitude-check``), both counted.
Prints Markdown. Not timed.

Usage: python bench/stock_identification.py --seed 1 --conditions 2 [--rate-check] [--amplitude-check] [AIRCRAFT ...]
"""

from __future__ import annotations

import argparse
import random
import re
import sys
import tempfile
from pathlib import Path

from sortie.analysis.amplitude_check import HALF, apply_amplitude_check
from sortie.analysis.frame_rate_check import FINER, apply_frame_rate_check
from sortie.analysis.reference_reliability import LIMIT_PERCENT
from sortie.errors import SortieError
from sortie.formatting import format_number
from sortie.runner.run import fly_baseline, run_scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.mode_analysis import (
    analyse_run,
    check_run_amplitude,
    check_run_frame_rate,
    finer_rate_text,
    scaled_inputs_text,
)

JET, FIGHTER = (20000, "mach", 0.6), (10000, "mach", 0.6)
# nominal condition: (altitude [ft], speed key, value); conditions are drawn around it
NOMINAL = {
    "737": (30000, "vt_fps", 750.0), "787-8": JET, "A320": JET, "B747": JET, "MD11": JET, "global5000": JET,
    "Concorde": (20000, "mach", 0.8), "f16": FIGHTER, "f15": FIGHTER, "f22": (20000, "mach", 0.8), "T38": FIGHTER,
    "A4": FIGHTER, "F4N": FIGHTER, "F80C": (10000, "mach", 0.4), "c172p": (5000, "airspeed_kts", 100.0),
    "c172r": (5000, "airspeed_kts", 100.0), "c172x": (5000, "airspeed_kts", 100.0), "c182": (5000, "airspeed_kts", 110.0),
    "c310": (5000, "airspeed_kts", 130.0), "pa28": (3000, "airspeed_kts", 90.0), "J3Cub": (2000, "airspeed_kts", 70.0),
    "Camel": (2000, "airspeed_kts", 80.0), "p51d": (5000, "airspeed_kts", 180.0), "pc7": (5000, "airspeed_kts", 150.0),
    "t6texan2": (5000, "airspeed_kts", 200.0), "T37": (5000, "airspeed_kts", 200.0), "DHC6": (5000, "airspeed_kts", 120.0),
    "L410": (5000, "airspeed_kts", 130.0), "C130": (5000, "airspeed_kts", 200.0), "B17": (5000, "airspeed_kts", 150.0),
    "OV10": (5000, "airspeed_kts", 150.0), "f104": FIGHTER, "fokker100": JET, "fokker50": (15000, "airspeed_kts", 220.0),
    "dr1": (2000, "airspeed_kts", 70.0), "XB-70": (30000, "mach", 0.9),
}
PULSES = (("elevator", 0.02, 1.0, 200.0), ("aileron", 0.05, 2.0, 120.0), ("rudder", 0.05, 2.0, 120.0))
SCENARIO = """[scenario]
name = "{name}"
description = "stock-aircraft survey"
baseline_run = true
aircraft = "{aircraft}"
duration_s = {duration}
rate_hz = 480.0
integrators = {{ rotational = "adams-bashforth-4", translational = "adams-bashforth-4", rotational_position = "adams-bashforth-4", translational_position = "adams-bashforth-4" }}

[initial]
altitude_ft = {altitude:.0f}.0
{speed_key} = {speed:.4g}

[[inputs]]
channel = "{channel}"
shape = "pulse"
start_s = 1.0
duration_s = {width}
amplitude_norm = {amplitude}

[log]
rate_hz = 60.0
"""


def draw_conditions(aircraft: str, seed: int, count: int) -> list[tuple[float, str, float]]:
    """``count`` conditions of the aircraft's envelope, from a generator seeded by (seed, aircraft)."""
    altitude, key, value = NOMINAL[aircraft]
    rng = random.Random(f"{seed}:{aircraft}")
    return [(max(1000.0, round(altitude * rng.uniform(0.4, 1.6), -2)), key, value * rng.uniform(0.85, 1.2))
            for _ in range(count)]


def survey_condition(aircraft, condition, out, rate_check=False, amplitude_check=False):
    """Rows (one per compared quantity) and failures of one condition's three pulses; with
    ``rate_check`` or ``amplitude_check`` each row also holds the row with those checks applied ("checked")."""
    altitude, key, speed = condition
    rows, failures = [], []
    for channel, amplitude, width, duration in PULSES:
        name = f"{aircraft}-{channel}-{altitude:.0f}-{speed:.4g}"
        text = SCENARIO.format(name=name, aircraft=aircraft, duration=duration, altitude=altitude, speed_key=key,
                               speed=speed, channel=channel, width=width, amplitude=amplitude)
        try:
            run = run_scenario(parse_scenario(text, name), out, after=(fly_baseline,))
            if run.record.status != "completed":
                failures.append(f"{channel}: not flown ({run.record.stop_reason})")
                continue
            analysis = analyse_run(run.run_dir)
            comparison = analysis.comparison
            if amplitude_check:
                amplitude, _ = check_run_amplitude(scaled_inputs_text(text, name, HALF), name, analysis.estimates)
                comparison = apply_amplitude_check(comparison, amplitude)
            if rate_check:
                frame_rate, _ = check_run_frame_rate(finer_rate_text(text, name, FINER), name, analysis.estimates)
                comparison = apply_frame_rate_check(comparison, frame_rate)
            checked = comparison.to_dict()["rows"] if amplitude_check or rate_check else None
            result = analysis.to_dict()
        except SortieError as exc:
            failures.append(f"{channel}: {str(exc).splitlines()[0]}")
            continue
        check = result["reference_check"]
        reference = check["reference"] if check else "none"
        departure = (f"{', '.join(check['departed'])} from {check['departs_at_s']:.3g} s; why: {check['departure_cause']}"
                     if check and check["departed"] else "")
        for i, row in enumerate(result["comparison"]["rows"]):
            rows.append(dict(row, run=name, reference=reference, departure=departure,
                             checked=dict(checked[i], run=name, reference=reference) if checked else None))
    return rows, failures


def classify(row) -> str:
    """'flagged', 'left the trim' (the flight without inputs leaves the trim: no linearization there
    describes it), 'no reference' (the linearization does not describe the flight), 'reference not
    reliable' (the linearization is not smooth in the trim point for that mode: linearized again at
    trims with the airspeed stepped a few tenths of a percent it jumps; decided from the linearizations
    alone), 'no linearized value',
    'bar wider than the limit' (within 3 standard errors of the reference, but the standard error itself
    is beyond the relative limit: the run does not determine the quantity to that precision, e.g. a
    phugoid zeta of 0.005 that decays 6 % over the record), 'wrong' (unflagged, beyond 3 standard errors
    or the relative limit) or 'right'."""
    if row["flags"]:
        return "flagged"
    if row["reference_describes_flight"] is False:
        return "left the trim" if row.get("left_the_trim") else "no reference"
    if row.get("reference_reliable") is False:
        return "reference not reliable"
    if row["linearized"] is None or row["difference_percent"] is None:
        return "no linearized value"
    beyond_std = (row["difference_in_std"] or 0.0) > 3.0
    beyond_relative = abs(row["difference_percent"]) > LIMIT_PERCENT[row["quantity"]]
    bar = row.get("comparison_std") or row["fitted_std"]  # the bar the difference is measured in
    if beyond_relative and not beyond_std and bar is not None and (
            100.0 * bar / abs(row["fitted"]) > LIMIT_PERCENT[row["quantity"]]):
        return "bar wider than the limit"
    return "wrong" if beyond_std or beyond_relative else "right"


def _wrong_line(row, linear) -> str:
    bar = row.get("comparison_std") or row["fitted_std"]
    return (f"- {row['run']} {row['mode']} {row['quantity']}: {row['fitted']:.5g} ± {format_number(bar, '.2g')} "
            f"against {linear} ({row['difference_percent']:+.1f} %, {row['difference_in_std'] or 0.0:.1f} standard errors)")


def flag_bin(row) -> int:
    """A flagged quantity against its reference: 0 within the relative limit anyway (the flag may have
    been over-eager), 1 beyond it (the flag kept a wrong number out), 2 no reference value to tell."""
    if row["difference_percent"] is None or row["reference_describes_flight"] is False:
        return 2
    return 0 if abs(row["difference_percent"]) <= LIMIT_PERCENT[row["quantity"]] else 1


def flag_kinds(row) -> list[str]:
    """The kinds of a flagged row's reasons: each reason up to its first ':' or '(' with the numbers,
    channels and mode names taken out ("aileron is moved by feedback" -> "is moved by feedback")."""
    kinds = []
    for reason in row["flags"]:
        if reason.startswith("the linear model's own response"):
            kinds.append("the linear model's own response refuses it")
            continue
        head = re.split(r"[:(]", reason, maxsplit=1)[0]
        head = re.sub(r"^the residual of \S+", "the residual", head)
        head = re.sub(r"^\S+ (is moved by feedback)", r"\1", head)
        kinds.append(head.strip())
    return kinds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("aircraft", nargs="*", help=f"stock aircraft (default all: {', '.join(NOMINAL)})")
    parser.add_argument("--seed", type=int, default=1, help="the conditions' seed")
    parser.add_argument("--conditions", type=int, default=2, help="conditions per aircraft")
    parser.add_argument("--rate-check", action="store_true",
                        help="also give every verdict with the frame-rate check (sortie modes --rate-check)")
    parser.add_argument("--amplitude-check", action="store_true",
                        help="also give every verdict with the amplitude check (sortie modes --amplitude-check)")
    args = parser.parse_args()
    names = [name for name, on in (("frame-rate", args.rate_check), ("amplitude", args.amplitude_check)) if on]
    checks = f"the {' and '.join(names)} check{'s' if len(names) > 1 else ''}" if names else ""
    counts, wrong, untrimmed, flagged, unreliable, left, left_rows = {}, [], [], {}, [], {}, []
    counts_checked, wrong_checked = {}, []
    print(f"seed {args.seed}, {args.conditions} conditions per aircraft{f', with {checks}' if checks else ''}\n")
    extra = (f" ± std with {checks} | verdict with {checks} |", "---|---|") if checks else ("", "")
    print("| aircraft | condition | run | mode | quantity | fitted | ± std (as compared) | reference | linearized | verdict |"
          + extra[0])
    print("|---|---|---|---|---|---|---|---|---|---|" + extra[1])
    with tempfile.TemporaryDirectory() as out:
        for aircraft in args.aircraft or NOMINAL:
            for condition in draw_conditions(aircraft, args.seed, args.conditions):
                where = f"{condition[0]:.0f} ft, {condition[1]} {condition[2]:.4g}"
                print(f"{aircraft} {where}", file=sys.stderr, flush=True)
                rows, failures = survey_condition(aircraft, condition, Path(out), args.rate_check, args.amplitude_check)
                if failures and not rows:
                    untrimmed.append(f"- {aircraft} at {where}: {'; '.join(failures)}")
                    continue
                untrimmed += [f"- {aircraft} at {where}: {f}" for f in failures]
                for row in rows:
                    verdict = classify(row)
                    counts[verdict] = counts.get(verdict, 0) + 1
                    bar = row.get("comparison_std") or row["fitted_std"]  # the fit's bar widened as compared
                    std = f"{bar:.2g}" if bar is not None else "–"
                    linear = f"{row['linearized']:.4g}" if row["linearized"] is not None else "–"
                    against = "" if row["compared_with"] == "linearization" else (
                        f" (against its response fitted: {row['linear_response_fitted']:.4g})")
                    line = (f"| {aircraft} | {where} | {row['run'].split('-')[-3]} | {row['mode']} | {row['quantity']} | "
                            f"{row['fitted']:.4g} | {std} | {row['reference']}{against} | {linear} | {verdict} |")
                    if row["checked"] is not None:
                        checked = row["checked"]
                        verdict_checked = classify(checked)
                        counts_checked[verdict_checked] = counts_checked.get(verdict_checked, 0) + 1
                        line += f" {format_number(checked['comparison_std'], '.2g')} | {verdict_checked} |"
                        if verdict_checked == "wrong":
                            wrong_checked.append(_wrong_line(checked, linear))
                    print(line, flush=True)
                    if verdict == "flagged":
                        for kind in dict.fromkeys(flag_kinds(row)) | {"(any)": None}:
                            flagged.setdefault(kind, [0, 0, 0])[flag_bin(row)] += 1
                    if verdict == "reference not reliable":  # what it would have been against that reference
                        unreliable.append(f"- {row['run']} {row['mode']} {row['quantity']}: {row['fitted']:.5g} ± {std} "
                                          f"against {linear} ({row['difference_percent']:+.1f} %; the linearization with "
                                          f"its rigid-body columns differentiated again: "
                                          f"{format_number(row.get('redifferentiated'), '.4g')}): would be "
                                          f"{classify(dict(row, reference_reliable=None))}")
                    if verdict == "wrong":
                        wrong.append(_wrong_line(row, linear))
                    if row["departure"]:
                        left[row["run"]] = row["departure"]
                    if verdict == "left the trim":  # what it would have been against the trim's linearization
                        left_rows.append(f"- {row['run']} {row['mode']} {row['quantity']}: {row['fitted']:.5g} ± {std} "
                                         f"against {linear} ({format_number(row['difference_percent'], '+.1f')} %, "
                                         f"{format_number(row['difference_in_std'], '.1f')} standard errors): would be "
                                         f"{classify(dict(row, reference_describes_flight=None))}")
    print("\nnot identified (no trim, or no run):")
    print("\n".join(untrimmed) or "none")
    print(f"\nquantities: {', '.join(f'{k} {v}' for k, v in sorted(counts.items()))}")
    print(f"unflagged quantities beyond 3 standard errors or 5 % (omega_n) / 10 % (zeta, time constants): {len(wrong)}")
    print("\n".join(wrong))
    if checks:
        print(f"\nwith {checks}: {', '.join(f'{k} {v}' for k, v in sorted(counts_checked.items()))}")
        print(f"unflagged quantities beyond 3 standard errors or the relative limit: {len(wrong_checked)}")
        print("\n".join(wrong_checked))
    print(f"\nleft the trim without inputs (the states beyond a small perturbation, and why): {len(left)} runs")
    print("\n".join(f"- {run}: {departure}" for run, departure in left.items()))
    print("what those runs' unflagged quantities would have been against the trim's linearization:")
    print("\n".join(left_rows) or "none")
    print(f"\nreference not reliable (the linearization not smooth in the trim point): {len(unreliable)}")
    print("\n".join(unreliable))
    print("\nflag reasons (a flagged quantity counts once per kind of reason it has; '(any)' counts each once): "
          "quantities within the relative limit of the reference anyway / beyond it / with no reference value")
    for kind, (close, far, none) in sorted(flagged.items(), key=lambda item: -sum(item[1])):
        print(f"- {kind}: {close} / {far} / {none}")


if __name__ == "__main__":
    main()
