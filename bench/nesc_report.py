"""NESC check cases: sortie against the NESC simulations, one figure per case and the agreement table.

Flies every shipped ``scenarios/nesc-*.toml``, compares it with its multi-source reference as
``sortie check`` does (the manifest's tolerances widen the band), draws each key signal of
every history about the simulations' mean (``docs/nesc/<scenario>.png``) and prints the table of
docs/validation/nesc.md (docs/validation/nesc-f16.md for the F-16 cases): per case the largest
difference to the nearest simulation and to the simulations' mean, for altitude, position,
attitude and body rates, and whether sortie lies within their spread.

Usage: python bench/nesc_report.py [--out DIR] [SCENARIO...]   (from the project folder; default every case)
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path

from sortie.analysis.multi_source import signal_band
from sortie.analysis.multi_source_plots import plot_case_bands
from sortie.runner.record.manifest import load_manifest
from sortie.runner.record.sources import read_sources_reference
from sortie.runner.run import run_scenario
from sortie.runner.scenario.parse import load_scenario
from sortie.runner.scenario.planet import WGS84_SEMIMAJOR_FT
from sortie.runner.studies.check import compare_sources

ROOT = Path(__file__).resolve().parent.parent
FT_PER_DEG = math.pi / 180.0 * WGS84_SEMIMAJOR_FT  # along the ground near the equator [ft/deg]
PANELS = (  # signal, label, factor into the unit shown
    ("position/geod-alt-ft", "altitude [ft]", 1.0),
    ("position/lat-geod-deg", "north (latitude) [ft]", FT_PER_DEG),
    ("position/long-gc-deg", "east (longitude) [ft]", FT_PER_DEG),
    ("velocities/v-north-fps", "v north [ft/s]", 1.0),
    ("velocities/v-east-fps", "v east [ft/s]", 1.0),
    ("velocities/v-down-fps", "v down [ft/s]", 1.0),
    ("attitude/phi-deg", "roll angle [deg]", 1.0),
    ("attitude/theta-deg", "pitch angle [deg]", 1.0),
    ("attitude/psi-deg", "heading [deg]", 1.0),
    ("velocities/pi-rad_sec", "p inertial [deg/s]", 180.0 / math.pi),
    ("velocities/qi-rad_sec", "q inertial [deg/s]", 180.0 / math.pi),
    ("velocities/ri-rad_sec", "r inertial [deg/s]", 180.0 / math.pi),
)
GROUPS = (  # table column, signals, unit
    ("altitude", ("position/geod-alt-ft",), "ft"),
    ("position", ("position/lat-geod-deg", "position/long-gc-deg"), "ft"),
    ("attitude", ("attitude/phi-deg", "attitude/theta-deg", "attitude/psi-deg"), "deg"),
    ("body rates", ("velocities/pi-rad_sec", "velocities/qi-rad_sec", "velocities/ri-rad_sec"), "deg/s"),
)
FACTOR = {signal: factor for signal, _, factor in PANELS}


def report_case(path: Path, out_dir: Path, manifest) -> list[str]:
    scenario = load_scenario(path)
    reference = read_sources_reference(ROOT / "references", scenario.name)
    with tempfile.TemporaryDirectory() as runs:
        trace = run_scenario(scenario, runs).trace
    report = compare_sources(scenario.name, trace, reference.traces, manifest)
    tolerances, wrap = manifest.tolerances_for(scenario.name), set(manifest.wrap_angles_for(scenario.name))
    bands = []
    for signal, _, factor in PANELS:
        band = signal_band(trace, reference.traces, signal, tolerances.for_signal(signal), signal in wrap)
        bands.append(type(band)(band.signal, band.time_s, band.obtained * factor,
                                {k: v * factor for k, v in band.differences.items()}, band.allowed * factor))
    figure = plot_case_bands(bands, out_dir / f"{scenario.name}.png", f"{scenario.name}: sortie (JSBSim) and "
                             f"{len(reference.traces)} NESC simulations", labels=[label for _, label, _ in PANELS])
    cells = [scenario.name.split("-")[1].lstrip("0").replace("p", "."), f"`{scenario.name}`"]
    for _, signals, _ in GROUPS:
        rows = [report.row(s) for s in signals if any(r.signal == s for r in report.rows)]
        nearest = max(row.nearest_max_abs * FACTOR[row.signal] for row in rows)
        mean = max(row.mean_max_abs * FACTOR[row.signal] for row in rows)
        cells.append(f"{nearest:.2g} / {mean:.2g}")
    outside = [row for row in report.rows if not row.within]
    cells.append("yes" if not outside else "no: " + ", ".join(
        f"{row.signal.split('/')[-1]} by {row.outside_max:.1g}" for row in outside))
    print(f"{scenario.name}: {figure}")
    return cells


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "nesc", help="where the figures go")
    parser.add_argument("names", nargs="*", metavar="SCENARIO", help="cases to report (default: every nesc-* scenario)")
    args = parser.parse_args()
    manifest = load_manifest(ROOT / "references" / "manifest.toml")
    lines = ["| case | scenario | " + " | ".join(f"{name} [{unit}]" for name, _, unit in GROUPS)
             + " | within the spread |", "|---" * (len(GROUPS) + 3) + "|"]
    for path in sorted((ROOT / "scenarios").glob("nesc-*.toml")):
        if args.names and path.stem not in args.names:
            continue
        lines.append("| " + " | ".join(report_case(path, args.out, manifest)) + " |")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
