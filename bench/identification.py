"""Mode-identification cost: the fit of a 300-s trace logged at 50 Hz, against the time to fly it.

The F-18 elevator pulse is flown for 300 s (integration 100 Hz, log 50 Hz: 15 001 samples of
the default signals) and identified (model-adequacy checks included); both wall times, their
ratio and the machine's load average are printed. Target: the fit in at most 0.3 s.
Usage: python bench/identification.py [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from sortie.analysis.identification import identify_modes
from sortie.analysis.mode_names import ModeName
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.trace import TIME_COLUMN

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "f18-elevator-pulse.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="fits timed; the fastest counts")
    args = parser.parse_args()
    text = SCENARIO.read_text().replace("duration_s = 200.0", "duration_s = 300.0", 1).replace("rate_hz = 120.0", "rate_hz = 100.0")
    scenario = parse_scenario(text.replace("[log]\nrate_hz = 40.0", "[log]\nrate_hz = 50.0"), str(SCENARIO))
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        trace = run_scenario(scenario, Path(out)).trace
        fly_s = time.perf_counter() - started
    fits = []
    for _ in range(args.repeat):
        started = time.perf_counter()
        (estimate,) = identify_modes(trace)
        fits.append(time.perf_counter() - started)
    fit_s = min(fits)
    sp, ph = estimate.mode(ModeName.SHORT_PERIOD), estimate.mode(ModeName.PHUGOID)
    print(f"trace: {len(trace)} samples x {len(trace.columns) - 1} signals over {trace[TIME_COLUMN].iloc[-1]:.0f} s")
    print(f"fly (runner, no plot): {fly_s:.3f} s")
    print(f"identify (longitudinal): {fit_s:.3f} s  (target <= 0.3 s); fit / fly = {fit_s / fly_s:.2f}")
    print(f"load average (1, 5, 15 min): {', '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    print(f"short period {sp.omega_n_rad_s:.4f} rad/s, zeta {sp.zeta:.4f}; phugoid {ph.omega_n_rad_s:.4f} rad/s, zeta {ph.zeta:.4f}")


if __name__ == "__main__":
    main()
