"""Survey: how the error bars of `identify_modes` compare with the real error, over amplitude series.

The shipped F-18 elevator pulse scaled to 2, 1, 0.5, 0.25, 0.1 deg (the series the bars were
tuned on, issue 28), then held-out series: ``--draws`` shipped pulse scenarios drawn at random
(seeded: ``--seed``), each at its shipped amplitude and ``--scales`` scales drawn log-uniform in
0.05-1. Every run is identified as the pilot flies it and each unflagged mode quantity compared
with JSBSim's linearization of the scenario: the error, the bar / error ratio (covered: >= 1;
tight: <= 3) and the structure part's share of the bar. Prints Markdown, then the counts for
the tuned and the held-out series apart. Not timed.

``--amplitude-check``: each run is analysed as ``sortie modes --amplitude-check`` does (flown again at
half its inputs); the bar is then the comparison's, hypot(noise, 2.4·|b|, response_gap), against the
value the comparison takes (the linearization, or the linear response fitted); the last columns are
b / error, response_gap / error and the single-trace bar (hypot(noise, structure, response_gap))
/ error instead of the structure share; quantities whose half-amplitude fit gives no bias are
counted apart. The last column, the half-amplitude fit's error over the error, tells what the error is
made of: an amplitude part alone (c + k·a^p with c = 0) gives 2^-p, at most 1; a floor that does not
shrink with the amplitude gives about 1; above 1, or negative, parts of both signs.

``--rate-check`` (with ``--amplitude-check``): each run is also flown at twice its frame rate, and the bar adds
that frame-rate bias in quadrature, as the comparison does (``sortie modes --rate-check``).

Usage: python bench/error_bar_series.py --seed 28 --draws 4 --scales 3 [--amplitude-check [--rate-check]]
"""

from __future__ import annotations

import argparse
import math
import random
import re
import tempfile
from pathlib import Path

from sortie.analysis.identification import identify_modes
from sortie.analysis.linear_modes import classify_modes
from sortie.runner.flight.linearize import linearize_scenario
from sortie.runner.record.trace_writer import read_trace
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.mode_analysis import analyse_run

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
TUNED = ("f18-elevator-pulse.toml", (2.0, 1.0, 0.5, 0.25, 0.1))
AMPLITUDE = re.compile(r"amplitude_(deg|norm) = (-?[0-9.]+)")
QUANTITIES = {"complex": (("omega_n_rad_s", "omega_n_std_rad_s"), ("zeta", "zeta_std")),
              "real": (("time_constant_s", "time_constant_std_s"),)}


def draw_series(seed: int, draws: int, scales: int) -> list[tuple[str, tuple[float, ...]]]:
    """Shipped pulse scenarios other than the tuned one, each with its amplitude and random scales of it."""
    names = sorted(p.name for p in SCENARIOS.glob("*.toml")
                   if 'shape = "pulse"' in p.read_text() and p.name != TUNED[0])
    rng = random.Random(seed)
    series = []
    for name in rng.sample(names, draws):
        base = float(AMPLITUDE.search((SCENARIOS / name).read_text()).group(2))
        factors = sorted((round(10 ** rng.uniform(-1.3, 0.0), 3) for _ in range(scales)), reverse=True)
        series.append((name, (base, *(float(f"{base * f:.4g}") for f in factors))))
    return series


def fly_series(name: str, amplitudes: tuple[float, ...], out: Path, amplitude_check: bool = False,
               rate_check: bool = False) -> list[tuple]:
    """(scenario, amplitude, mode, quantity, relative error, bar / error, structure share or b / error)
    per unflagged quantity (with the check, b / error is None where the half-amplitude fit gave no bias)."""
    path = SCENARIOS / name
    text = path.read_text()
    linear = None if amplitude_check else classify_modes(linearize_scenario(parse_scenario(text, str(path))))
    scenario_name = re.search(r'name = "([^"]+)"', text).group(1)
    rows = []
    for amplitude in amplitudes:
        scaled = AMPLITUDE.sub(lambda m, a=amplitude: f"amplitude_{m.group(1)} = {a}", text, count=1).replace(
            f'name = "{scenario_name}"', f'name = "{scenario_name}-{amplitude}"')
        run = run_scenario(parse_scenario(scaled, str(path)), out)
        if amplitude_check:
            rows += [(scenario_name, amplitude, *row) for row in checked_rows(run.run_dir, rate_check)]
            continue
        for estimate in identify_modes(read_trace(run.run_dir)):
            for mode in estimate.modes:
                reference = next((m for m in linear.modes if m.name == mode.name), None)
                if mode.flags or reference is None:
                    continue
                for quantity, std_name in QUANTITIES[mode.kind]:
                    truth, value, std = getattr(reference, quantity, None), getattr(mode, quantity), getattr(mode, std_name)
                    if truth is None or value is None or std is None or value == truth:
                        continue
                    error = abs(value - truth)
                    rows.append((scenario_name, amplitude, mode.name, quantity, error / abs(truth), std / error,
                                 mode.structure_std[quantity] / std if std else 0.0))
    return rows


