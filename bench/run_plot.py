"""The run plot's cost against an earlier version of it: ``plot_run`` on the same trace, taking turns.

Flies the F-18 elevator pulse (200 s, the README's first scenario) once without a plot, then
draws and saves its ``plot.png`` with this tree's :mod:`sortie.runner.viz.plots` and with the
module as it was at ``--against`` (a git revision, loaded from ``git show`` beside this tree's
other modules), in turns; prints the fastest wall and CPU times of each and their ratios (on a
shared machine the CPU time is the steadier). A 2 000-s pulse
(a long run, read chunk by chunk) is drawn the same way with ``--long``.

Usage: python bench/run_plot.py [--against main] [--repeat 5] [--long]
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from sortie.runner.record.run_record import read_run_record
from sortie.runner.record.trace_writer import TRACE_FILE
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import parse_scenario

ROOT = Path(__file__).resolve().parent.parent
PULSE = ROOT / "scenarios" / "f18-elevator-pulse.toml"
MODULE = "runner/viz/plots.py"


def load_revision(revision: str, out: Path):
    """The plot module as it was at ``revision``, imported under another name."""
    source = subprocess.run(["git", "-C", str(ROOT), "show", f"{revision}:{MODULE}"], check=True,
                            capture_output=True, text=True).stdout
    path = out / "plots_at_revision.py"
    path.write_text(source, encoding="utf-8")
    spec = importlib.util.spec_from_file_location("plots_at_revision", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def fly(duration_s: float, out: Path) -> Path:
    """The pulse flown for ``duration_s`` without a plot; its run directory."""
    text = PULSE.read_text(encoding="utf-8").replace("duration_s = 200.0", f"duration_s = {duration_s}")
    return run_scenario(parse_scenario(text), out / f"runs-{duration_s:g}").run_dir


def timed(draw, run_dir: Path, png: Path, times: list[tuple[float, float]]) -> None:
    """One ``draw`` of the run's plot; appends its (wall, CPU) time [s]."""
    record = read_run_record(run_dir)
    wall, cpu = time.perf_counter(), time.process_time()
    draw(run_dir / TRACE_FILE, "bench", png, [(e.name, e.time_s) for e in record.events])
    times.append((time.perf_counter() - wall, time.process_time() - cpu))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", default="main", help="git revision of the plot to compare with (default main)")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--long", action="store_true", help="also a 2 000-s run (read chunk by chunk)")
    args = parser.parse_args()
    from sortie.runner.viz import plots

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        old = load_revision(args.against, out)
        cases = [(200.0, fly(200.0, out))] + ([(2000.0, fly(2000.0, out))] if args.long else [])
        for duration_s, run_dir in cases:
            new: list[tuple[float, float]] = []
            before: list[tuple[float, float]] = []
            for _ in range(args.repeat):
                timed(plots.plot_trace_file, run_dir, out / "new.png", new)
                timed(old.plot_trace_file, run_dir, out / "old.png", before)
            (new_wall, new_cpu), (old_wall, old_cpu) = (np.min(new, axis=0), np.min(before, axis=0))
            print(f"{duration_s:g}-s pulse, fastest of {args.repeat}: wall {new_wall:.3f} s against {old_wall:.3f} s "
                  f"at {args.against} (ratio {new_wall / old_wall:.2f}), CPU {new_cpu:.3f} s against {old_cpu:.3f} s "
                  f"(ratio {new_cpu / old_cpu:.2f}); load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    sys.exit(main())
