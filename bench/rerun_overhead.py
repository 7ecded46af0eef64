"""Rerun overhead: the F-18 elevator pulse without Rerun, streaming to a server sink, into a file.

All in one process: the 200-s run (120 Hz, log 40 Hz, default signals: 8001 rows x 23 signals)
flown without a sink, with a :class:`sortie.runner.viz.rerun_sink.RerunSink` serving on 127.0.0.1 (nothing
connected), and with one writing an ``.rrd``. Each is flown ``--repeat`` times (the fastest
counts); the ratios to the run without Rerun are printed. Target: <= 1.3.
Usage: python bench/rerun_overhead.py [--repeat N]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import load_scenario
from sortie.runner.viz.rerun_sink import RerunSink, free_port

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "f18-elevator-pulse.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs timed per case; the fastest counts")
    args = parser.parse_args()
    scenario = load_scenario(SCENARIO)
    cases = {
        "without Rerun": lambda out: None,
        "server sink (127.0.0.1)": lambda out: RerunSink(scenario.name, live=True, spawn=False, port=free_port(),
                                                         log=lambda text: None),
        "file sink (.rrd)": lambda out: RerunSink(scenario.name, rrd_path=Path(out) / "run.rrd"),
    }
    best = {name: float("inf") for name in cases}
    with tempfile.TemporaryDirectory() as out:
        run_scenario(scenario, out)  # warm-up: model load, imports
        for _ in range(args.repeat):
            for name, make_sink in cases.items():  # interleaved: drifts in machine speed hit all cases
                sink = make_sink(out)
                started = time.perf_counter()
                run_scenario(scenario, out, sink=sink)
                best[name] = min(best[name], time.perf_counter() - started)
    base = best["without Rerun"]
    print(f"{scenario.name}: {scenario.duration_s:g} s simulated, fastest of {args.repeat}")
    for name, seconds in best.items():
        print(f"  {name:26s} {seconds:7.3f} s   ratio {seconds / base:5.2f}")


if __name__ == "__main__":
    main()
