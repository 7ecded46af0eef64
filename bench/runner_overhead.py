"""Runner overhead: sortie's runner against a bare ``fdm.run()`` loop, in one process.

For each scenario both fly the same model at the same rate for the same simulated time from the
same trimmed state; the ratio (runner wall time / bare loop wall time) is printed, the two taking
turns ``--repeat`` times (the fastest of each counts). The runner's time is run.json's
``wall_time_s``: trim, flight, the trace of the default signals and run.json (not the plot). Its
fixed costs (trim, trace chunks and merge, run.json writes) are timed apart, and so is reading the
logged signals from Python (the largest per-sample cost). Target for the 200-s F-18 elevator
pulse: <= 1.25. The same ratio in CPU time (``time.process_time``; the runner's includes loading
the model) is printed too: on a machine shared with other work it moves far less than wall time.

Usage: python bench/runner_overhead.py [--repeat N] [SCENARIO ...]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
import time
from pathlib import Path

from _timing import Timers

import sortie.runner.flight.loop as loop
import sortie.runner.record.run_directory as run_directory
import sortie.runner.record.trace_writer as trace_writer
from sortie.runner.flight.fdm import create_fdm, resolve_aircraft
from sortie.runner.flight.loop import apply_initial_condition
from sortie.runner.flight.plan import catalogue_of, logged_signals
from sortie.runner.flight.trim import trim_fdm
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import load_scenario

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENARIOS = (ROOT / "scenarios" / "f18-elevator-pulse.toml",
                     ROOT / "scenarios" / "c172p-elevator-pulse.toml")


def trimmed_fdm(scenario):
    model = resolve_aircraft(scenario.aircraft)
    fdm = create_fdm(model, scenario.rate_hz)
    apply_initial_condition(fdm, scenario, model)
    trim_fdm(fdm, scenario.trim, model.name, "bench")
    return fdm


def bare_loop_s(scenario) -> tuple[float, float]:
    """Wall and CPU time [s] of the bare loop."""
    run = trimmed_fdm(scenario).run
    started, cpu = time.perf_counter(), time.process_time()
    for _ in range(round(scenario.duration_s * scenario.rate_hz)):
        run()
    return time.perf_counter() - started, time.process_time() - cpu


def sample_read_s(scenario, samples: int = 20000) -> float:
    """Wall time of reading the logged signals once from Python [s] (what the runner does per sample)."""
    fdm = trimmed_fdm(scenario)
    manager = fdm.get_property_manager()
    reads = [manager.get_node(name).get_double_value for name in logged_signals(scenario, catalogue_of(fdm))]
    started = time.perf_counter()
    for _ in range(samples):
        row = [0.0]
        row += [read() for read in reads]
    return (time.perf_counter() - started) / samples


def runner_s(scenario, out: Path) -> tuple[float, dict[str, float], float]:
    """Wall time (run.json's), the fixed costs by part, and CPU time [s] of the runner."""
    timers = Timers()
    with contextlib.ExitStack() as stack:
        timers.wrap(stack, loop, "trim_fdm", "trim")
        timers.wrap(stack, trace_writer.TraceWriter, "flush", "trace chunks")
        timers.wrap(stack, trace_writer.TraceWriter, "close", "trace merge")
        timers.wrap(stack, run_directory.RunRecord, "write", "run.json")
        cpu = time.process_time()
        wall_s = run_scenario(scenario, out).record.wall_time_s
        cpu = time.process_time() - cpu
    return wall_s, dict(timers.spent), cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs of each; the fastest counts")
    parser.add_argument("scenarios", nargs="*", type=Path, default=DEFAULT_SCENARIOS)
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    for path in args.scenarios:
        scenario = load_scenario(path)
        steps = round(scenario.duration_s * scenario.rate_hz)
        samples = round(scenario.duration_s * scenario.log.rate_hz) + 1
        bares, runners = [], []
        with tempfile.TemporaryDirectory() as out:
            for _ in range(args.repeat):  # taking turns: a change in load falls on both
                bares.append(bare_loop_s(scenario))
                runners.append(runner_s(scenario, Path(out)))
        bare, bare_cpu = min(b[0] for b in bares), min(b[1] for b in bares)
        runner, parts, _ = min(runners, key=lambda r: r[0])
        runner_cpu = min(r[2] for r in runners)
        fixed = sum(parts.values())
        read_s = sample_read_s(scenario)
        print(f"{scenario.name}: bare loop {1e6 * bare / steps:.2f} us/step, runner {1e6 * runner / steps:.2f} us/step, "
              f"ratio {runner / bare:.2f} (target <= 1.25); in CPU time {runner_cpu / bare_cpu:.2f}")
        print(f"  fixed costs {1e3 * fixed:.1f} ms (" + ", ".join(f"{k} {1e3 * v:.1f}" for k, v in parts.items())
              + f") = {fixed / bare:.2f} of the ratio; reading the {len(logged_signals(scenario, catalogue_of(trimmed_fdm(scenario))))} "
              f"signals {1e6 * read_s:.2f} us a sample x {samples} samples = {read_s * samples / bare:.2f} of it")


if __name__ == "__main__":
    main()
