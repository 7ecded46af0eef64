"""Runner overhead: sortie's runner on the 200-s elevator pulse against a bare ``fdm.run()`` loop.

Both fly the same model at the same rate for the same simulated time in this one process; the
ratio (runner wall time / bare loop wall time) is printed. Target: <= 1.25.
Usage: python bench/runner_overhead.py [--repeat N]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from runner.fdm import create_fdm
from runner.run import run_scenario
from runner.scenario import load_scenario
from runner.trim import TRIM_MODE_NAMES, start_engines, trim_fdm

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "f18-elevator-pulse.toml"


def bare_loop_s(scenario) -> float:
    fdm = create_fdm(scenario.aircraft, scenario.rate_hz)
    fdm["ic/h-sl-ft"], fdm["ic/mach"] = scenario.initial.altitude_ft, scenario.initial.mach
    start_engines(fdm)
    fdm.run_ic()
    trim_fdm(fdm, TRIM_MODE_NAMES[scenario.trim], scenario.aircraft, "bench")
    steps = round(scenario.duration_s * scenario.rate_hz)
    started = time.perf_counter()
    for _ in range(steps):
        fdm.run()
    return time.perf_counter() - started


def runner_s(scenario, out: Path) -> float:
    return run_scenario(scenario, out).record.wall_time_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    scenario = load_scenario(SCENARIO)
    with tempfile.TemporaryDirectory() as out:
        bare = min(bare_loop_s(scenario) for _ in range(args.repeat))
        runner = min(runner_s(scenario, Path(out)) for _ in range(args.repeat))
    steps = round(scenario.duration_s * scenario.rate_hz)
    print(f"bare fdm.run() loop: {bare:.3f} s ({1e6 * bare / steps:.2f} us/step)")
    print(f"sortie runner:       {runner:.3f} s ({1e6 * runner / steps:.2f} us/step, trim, trace, run.json)")
    print(f"ratio runner/bare:   {runner / bare:.2f} (target <= 1.25)")


if __name__ == "__main__":
    main()
