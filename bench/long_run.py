"""Long runs scale flat: the F-18 elevator pulse flown for 200 s and for 20 000 s, in one run.

Each is ``sortie run`` in a fresh process (plot included unless ``--no-plot``), so the peak memory
is the process's own (``ru_maxrss`` from ``wait4``). Printed: the runner's wall time per
integration step (``wall_time_s`` of run.json: trim, flight, trace), the whole process's wall time,
the peak RSS, and the long/short ratios. Targets: per-step cost ratio <= 1.1, peak RSS ratio <= 1.5.

Usage: python bench/long_run.py [--long-s 20000] [--repeat N] [--no-plot]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from sortie.runner.record.run_record import read_run_record

ROOT = Path(__file__).resolve().parent.parent
PULSE = ROOT / "scenarios" / "f18-elevator-pulse.toml"
RATE_HZ = 120.0


def fly(duration_s: float, out: Path, plot: bool) -> dict:
    """One ``sortie run`` of the pulse lasting ``duration_s``: its timings and peak memory."""
    scenario = out / f"pulse-{duration_s:g}.toml"
    scenario.write_text(PULSE.read_text(encoding="utf-8").replace("duration_s = 200.0", f"duration_s = {duration_s}"),
                        encoding="utf-8")
    runs = out / f"runs-{duration_s:g}"
    command = [sys.executable, "-m", "sortie", "run", str(scenario), "--out", str(runs), "--quiet",
               "--plot" if plot else "--no-plot"]
    started = time.perf_counter()
    process = subprocess.Popen(command, env={**os.environ, "SORTIE_MAX_STEPS": "1e9"})
    _, status, usage = os.wait4(process.pid, 0)
    wall_s = time.perf_counter() - started
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(command)} failed")
    record = read_run_record(runs / "f18-elevator-pulse")
    steps = round(duration_s * RATE_HZ)
    return {"steps": steps, "runner_us": 1e6 * record.wall_time_s / steps, "process_s": wall_s,
            "rss_mb": usage.ru_maxrss / 1024.0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--short-s", type=float, default=200.0)
    parser.add_argument("--long-s", type=float, default=20000.0)
    parser.add_argument("--repeat", type=int, default=1, help="runs of each; the fastest counts")
    parser.add_argument("--plot", action=argparse.BooleanOptionalAction, default=True)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder)
        results = {}
        for duration_s in (args.short_s, args.long_s):
            runs = [fly(duration_s, out, args.plot) for _ in range(args.repeat)]
            results[duration_s] = {"steps": runs[0]["steps"], "runner_us": min(r["runner_us"] for r in runs),
                                   "process_s": min(r["process_s"] for r in runs), "rss_mb": max(r["rss_mb"] for r in runs)}
    short, long = results[args.short_s], results[args.long_s]
    for duration_s, r in results.items():
        print(f"{duration_s:>8g} s ({r['steps']} steps): runner {r['runner_us']:.2f} us/step, process {r['process_s']:.2f} s, "
              f"peak RSS {r['rss_mb']:.0f} MB")
    print(f"per-step cost ratio {long['runner_us'] / short['runner_us']:.2f} (target <= 1.1); "
          f"peak RSS ratio {long['rss_mb'] / short['rss_mb']:.2f} (target <= 1.5)"
          f"{'' if args.plot else '; without the plot'}; load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
