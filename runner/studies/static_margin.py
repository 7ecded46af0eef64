"""The lab manual's static-margin study on the nonlinear F-18 (experiments 8-10).

1. Coefficient curves C_L, C_D and C_m (about the CG) against alpha at several CG positions,
   evaluated inside JSBSim at frozen states; the neutral point and each CG's static margin
   and C_m zero crossing follow from them.
2. The elevator pulse flown at each CG position; the modes identified from each run and
   JSBSim's linearization at each trim, in one table and one figure.

A CG shift is applied as in scenarios: the aerodynamic reference point moves forward by the
shift, which for the aerodynamic moments is the CG moving aft.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from sortie.aircraft import load_aircraft_table
from sortie.analysis.identification import identify_modes
from sortie.analysis.linear_modes import classify_modes
from sortie.analysis.static_margin import (
    NeutralPoint,
    find_neutral_point,
    plot_static_margin_study,
    trim_alpha_deg,
)
from sortie.io import write_json
from sortie.runner.flight.fdm import create_fdm, freeze_state
from sortie.runner.flight.linearize import linearize_scenario
from sortie.runner.run import run_scenario
from sortie.runner.scenario.model import Scenario
from sortie.runner.scenario.parse import load_scenario, parse_scenario

PULSE_SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "f18-elevator-pulse.toml"
DEFAULT_STATIC_MARGINS = (0.10, 0.0582, 0.03, 0.01)  # fractions of the chord; 0.0582 is the table's CG
PULSE_DEG = 0.25
_ALPHA_DEG = np.arange(-5.0, 40.0 + 1e-9, 0.5)
_SETTLE_STEPS = 150  # 1.25 s at 120 Hz: the elevator actuator reaches its command


@dataclass(frozen=True)
class StaticMarginStudy:
    """Curves, neutral point and the per-CG table of the study."""

    curves: pd.DataFrame
    neutral_point: NeutralPoint
    table: pd.DataFrame
    plot_path: Path

    def to_dict(self) -> dict:
        return {"neutral_point": self.neutral_point.to_dict(), "table": self.table.to_dict(orient="records"),
                "plot": str(self.plot_path)}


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
            fdm["fcs/elevator-cmd-norm"] = elevator.to_command(elevator_deg)
            for _ in range(_SETTLE_STEPS):
                fdm.run()
            qs = fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"]
            rows.append({"cg_shift_in": float(shift), "alpha_deg": fdm["aero/alpha-deg"],
                         "elevator_deg": fdm["fcs/elevator-pos-deg"], "CL": fdm["aero/coefficient/CL"],
                         "CD": fdm["aero/coefficient/CD"], "Cm": fdm["moments/m-aero-lbsft"] / (qs * chord_ft)})
    return pd.DataFrame(rows)


def run_static_margin_study(out_dir: Path | str = "runs/static-margin", static_margins=DEFAULT_STATIC_MARGINS,
                            pulse_deg: float = PULSE_DEG, scenario_path: Path = PULSE_SCENARIO) -> StaticMarginStudy:
    """Curves, neutral point, and the elevator pulse at each static margin, identified and linearized.

    Parameters
    ----------
    out_dir
        Where the runs, ``static-margin.png``, ``static-margin.json`` and the curves go.
    static_margins
        Static margins to fly [fraction of the chord].
    pulse_deg
        Elevator pulse [deg of surface]: small, so that the aircraft at the smallest margin
        stays in the linear range its modes are compared in.
    """
    out_dir = Path(out_dir)
    base = _with_pulse(load_scenario(scenario_path), pulse_deg)
    trim_elevator_deg = run_scenario(base, out_dir / "reference", plot=False).record.trim["surfaces"]["fcs/elevator-pos-deg"]
    chord_in = 12.0 * create_fdm(base.aircraft)["metrics/cbarw-ft"]
    # the neutral point, from curves at the reference CG and one 4 in aft of it
    neutral = find_neutral_point(coefficient_curves((0.0, 4.0), trim_elevator_deg, base.aircraft), chord_in)
    shifts = [neutral.x_in - margin * chord_in for margin in static_margins]
    curves = coefficient_curves(shifts, trim_elevator_deg, base.aircraft)
    crossings = trim_alpha_deg(curves)
    rows = []
    for margin, shift in zip(static_margins, shifts):
        scenario = _with_cg_shift(base, shift, f"{base.name}-sm{100 * margin:.1f}")
        run = run_scenario(scenario, out_dir, plot=True)
        fitted = {m.name: m for e in identify_modes(run.trace) for m in e.modes}
        linear = classify_modes(linearize_scenario(scenario))
        row = {"cg_shift_in": shift, "static_margin": neutral.static_margin(shift),
               "cm_zero_alpha_deg": crossings[float(shift)], "trim_alpha_deg": run.record.trim["state"]["alpha_deg"],
               "trim_elevator_deg": run.record.trim["surfaces"]["fcs/elevator-pos-deg"], "run_dir": str(run.run_dir)}
        for mode in ("short period", "phugoid"):
            key, fit = mode.replace(" ", "_"), fitted[mode]
            reference = linear.by_name(mode)
            row.update({f"{key}_omega_n_fitted": fit.omega_n_rad_s, f"{key}_omega_n_std": fit.omega_n_std_rad_s,
                        f"{key}_omega_n_linearized": reference.omega_n_rad_s,
                        f"{key}_zeta_fitted": fit.zeta, f"{key}_zeta_std": fit.zeta_std,
                        f"{key}_zeta_linearized": reference.zeta})
        rows.append(row)
    table = pd.DataFrame(rows)
    plot_path = plot_static_margin_study(curves, table, neutral, out_dir / "static-margin.png")
    study = StaticMarginStudy(curves=curves, neutral_point=neutral, table=table, plot_path=plot_path)
    write_json(out_dir / "static-margin.json", study)
    curves.to_csv(out_dir / "coefficient-curves.csv", index=False)
    return study


def _with_pulse(scenario: Scenario, pulse_deg: float) -> Scenario:
    (pulse,) = scenario.inputs
    text = scenario.source_text.replace(f"amplitude_deg = {pulse.amplitude!r}", f"amplitude_deg = {pulse_deg!r}", 1)
    return parse_scenario(text, str(scenario.source_path))


def _with_cg_shift(scenario: Scenario, shift_in: float, name: str) -> Scenario:
    text = scenario.source_text.replace(f'name = "{scenario.name}"', f'name = "{name}"', 1)
    text = text.replace("[initial]\n", f"[initial]\ncg_shift_x_in = {shift_in!r}\n", 1)
    return parse_scenario(text, str(scenario.source_path))

