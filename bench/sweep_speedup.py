"""Sweep cost: where one case's time goes, against a bare loop of the same case; and the speed-up
of 2 local worker processes over 1, in one run.

1. Per case (in this process, ``--cases`` of the sweep): the case as the sweep runs it
   (:func:`sortie.runner.studies.sweep_case.run_case`: scenario, model load, trim, flight with its
   trace and run.json, the signals the results name read back, the results collected, its row
   written beside the run), with its parts timed, against
   a bare ``fdm.run()`` loop of the same case (same model, rate, duration, trimmed state).
   Target: case / bare loop <= 1.2.
2. The whole sweep (default: the 24-case Monte-Carlo ``sweeps/f18-mach-altitude-dispersion.toml``,
   1200 s a case) on 1 worker process and on 2 (wall time includes starting the workers); the two
   tables must be equal (timings aside). Target on an idle 2-core machine: speed-up >= 1.9.

Usage: python bench/sweep_speedup.py [--workers N] [--cases N] [--repeat N] [--skip-sweep] [SWEEP_FILE]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import pandas as pd
from _timing import Timers

import sortie.runner.flight.loop as loop
import sortie.runner.flight.plan as plan_module
import sortie.runner.record.run_directory as run_directory
import sortie.runner.record.trace_writer as trace_writer
import sortie.runner.studies.sweep_case as sweep_case
from sortie.runner.flight.fdm import create_fdm, resolve_aircraft
from sortie.runner.flight.trim import trim_fdm
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.sweep import run_sweep
from sortie.runner.studies.sweep_case import run_case
from sortie.runner.studies.sweep_file import TIMING_COLUMNS, load_sweep

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SWEEP = ROOT / "sweeps" / "f18-mach-altitude-dispersion.toml"


def timed_case(case: dict, out: Path) -> tuple[float, dict[str, float]]:
    """One case as the sweep runs it, and the time of its parts [s]."""
    timers = Timers()
    with contextlib.ExitStack() as stack:
        timers.wrap(stack, plan_module, "create_fdm", "model load")
        timers.wrap(stack, loop, "trim_fdm", "trim")
        timers.wrap(stack, trace_writer.TraceWriter, "flush", "trace chunks")
        timers.wrap(stack, trace_writer.TraceWriter, "close", "trace merge")
        timers.wrap(stack, run_directory.RunRecord, "write", "run.json")
        timers.wrap(stack, trace_writer, "read_trace", "trace read back")
        timers.wrap(stack, sweep_case, "_read_signals", "signals read back")
        timers.wrap(stack, sweep_case, "_collect", "collect")
        started = time.perf_counter()
        row = run_case(case, str(out))
        total = time.perf_counter() - started
    if row["error"]:
        raise SystemExit(f"case {case['name']}: {row['error']}")
    return total, dict(timers.spent)


def bare_loop_s(case: dict) -> float:
    """The same case as a bare ``fdm.run()`` loop from the same trimmed state (model load and trim not timed)."""
    scenario = parse_scenario(case["scenario_text"], case["name"])
    model = resolve_aircraft(scenario.aircraft)
    fdm = create_fdm(model, scenario.rate_hz)
    loop.apply_initial_condition(fdm, scenario, model)
    trim_fdm(fdm, scenario.trim, model.name, "bench")
    run = fdm.run
    started = time.perf_counter()
    for _ in range(round(scenario.duration_s * scenario.rate_hz)):
        run()
    return time.perf_counter() - started


def sweep_wall_time_s(sweep, workers: int) -> tuple[float, pd.DataFrame]:
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        result = run_sweep(sweep, out, workers=workers, plot=False)
        return time.perf_counter() - started, result.table.drop(columns=list(TIMING_COLUMNS))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="workers of the parallel run (default 2)")
    parser.add_argument("--cases", type=int, default=3, help="cases timed part by part (default 3)")
    parser.add_argument("--repeat", type=int, default=1, help="runs of each sweep; the fastest counts")
    parser.add_argument("--skip-sweep", action="store_true", help="only the per-case breakdown")
    parser.add_argument("sweep", nargs="?", type=Path, default=DEFAULT_SWEEP)
    args = parser.parse_args()
    sweep = load_sweep(args.sweep)
    print(f"{sweep.name}: {sweep.case_count} cases; {os.cpu_count()} CPUs; load average {os.getloadavg()[0]:.1f}")

    cases = [case.to_dict() for case in sweep.cases()[: args.cases]]
    totals, bares, parts = [], [], defaultdict(float)
    with tempfile.TemporaryDirectory() as out:
        for case in cases:
            bares.append(bare_loop_s(case))  # the two take turns: a change in load falls on both
            total, case_parts = timed_case(case, Path(out))
            totals.append(total)
            for part, spent in case_parts.items():
                parts[part] += spent / len(cases)
    case_s, bare_s = sum(totals) / len(cases), sum(bares) / len(cases)
    named = sum(parts.values())
    print(f"per case ({len(cases)} cases): {case_s:.3f} s against a bare loop of {bare_s:.3f} s: "
          f"ratio {case_s / bare_s:.2f} (target <= 1.2)")
    for part, spent in sorted(parts.items(), key=lambda item: -item[1]):
        print(f"  {part:<16} {1e3 * spent:8.1f} ms")
    print(f"  {'flight loop etc.':<16} {1e3 * (case_s - named):8.1f} ms (the rest: stepping, sampling, stop checks, "
          f"scenario parse)")
    if args.skip_sweep:
        return
    serial, table_1 = min((sweep_wall_time_s(sweep, 1) for _ in range(args.repeat)), key=lambda r: r[0])
    print(f"1 worker:  {serial:7.2f} s ({serial / sweep.case_count:.2f} s a case)")
    parallel, table_n = min((sweep_wall_time_s(sweep, args.workers) for _ in range(args.repeat)), key=lambda r: r[0])
    print(f"{args.workers} workers: {parallel:7.2f} s")
    pd.testing.assert_frame_equal(table_1, table_n)
    print(f"speed-up {serial / parallel:.2f} (target >= 1.9 on an idle machine); tables equal; "
          f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
