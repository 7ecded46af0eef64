"""End to end, as a user waits for it: sortie against JSBSim's own script runner, in one run.

1. Start-up: ``sortie --help`` and ``sortie validate`` of the F-18 pulse against
   ``python -c "import jsbsim"`` (target: sortie <= 0.25 s).
2. ``sortie run`` of the 200-s F-18 elevator pulse, plot included (target <= 1.0 s) and without.
3. For each stock script (c1722, c1723, rudder_kick, B737_Runway): the jsbsim package's script
   runner (``python -m jsbsim.script``) with an output directive logging the signals sortie logs, at
   the same 40 Hz, and the script's own output files, against ``sortie run SCRIPT`` without and with
   the plot. Ratios sortie / JSBSim; targets <= 1.0 without the plot, <= 1.5 with it.

Every figure is the wall time of a fresh process (what a user waits for), the fastest of
``--repeat`` runs, the programs taking turns so that a change in the machine's load falls on all.
The processes may cache their bytecode (in a temporary ``PYTHONPYCACHEPREFIX``) as an installed
sortie does, even where ``PYTHONDONTWRITEBYTECODE`` is set: compiling sortie's modules at every
start costs about 0.2 s, which no user pays twice; the first round compiles.

Usage: python bench/end_to_end.py [--repeat N] [--scripts c1722 ...]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import jsbsim

ROOT = Path(__file__).resolve().parent.parent
JSBSIM_ROOT = Path(jsbsim.__file__).parent
PULSE = ROOT / "scenarios" / "f18-elevator-pulse.toml"
SCRIPTS = ("c1722", "c1723", "rudder_kick", "B737_Runway")
SORTIE = [sys.executable, "-m", "sortie"]


def wall_s(command: list[str], cwd: Path) -> float:
    env = {name: value for name, value in os.environ.items() if name != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = str(cwd / "pycache")
    started = time.perf_counter()
    subprocess.run(command, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    return time.perf_counter() - started


def fastest(commands: dict[str, list[str]], cwd: Path, repeat: int) -> dict[str, float]:
    """The fastest wall time of each command over ``repeat`` rounds, the commands taking turns."""
    times: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(repeat):
        for name, command in commands.items():
            times[name].append(wall_s(command, cwd))
    return {name: min(values) for name, values in times.items()}


def output_directive(script: Path, folder: Path) -> Path:
    """A JSBSim output directive logging what ``sortie run`` logs for ``script``, at 40 Hz."""
    from sortie.runner.flight.runscript import DEFAULT_LOG_RATE_HZ, prepare_script

    signals = prepare_script(script).signals
    lines = [f'<output name="sortie-signals.csv" type="CSV" rate="{DEFAULT_LOG_RATE_HZ:g}">',
             *(f"  <property>{name}</property>" for name in signals), "</output>"]
    path = folder / f"{script.stem}-output.xml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="rounds; the fastest of each counts")
    parser.add_argument("--scripts", nargs="*", default=list(SCRIPTS), help="stock JSBSim scripts (default: the four)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        cwd = Path(folder)
        start = fastest({"import jsbsim": [sys.executable, "-c", "import jsbsim"],
                         "sortie --help": [*SORTIE, "--help"],
                         "sortie validate": [*SORTIE, "validate", str(PULSE)]}, cwd, args.repeat)
        print(f"start-up: sortie --help {start['sortie --help']:.2f} s, sortie validate {start['sortie validate']:.2f} s, "
              f"python -c 'import jsbsim' {start['import jsbsim']:.2f} s (target: sortie <= 0.25 s)")

        run = fastest({"plot": [*SORTIE, "run", str(PULSE), "--out", "runs", "--quiet", "--plot"],
                       "no plot": [*SORTIE, "run", str(PULSE), "--out", "runs", "--quiet", "--no-plot"]}, cwd, args.repeat)
        print(f"sortie run f18-elevator-pulse (200 s): {run['plot']:.2f} s with the plot (target <= 1.0 s), "
              f"{run['no plot']:.2f} s without")

        print(f"{'script':<12} {'JSBSim':>8} {'sortie':>8} {'+plot':>8} {'ratio':>6} {'+plot':>6}")
        for name in args.scripts:
            script = JSBSIM_ROOT / "scripts" / f"{name}.xml"
            out = cwd / f"jsbsim-{name}"
            out.mkdir()
            directive = output_directive(script, cwd)
            times = fastest({
                "jsbsim": [sys.executable, "-m", "jsbsim.script", "--root", str(JSBSIM_ROOT), "--script",
                           f"scripts/{name}.xml", "--logdirectivefile", str(directive), "--outputpath", str(out)],
                "sortie": [*SORTIE, "run", str(script), "--out", "runs", "--quiet", "--no-plot"],
                "plot": [*SORTIE, "run", str(script), "--out", "runs", "--quiet", "--plot"],
            }, cwd, args.repeat)
            if not (out / "sortie-signals.csv").is_file():
                raise SystemExit(f"{name}: JSBSim wrote no sortie-signals.csv in {out}")
            print(f"{name:<12} {times['jsbsim']:>7.2f}s {times['sortie']:>7.2f}s {times['plot']:>7.2f}s "
                  f"{times['sortie'] / times['jsbsim']:>6.2f} {times['plot'] / times['jsbsim']:>6.2f}")
    print(f"targets: ratio <= 1.0 without the plot, <= 1.5 with it; load average {os.getloadavg()[0]:.1f} "
          f"on {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
