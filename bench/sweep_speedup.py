"""Sweep speed-up: the same sweep on 1 local worker process and on 2, in one run.

Each configuration flies every case of the sweep (default: the 24-case Monte-Carlo
``sweeps/f18-mach-altitude-dispersion.toml``, about 1 s of wall time a case) into its own
temporary folder; the wall time includes starting the worker processes, which are reused
across cases. The two tables must be equal (timings aside). Target on a 2-core machine:
speed-up >= 1.8.

Usage: python bench/sweep_speedup.py [--workers N] [--repeat N] [SWEEP_FILE]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import pandas as pd

from sortie.runner.studies.sweep import TIMING_COLUMNS, load_sweep, run_sweep

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SWEEP = ROOT / "sweeps" / "f18-mach-altitude-dispersion.toml"


def sweep_wall_time_s(sweep, workers: int) -> tuple[float, pd.DataFrame]:
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        result = run_sweep(sweep, out, workers=workers, plot=False)
        return time.perf_counter() - started, result.table.drop(columns=list(TIMING_COLUMNS))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="workers of the parallel run (default 2)")
    parser.add_argument("--repeat", type=int, default=1, help="runs of each; the fastest counts")
    parser.add_argument("sweep", nargs="?", type=Path, default=DEFAULT_SWEEP)
    args = parser.parse_args()
    sweep = load_sweep(args.sweep)
    print(f"{sweep.name}: {sweep.case_count} cases; {os.cpu_count()} CPUs")
    serial, table_1 = min((sweep_wall_time_s(sweep, 1) for _ in range(args.repeat)), key=lambda r: r[0])
    print(f"1 worker:  {serial:7.2f} s ({serial / sweep.case_count:.2f} s a case)")
    parallel, table_n = min((sweep_wall_time_s(sweep, args.workers) for _ in range(args.repeat)), key=lambda r: r[0])
    print(f"{args.workers} workers: {parallel:7.2f} s")
    pd.testing.assert_frame_equal(table_1, table_n)
    print(f"speed-up {serial / parallel:.2f} (target >= 1.8); tables equal")


if __name__ == "__main__":
    main()
