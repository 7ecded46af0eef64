"""Runner overhead: sortie's runner against a bare ``fdm.run()`` loop, in one process.

For each scenario both fly the same model at the same rate for the same simulated time from the
same trimmed state; the ratio (runner wall time / bare loop wall time) is printed. The runner's
time includes its trim, trace (default signals) and run.json writes; the plot is not included.
Target for the 200-s F-18 elevator pulse: <= 1.25.

Usage: python bench/runner_overhead.py [--repeat N] [SCENARIO ...]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from sortie.runner.flight.fdm import create_fdm, resolve_aircraft
from sortie.runner.flight.loop import apply_initial_condition
from sortie.runner.flight.trim import trim_fdm
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import load_scenario

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENARIOS = (ROOT / "scenarios" / "f18-elevator-pulse.toml",
                     ROOT / "scenarios" / "c172p-elevator-pulse.toml")


def bare_loop_s(scenario) -> float:
    model = resolve_aircraft(scenario.aircraft)
    fdm = create_fdm(model, scenario.rate_hz)
    apply_initial_condition(fdm, scenario, model)
    trim_fdm(fdm, scenario.trim, model.name, "bench")
    run = fdm.run
    started = time.perf_counter()
    for _ in range(round(scenario.duration_s * scenario.rate_hz)):
        run()
    return time.perf_counter() - started


def runner_s(scenario, out: Path) -> float:
    return run_scenario(scenario, out, plot=False).record.wall_time_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs of each; the fastest counts")
    parser.add_argument("scenarios", nargs="*", type=Path, default=DEFAULT_SCENARIOS)
    args = parser.parse_args()
    for path in args.scenarios:
        scenario = load_scenario(path)
        steps = round(scenario.duration_s * scenario.rate_hz)
        with tempfile.TemporaryDirectory() as out:
            bare = min(bare_loop_s(scenario) for _ in range(args.repeat))
            runner = min(runner_s(scenario, Path(out)) for _ in range(args.repeat))
        print(f"{scenario.name}: bare loop {1e6 * bare / steps:.2f} us/step, runner {1e6 * runner / steps:.2f} "
              f"us/step, ratio {runner / bare:.2f}")


if __name__ == "__main__":
    main()
