"""The lab manual's static-margin study on the nonlinear F-18 (experiments 8-10).

1. Coefficient curves C_L, C_D and C_m (about the CG) against alpha at several CG positions,
   evaluated inside JSBSim at frozen states; the neutral point and each CG's static margin
   and C_m zero crossing follow from them.
2. The elevator pulse flown at each CG position as the cases of the sweep
   ``sweeps/f18-static-margin.toml`` (its CG shifts set to the asked static margins): the modes
   identified from each case by the sweep, JSBSim's linearization of each case's scenario beside
   them, in one table and one figure.

A CG shift is applied as in scenarios: the aerodynamic reference point moves forward by the
shift, which for the aerodynamic moments is the CG moving aft.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import tomli_w

from sortie.aircraft import load_aircraft_table
from sortie.analysis.linear_modes import classify_modes
from sortie.analysis.static_margin import (
    NeutralPoint,
    find_neutral_point,
    plot_static_margin_study,
    trim_alpha_deg,
)
from sortie.errors import AnalysisError, SweepError
from sortie.examples import examples_dir
from sortie.io import jsonable, write_json, write_text
from sortie.runner.flight.fdm import create_fdm, freeze_state
from sortie.runner.flight.linearize import linearize_scenario, trim_scenario
from sortie.runner.scenario.model import CHANNEL_TARGETS
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.sweep import run_sweep
from sortie.runner.studies.sweep_file import load_sweep, parse_sweep
from sortie.runner.studies.sweep_outputs import SweepResult

STATIC_MARGIN_SWEEP = examples_dir("sweeps") / "f18-static-margin.toml"  # shipped with sortie
CG_SHIFT_KEY = "initial.cg_shift_x_in"  # the sweep's parameters the study sets
PULSE_KEY = "inputs[0].amplitude_deg"
DEFAULT_STATIC_MARGINS = (0.10, 0.0582, 0.03, 0.01)  # fractions of the chord; 0.0582 is the table's CG
PULSE_DEG = 0.25
MODES = ("short period", "phugoid")
# what the table needs from each case, collected by the sweep besides the file's own results
CASE_RESULTS = ("trim.alpha_deg", "trim.surfaces.fcs/elevator-pos-deg") + tuple(
    f"modes.{mode}.{field}" for mode in MODES for field in ("omega_n_rad_s", "omega_n_std_rad_s", "zeta", "zeta_std"))
_ALPHA_DEG = np.arange(-5.0, 40.0 + 1e-9, 0.5)
_SETTLE_STEPS = 150  # 1.25 s at 120 Hz: the elevator actuator reaches its command


@dataclass(frozen=True)
class StaticMarginStudy:
    """Curves, neutral point, the per-CG table of the study and the sweep that flew it."""

    curves: pd.DataFrame  # cg_shift_in, alpha_deg, elevator_deg, CL, CD, Cm: one curve per CG
    neutral_point: NeutralPoint
    table: pd.DataFrame  # one row per static margin, in the order asked
    plot_path: Path
    sweep: SweepResult  # the elevator pulses, one case per row of the table

    def to_dict(self) -> dict:
        """As in ``static-margin.json``."""
        return jsonable({"neutral_point": self.neutral_point, "table": self.table.to_dict(orient="records"),
                         "plot": self.plot_path, "sweep": self.sweep.out_dir})

    def to_pandas(self) -> pd.DataFrame:
        """The per-CG table: CG shift, static margin, C_m = 0 alpha, trim, run directory, and per
        mode the fitted frequency and damping (with standard errors) and the linearized ones."""
        return self.table


def coefficient_curves(cg_shifts_in, elevator_deg: float, aircraft: str = "f18",
                       vt_fps: float = 329.0, altitude_ft: float = 5000.0) -> pd.DataFrame:
    """C_L, C_D and C_m about the CG against alpha, one set per CG shift, elevator fixed [deg].

    JSBSim evaluates the model at frozen states (integration off): the moment about the CG is
    JSBSim's own, with the lift and drag moment arms of the shifted reference point.
    """
    fdm = create_fdm(aircraft)
    elevator = load_aircraft_table(aircraft).deflection_map("elevator")
    freeze_state(fdm)  # the state holds while the elevator actuator settles
    reference_x_in = fdm["metrics/aero-rp-x-in"]
    chord_ft = fdm["metrics/cbarw-ft"]
    rows = []
    for shift in cg_shifts_in:
        fdm["metrics/aero-rp-x-in"] = reference_x_in - shift
        for alpha in _ALPHA_DEG:
            fdm["ic/h-sl-ft"], fdm["ic/vt-fps"], fdm["ic/alpha-deg"] = altitude_ft, vt_fps, alpha
            fdm.run_ic()
            fdm[CHANNEL_TARGETS["elevator"]] = elevator.to_command(elevator_deg)
            for _ in range(_SETTLE_STEPS):
                fdm.run()
            qs = fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"]
            rows.append({"cg_shift_in": float(shift), "alpha_deg": fdm["aero/alpha-deg"],
                         "elevator_deg": fdm["fcs/elevator-pos-deg"], "CL": fdm["aero/coefficient/CL"],
                         "CD": fdm["aero/coefficient/CD"], "Cm": fdm["moments/m-aero-lbsft"] / (qs * chord_ft)})
    return pd.DataFrame(rows)


def run_static_margin_study(out_dir: Path | str = "runs/static-margin", static_margins=DEFAULT_STATIC_MARGINS,
                            pulse_deg: float = PULSE_DEG, sweep_path: Path | str = STATIC_MARGIN_SWEEP,
                            workers: int | None = None) -> StaticMarginStudy:
    """Curves, neutral point, and the elevator pulse at each static margin, identified and linearized.

    Parameters
    ----------
    out_dir
        Where ``static-margin.png``, ``static-margin.json``, ``coefficient-curves.csv`` and the
        sweep's folder (``<sweep name>/``, the runs in its ``cases/``) go.
    static_margins
        Static margins to fly [fraction of the chord].
    pulse_deg
        Elevator pulse [deg of surface]: small, so that the aircraft at the smallest margin
        stays in the linear range its modes are compared in.
    sweep_path
        The sweep file whose cases are flown; its ``initial.cg_shift_x_in`` and
        ``inputs[0].amplitude_deg`` are set from ``static_margins`` and ``pulse_deg``.
    workers
        Local processes flying the cases (default: the CPU count).

    Raises
    ------
    SweepError
        The sweep file does not set ``initial.cg_shift_x_in`` and ``inputs[0].amplitude_deg``, or
        sweeps another parameter as well.
    AnalysisError
        A case did not fly or its modes could not be identified (the message names the case).
    """
    out_dir = Path(out_dir)
    sweep_path = Path(sweep_path)
    shipped = load_sweep(sweep_path)
    data = tomllib.loads(shipped.source_text)
    for key in (CG_SHIFT_KEY, PULSE_KEY):
        if key not in data["parameters"]:
            raise SweepError(f"{sweep_path}: parameters: the static-margin study sets {key!r}; the file has "
                             f"{', '.join(repr(k) for k in data['parameters'])}")
    # the base scenario as written (the reference CG): its trim sets the curves' elevator
    base = parse_scenario(tomli_w.dumps(shipped.base), str(shipped.scenario_path or sweep_path))
    fdm, _, trim = trim_scenario(base)
    trim_elevator_deg = trim.surfaces["fcs/elevator-pos-deg"]
    chord_in = 12.0 * fdm["metrics/cbarw-ft"]
    # the neutral point, from curves at the reference CG and one 4 in aft of it
    neutral = find_neutral_point(coefficient_curves((0.0, 4.0), trim_elevator_deg, base.aircraft), chord_in)
    shifts = [neutral.x_in - margin * chord_in for margin in static_margins]
    curves = coefficient_curves(shifts, trim_elevator_deg, base.aircraft)
    crossings = trim_alpha_deg(curves)
    sweep = parse_sweep(_with_cases(data, shifts, pulse_deg, static_margins), f"{sweep_path} (static-margin study)",
                        sweep_path)
    if sweep.case_count != len(shifts):
        raise SweepError(f"{sweep_path}: parameters: the static-margin study sweeps {CG_SHIFT_KEY!r} alone; "
                         f"the file's other parameters make {sweep.case_count} cases of {len(shifts)} CG shifts")
    flown = run_sweep(sweep, out_dir, workers=workers, plot=False)
    if len(flown.failed):
        failed = flown.failed.iloc[0]
        raise AnalysisError(f"static-margin study: case {failed['name']} ({CG_SHIFT_KEY} = {failed[CG_SHIFT_KEY]!r}): "
                            f"{failed['status']}: {failed['error']} (run in {flown.out_dir / failed['run_dir']})")
    rows = []
    for case, flown_case in zip(sweep.cases(), flown.table.to_dict(orient="records")):
        shift = flown_case[CG_SHIFT_KEY]
        linear = classify_modes(linearize_scenario(parse_scenario(case.scenario_text, f"sweep case {case.name}")))
        row = {"cg_shift_in": shift, "static_margin": neutral.static_margin(shift),
               "cm_zero_alpha_deg": crossings[float(shift)], "trim_alpha_deg": flown_case["trim.alpha_deg"],
               "trim_elevator_deg": flown_case["trim.surfaces.fcs/elevator-pos-deg"],
               "run_dir": str(flown.out_dir / flown_case["run_dir"])}
        for mode in MODES:
            key, fitted, reference = mode.replace(" ", "_"), f"modes.{mode}.", linear.by_name(mode)
            row.update({f"{key}_omega_n_fitted": flown_case[fitted + "omega_n_rad_s"],
                        f"{key}_omega_n_std": flown_case[fitted + "omega_n_std_rad_s"],
                        f"{key}_omega_n_linearized": reference.omega_n_rad_s,
                        f"{key}_zeta_fitted": flown_case[fitted + "zeta"], f"{key}_zeta_std": flown_case[fitted + "zeta_std"],
                        f"{key}_zeta_linearized": reference.zeta})
        rows.append(row)
    table = pd.DataFrame(rows)
    plot_path = plot_static_margin_study(curves, table, neutral, out_dir / "static-margin.png")
    study = StaticMarginStudy(curves=curves, neutral_point=neutral, table=table, plot_path=plot_path, sweep=flown)
    write_json(out_dir / "static-margin.json", study)
    write_text(out_dir / "coefficient-curves.csv", curves.to_csv(index=False))
    return study


def _with_cases(data: dict, shifts, pulse_deg: float, static_margins) -> str:
    """The sweep file's data with the study's CG shifts and pulse, and the results the table needs, as TOML."""
    margins = ", ".join(f"{100 * m:g}" for m in static_margins)
    collect = data.get("collect", {})
    edited = {**data,
              "sweep": {**data["sweep"], "description": f"sortie static-margin: the F-18 {pulse_deg:g} deg elevator "
                        f"pulse at static margins {margins} % c-bar"},
              "parameters": {**data["parameters"], CG_SHIFT_KEY: [float(s) for s in shifts], PULSE_KEY: float(pulse_deg)},
              "collect": {**collect, "results": list(dict.fromkeys([*collect.get("results", []), *CASE_RESULTS]))}}
    return tomli_w.dumps(edited)
