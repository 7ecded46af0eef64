"""Sweep client memory: peak RSS of the sweep's own process (not its workers) for a large sweep of
short cases against a small one, in one run. Rows are returned by the workers and streamed into
results.parquet, cases handed out a window at a time: the client's memory should not grow with
the number of cases. Target: peak RSS at 10 000 cases <= 1.5 x that at 100.

Each size runs in a fresh process (the peak of one process is not reset); the case is the NESC
dropped sphere flown for 0.01 s (no trim: the per-case cost is the model load and the files).

Usage: python bench/sweep_memory.py [--small N] [--large N] [--workers N] [--out DIR|URL]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPHERE = ROOT / "scenarios" / "nesc-01-dropped-sphere.toml"


def sweep_text(cases: int) -> str:
    return f"""
[sweep]
name = "memory-{cases}"
scenario = "{SPHERE.as_posix()}"
mode = "random"
seed = 1
cases = {cases}

[parameters]
"initial.altitude_ft" = {{ uniform = [29000.0, 31000.0] }}
"scenario.duration_s" = 0.01

[collect]
results = ["end_time_s", "initial:position/h-sl-ft", "final:position/h-sl-ft"]
"""


def child(cases: int, workers: int, out: str) -> None:
    """Fly the sweep here and print this process's peak RSS [MB] and the wall time [s]."""
    from sortie.runner.studies.sweep import run_sweep
    from sortie.runner.studies.sweep_file import parse_sweep

    started = time.perf_counter()
    result = run_sweep(parse_sweep(sweep_text(cases)), out, workers=workers, plot=False)
    elapsed = time.perf_counter() - started
    assert len(result.table) == cases and (result.table["status"] == "completed").all()
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux
    print(f"{peak_mb:.1f} {elapsed:.1f}")


def measure(cases: int, workers: int, out: str) -> tuple[float, float]:
    done = subprocess.run([sys.executable, __file__, "--child", str(cases), "--workers", str(workers), "--out", out],
                          check=True, capture_output=True, text=True)
    peak_mb, elapsed_s = map(float, done.stdout.split()[-2:])
    return peak_mb, elapsed_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--small", type=int, default=100)
    parser.add_argument("--large", type=int, default=10_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default=None, help="where the sweeps go (default: a temporary folder)")
    parser.add_argument("--child", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        out = args.out or scratch
        if args.child is not None:
            child(args.child, args.workers, out)
            return
        print(f"{os.cpu_count()} CPUs; load average {os.getloadavg()[0]:.1f}; {args.workers} workers; out {out}")
        small_mb, small_s = measure(args.small, args.workers, out)
        print(f"{args.small:>6} cases: client peak RSS {small_mb:7.1f} MB ({small_s:.1f} s)")
        large_mb, large_s = measure(args.large, args.workers, out)
        print(f"{args.large:>6} cases: client peak RSS {large_mb:7.1f} MB ({large_s:.1f} s, "
              f"{1e3 * large_s / args.large:.1f} ms a case)")
        print(f"ratio {large_mb / small_mb:.2f} (target <= 1.5); load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
