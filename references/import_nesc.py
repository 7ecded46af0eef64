"""Re-make the NESC multi-source references from a mirror of github.com/nasa/simupy-flight.

    python references/import_nesc.py /path/to/simupy-flight.git [COMMIT [SCENARIO...]]

For each shipped scenario ``scenarios/nesc-NN-*.toml`` the CSV histories of check case NN (every
participating simulation, ``NESC_data/Atmospheric_checkcases/Atmos_NN_*/Atmos_NN_sim_MM.csv``)
are read at COMMIT (default HEAD) through ``references/nesc-mapping.toml`` and stored as the
scenario's multi-source reference, with a PROVENANCE.md beside them (only the SCENARIOs named, when
given). Case numbers such as 13p1 are sub-cases (13.1). Run from the project folder.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

from sortie.runner.record.csv_import import load_column_mapping
from sortie.runner.record.sources import import_sources

REPOSITORY = "github.com/nasa/simupy-flight"


def git(mirror: str, *args: str) -> str:
    return subprocess.run(["git", "-C", mirror, *args], check=True, capture_output=True, text=True).stdout


def main(mirror: str, commit: str = "HEAD", *names: str) -> None:
    commit = git(mirror, "rev-parse", commit).strip()
    mapping = load_column_mapping("references/nesc-mapping.toml")
    files = git(mirror, "ls-tree", "-r", "--name-only", commit, "NESC_data/Atmospheric_checkcases").split()
    for scenario in sorted(Path("scenarios").glob("nesc-*.toml")):
        name = scenario.stem
        if names and name not in names:
            continue
        number = name.split("-")[1]
        paths = sorted(f for f in files if Path(f).name.startswith(f"Atmos_{number}_sim_") and f.endswith(".csv"))
        with tempfile.TemporaryDirectory() as folder:
            csv_files, origins = {}, {}
            for path in paths:
                source = f"sim-{Path(path).stem.rsplit('_', 1)[1]}"
                local = Path(folder) / Path(path).name
                local.write_text(git(mirror, "show", f"{commit}:{path}"), encoding="utf-8")
                csv_files[source], origins[source] = local, f"{REPOSITORY}@{commit}:{path}"
            meta = import_sources(name, csv_files, mapping, "references", origins,
                                  f"NESC check case {number.lstrip('0').replace('p', '.')} (NASA/TM-2015-218675): the histories of the "
                                  f"{len(paths)} participating simulations")
        setup = f"nesc_test_cases/nesc_case{number}.py"
        if setup not in git(mirror, "ls-tree", "-r", "--name-only", commit, "nesc_test_cases").split():
            setup = None
        write_provenance(Path("references") / name, meta, commit, Path(paths[0]).parent.as_posix(), setup)
        print(f"{name}: {len(meta.sources)} sources")


def write_provenance(folder: Path, meta, commit: str, case_dir: str, setup: str | None) -> None:
    lines = [
        f"# {meta.scenario}: provenance of the reference histories", "",
        f"- What: {meta.description}.",
        "- Report: NASA Engineering and Safety Center, *Check-cases for verification of 6-degree-of-freedom "
        "flight vehicle simulations*, NASA/TM-2015-218675 (2015).",
        f"- Data: {REPOSITORY}, commit `{commit}`, folder `{case_dir}/`; "
        + (f"the case's set-up in `{setup}`." if setup else "no set-up script for this case in the repository."),
        "- Kept: the columns of `references/nesc-mapping.toml` (those a simulation wrote), converted to JSBSim "
        "properties and units, as zstd Parquet in `sources/` (made by `references/import_nesc.py`).",
        "- The simulations are anonymous in the data (sim 01 ... sim 06), as in the report.", "",
        "| source | file | SHA-256 of the CSV | samples | span [s] | signals |", "|---|---|---|---|---|---|",
    ]
    for entry in meta.sources:
        path = entry.origin.rsplit(":", 1)[1]
        lines.append(f"| {entry.name} | `{path}` | `{entry.sha256[:16]}…` | {entry.samples} | "
                     f"{entry.start_s:g}–{entry.end_s:g} | {len(entry.signals)} |")
    (folder / "PROVENANCE.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main(*sys.argv[1:])