def checked_rows(run_dir: Path, rate_check: bool = False) -> list[tuple]:
    """(mode, quantity, relative error, bar / error, b / error, response_gap / error, the single-trace
    bar / error, the half-amplitude fit's error / error) per unflagged compared quantity, with the check."""
    analysis = analyse_run(run_dir, amplitude_check=True, frame_rate_check=rate_check)
    rows = []
    for row in analysis.comparison.rows:
        reference = row.linearized if row.compared_with == "linearization" else row.linear_response_fitted
        if row.flags or row.fitted_std is None or reference is None or row.fitted == reference:
            continue
        error, gap = abs(row.fitted - reference), row.response_gap or 0.0
        checked = analysis.amplitude_check.row(row.mode, row.quantity)
        single = math.hypot(checked.noise_std, checked.structure_std, gap)  # the bar without the check
        half = None if checked.fitted_smaller is None else (checked.fitted_smaller - reference) / (row.fitted - reference)
        rate = analysis.frame_rate_check.row(row.mode, row.quantity).bias if rate_check else None
        bar = math.hypot(row.fitted_std, gap, rate or 0.0)  # with the rate check, its |b| as the comparison adds it
        rows.append((row.mode, row.quantity, error / abs(reference), bar / error,
                     None if checked.bias is None else checked.bias / (row.fitted - reference), gap / error,
                     single / error, half))
    return rows


def counts(rows: list[tuple]) -> str:
    def covered(ratios):
        return f"{sum(x >= 1 for x in ratios)} covered, {sum(1 <= x <= 3 for x in ratios)} covered within 3x"

    text = f"{len(rows)} quantities: {covered([r[5] for r in rows])}"
    if rows and len(rows[0]) > 7:  # with the check: the same rows' single-trace bars beside
        unchecked = sum(r[6] is None for r in rows)
        text += (f" (single-trace bars on the same rows: {covered([r[8] for r in rows])})"
                 + (f"; {unchecked} without an amplitude bias (single-trace bar kept)" if unchecked else ""))
    return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=28)
    parser.add_argument("--draws", type=int, default=4)
    parser.add_argument("--scales", type=int, default=3)
    parser.add_argument("--rate-check", action="store_true",
                        help="with --amplitude-check: also fly each run at twice its frame rate and add that bias to the bar")
    parser.add_argument("--amplitude-check", action="store_true",
                        help="analyse each run with the amplitude check (flown again at half its inputs)")
    args = parser.parse_args()
    held_out = draw_series(args.seed, args.draws, args.scales)
    print(f"seed {args.seed}; held-out: " + "; ".join(f"{n} {a}" for n, a in held_out) + "\n")
    last = ("b / error | response_gap / error | single-trace bar / error | half-amplitude error / error"
            if args.amplitude_check else "structure share")
    print(f"| series | scenario | amplitude | mode | quantity | error | bar / error | {last} |")
    print("|---|---|---|---|---|---|---|---|" + ("---|---|---|" if args.amplitude_check else ""))
    found = {}
    with tempfile.TemporaryDirectory() as out:
        for label, (name, amplitudes) in [("tuned", TUNED)] + [("held-out", s) for s in held_out]:
            rows = fly_series(name, amplitudes, Path(out), args.amplitude_check, args.rate_check)
            found.setdefault(label, []).extend(rows)
            for scenario, amplitude, mode, quantity, error, ratio, share, *gap in rows:
                print(f"| {label} | {scenario} | {amplitude:g} | {mode} | {quantity} | {100 * error:.3g} % | "
                      f"{ratio:.2f} | {'-' if share is None else format(share, '.2f')} |"
                      + "".join(" - |" if g is None else f" {g:.2f} |" for g in gap))
    print()
    for label, rows in found.items():
        print(f"{label}: {counts(rows)}")


if __name__ == "__main__":
    main()
