"""Survey: `sortie modes` on JSBSim's stock aircraft, fitted against the linearization.

Each aircraft is trimmed at one condition (below) and flown twice (fourth-order integrators at
480 Hz, logged at 120 Hz, so that the simulation's own discretisation stays below the fit's
bounds: docs/identification.md): a 1-s elevator pulse (0.02 of
the pilot command) for 300 s and a 2-s rudder pulse (0.05) for 120 s; each run is identified as
the pilot flies it and compared with JSBSim's linearization of the same scenario. Prints one
Markdown row per aircraft and axis: the fitted and linearized modes, the surfaces a control
system moves (found from the trace), flags, or why the aircraft was not identified, then every
unflagged quantity more than three standard errors from the linearization. Not timed.
Usage: python bench/stock_identification.py [AIRCRAFT ...]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from sortie.errors import SortieError
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.mode_analysis import analyse_run

JET, FIGHTER = (20000, "mach = 0.6"), (10000, "mach = 0.6")
CONDITIONS = {
    "737": (30000, "vt_fps = 750.0"), "787-8": JET, "A320": JET, "B747": JET, "MD11": JET, "global5000": JET,
    "Concorde": (20000, "mach = 0.8"), "f16": FIGHTER, "f15": FIGHTER, "f22": (20000, "mach = 0.8"), "T38": FIGHTER,
    "A4": FIGHTER, "F4N": FIGHTER, "F80C": (10000, "mach = 0.4"), "c172p": (5000, "airspeed_kts = 100.0"),
    "c172r": (5000, "airspeed_kts = 100.0"), "c172x": (5000, "airspeed_kts = 100.0"), "c182": (5000, "airspeed_kts = 90.0"),
    "c310": (5000, "airspeed_kts = 130.0"), "pa28": (3000, "airspeed_kts = 90.0"), "J3Cub": (2000, "airspeed_kts = 70.0"),
    "Camel": (2000, "airspeed_kts = 80.0"), "p51d": (5000, "airspeed_kts = 180.0"), "pc7": (5000, "airspeed_kts = 150.0"),
    "t6texan2": (5000, "airspeed_kts = 200.0"), "T37": (5000, "airspeed_kts = 200.0"), "DHC6": (5000, "airspeed_kts = 120.0"),
    "L410": (5000, "airspeed_kts = 130.0"), "C130": (5000, "airspeed_kts = 200.0"), "B17": (5000, "airspeed_kts = 150.0"),
    "OV10": (5000, "airspeed_kts = 150.0"),
}
PULSES = (("elevator", 0.02, 1.0, 300.0), ("rudder", 0.05, 2.0, 120.0))
SCENARIO = """[scenario]
name = "{name}"
description = "stock-aircraft survey"
aircraft = "{aircraft}"
duration_s = {duration}
rate_hz = 480.0
integrators = {{ rotational = "adams-bashforth-4", translational = "adams-bashforth-4", rotational_position = "adams-bashforth-4", translational_position = "adams-bashforth-4" }}

[initial]
altitude_ft = {altitude}.0
{speed}

[[inputs]]
channel = "{channel}"
shape = "pulse"
start_s = 1.0
duration_s = {width}
amplitude_norm = {amplitude}

[log]
rate_hz = 120.0
"""
COLUMNS = ("short period", "phugoid", "dutch roll", "roll", "spiral")


def survey(aircraft: str, out: Path) -> tuple[dict[str, str], list[str], list[str], list[str], int]:
    """The aircraft's cells (mode -> "fitted / linearized"), the feedback found, why a pulse failed,
    the unflagged quantities beyond three standard errors, and how many unflagged quantities were compared."""
    altitude, speed = CONDITIONS[aircraft]
    cells, loops, failures, beyond, compared = {}, [], [], [], 0
    for channel, amplitude, width, duration in PULSES:
        name = f"{aircraft}-{channel}-pulse"
        text = SCENARIO.format(name=name, aircraft=aircraft, duration=duration, altitude=altitude, speed=speed,
                               channel=channel, width=width, amplitude=amplitude)
        try:
            run = run_scenario(parse_scenario(text, name), out)
            if run.record.status != "completed":
                failures.append(f"{channel} pulse not flown: {run.record.stop_reason}")
                continue
            result = analyse_run(run.run_dir).to_dict()
        except SortieError as exc:
            failures.append(f"{channel} pulse: {str(exc).splitlines()[0]}")
            continue
        loops += [f"{f['channel']} ← {f['follows']}" for e in result["estimates"] for f in e["feedback"]]
        rows = {}
        for row in result["comparison"]["rows"]:
            rows.setdefault(row["mode"], []).append(row)
            compared += not row["flags"] and row["difference_in_std"] is not None
            if not row["flags"] and (row["difference_in_std"] or 0.0) > 3.0:
                beyond.append(f"{name} {row['mode']} {row['quantity']}: {row['fitted']:.5g} ± {row['fitted_std']:.2g} "
                              f"against {row['linearized']:.5g} ({row['difference_in_std']:.1f} standard errors)")
        for mode, found in rows.items():
            fitted = ", ".join(f"{r['fitted']:.4g}" for r in found)
            linear = ", ".join(f"{r['linearized']:.4g}" if r["linearized"] is not None else "–" for r in found)
            cells[mode] = f"{fitted} / {linear}" + (" ⚑" if any(r["flags"] for r in found) else "")
    return cells, sorted(set(loops)), failures, beyond, compared


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("aircraft", nargs="*", help=f"stock aircraft (default all: {', '.join(CONDITIONS)})")
    args = parser.parse_args()
    print("| aircraft | condition | control system (surface ← output) | short period ωn, ζ | phugoid ωn, ζ | "
          "Dutch roll ωn, ζ | roll τ [s] | spiral τ [s] |")
    print("|---|---|---|---|---|---|---|---|")
    notes, beyond, compared = [], [], 0
    with tempfile.TemporaryDirectory() as out:
        for aircraft in args.aircraft or CONDITIONS:
            cells, loops, failures, outside, count = survey(aircraft, Path(out))
            notes += [f"- {aircraft}: {f}" for f in failures]
            beyond += outside
            compared += count
            if not cells:
                continue
            altitude, speed = CONDITIONS[aircraft]
            row = [aircraft, f"{altitude} ft, {speed.replace(' = ', ' ')}", ", ".join(loops) or "none"]
            print("| " + " | ".join(row + [cells.get(mode, "–") for mode in COLUMNS]) + " |", flush=True)
    print("\nfitted / linearized; ⚑ flagged (no error bars: see modes.json for the reasons)")
    print("\n".join(notes))
    print(f"\nunflagged quantities more than three standard errors from the linearization: {len(beyond)} of {compared}")
    print("\n".join(f"- {b}" for b in beyond))


if __name__ == "__main__":
    main()
