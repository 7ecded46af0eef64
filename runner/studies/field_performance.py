"""Take-off and landing figures of a flown run, against the lab manual's estimates.

The measurement comes from the trace (:mod:`sortie.analysis.field_performance`). The estimate is the
manual's formula with the forces the simulation itself had at the formula's average speed:
thrust, drag, lift, weight and density are read off the ground roll at 0.7 V_LO (take-off) or
0.7 V_T (landing), and the friction coefficient is the gear's (with the brake setting then). So
the two differ only by what the formula assumes: V_LO = 1.2 V_stall (V_T = 1.3 V_stall) and a
constant accelerating force equal to the one at 0.7 V. A second estimate with the simulated
V_LO (V_T) in place of the manual's isolates the averaging assumption.

C_L,max is the scenario's ``cl_max``, else the model's lift coefficient at its tail-strike angle
of attack (the most lift it can use on the runway), elevator neutral, evaluated by JSBSim.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from sortie.analysis.field_performance import (
    LandingEstimate,
    TakeoffEstimate,
    average_speed_mps,
    landing_estimate,
    measure_landing,
    measure_takeoff,
    stall_speed_mps,
    takeoff_estimate,
)
from sortie.analysis.field_performance_report import (
    AtSimulatedSpeed,
    FieldPerformanceFailure,
    FieldPerformanceReport,
)
from sortie.errors import SortieError
from sortie.runner.flight.fdm import AircraftModel, create_fdm, freeze_state
from sortie.runner.flight.gear import FORCE_SIGNALS, main_wheels, tail_strike_alpha_deg, unit_property, wheels
from sortie.runner.record.run_record import RunRecord
from sortie.runner.run import RunResult
from sortie.runner.scenario.model import Scenario
from sortie.trace import TIME_COLUMN
from sortie.units import FT, LBF, SLUG


def model_cl_max(model: AircraftModel, alpha_deg: float) -> float:
    """The model's lift coefficient at ``alpha_deg``, elevator neutral, by JSBSim at a frozen state."""
    fdm = create_fdm(model, 120.0)
    freeze_state(fdm)
    fdm["ic/h-sl-ft"], fdm["ic/vt-fps"], fdm["ic/alpha-deg"] = 1000.0, 250.0, alpha_deg
    fdm.run_ic()
    for _ in range(120):  # the actuators settle at neutral while the state holds
        fdm.run()
    return fdm["forces/fwz-aero-lbs"] / (fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"])  # lift positive


def _cl_max(scenario: Scenario, model: AircraftModel) -> tuple[float, str]:
    spec = scenario.field_performance
    if spec.cl_max is not None:
        return spec.cl_max, "the scenario's field_performance.cl_max"
    alpha_deg = tail_strike_alpha_deg(model)  # not None: check_field_performance ran before the flight
    return (model_cl_max(model, alpha_deg),
            f"the model's C_L at its tail-strike angle of attack, {alpha_deg:.2f} deg, elevator neutral")


def _state_at_speed(trace: pd.DataFrame, speed_mps: float, first_s: float, last_s: float) -> dict[str, float]:
    """The force signals interpolated where the true airspeed passes ``speed_mps`` between two times."""
    roll = trace[(trace[TIME_COLUMN] >= first_s) & (trace[TIME_COLUMN] <= last_s)]
    v = roll["velocities/vt-fps"].to_numpy() * FT
    order = np.argsort(v, kind="stable")
    if not v.min() <= speed_mps <= v.max():
        raise SortieError(f"the ground roll never passes {speed_mps:.1f} m/s (it spans {v.min():.1f}..{v.max():.1f})")
    return {name: float(np.interp(speed_mps, v[order], roll[name].to_numpy()[order])) for name in FORCE_SIGNALS}


def _forces_si(state: dict[str, float], wing_area_m2: float) -> dict[str, float]:
    return {
        "weight_n": state["inertia/weight-lbs"] * LBF,
        "rho_kg_m3": state["atmosphere/rho-slugs_ft3"] * (SLUG / FT**3),
        "wing_area_m2": wing_area_m2,
        # engine plus external forces (a thrust reverser is one), along body x
        "thrust_n": (state["forces/fbx-prop-lbs"] + state["forces/fbx-external-lbs"]) * LBF,
        "drag_n": state["forces/fwx-aero-lbs"] * LBF,  # JSBSim: drag and lift positive
        "lift_n": state["forces/fwz-aero-lbs"] * LBF,
    }


def report_field_performance(scenario: Scenario, model: AircraftModel, trace: pd.DataFrame,
                             record: RunRecord, wing_area_m2: float) -> FieldPerformanceReport:
    """Measured figures, the manual's estimate and their ratios.

    Raises
    ------
    SortieError
        The run does not contain what is measured (no lift-off, no touchdown, ...).
    """
    spec = scenario.field_performance
    units = wheels(model)
    columns = {"wow_columns": [unit_property(c, "WOW") for c in units],
               "agl_columns": [unit_property(c, "AGL-ft") for c in units]}
    mains = main_wheels(model)
    cl_max, cl_source = _cl_max(scenario, model)
    rolling = float(np.mean([c.rolling_friction for c in mains]))
    static = float(np.mean([c.static_friction for c in mains]))
    first_state = _forces_si(trace.iloc[0], wing_area_m2)
    v_stall = stall_speed_mps(first_state["weight_n"], first_state["rho_kg_m3"], wing_area_m2, cl_max)
    if spec.kind == "takeoff":
        release_s = 0.0
        if spec.brake_release_event is not None:
            fired = [e.time_s for e in record.events if e.name == spec.brake_release_event]
            if not fired:
                raise SortieError(f"event {spec.brake_release_event!r} (field_performance.brake_release_event) "
                                  "did not fire")
            release_s = fired[0]
        measured = measure_takeoff(trace, release_s, spec.obstacle_heights_ft, **columns)
        liftoff_s = release_s + measured.liftoff_time_s

        def estimate(liftoff_speed_mps: float):
            state = _state_at_speed(trace, average_speed_mps(liftoff_speed_mps), release_s, liftoff_s)
            return takeoff_estimate(cl_max=cl_max, rolling_friction=rolling, **_forces_si(state, wing_area_m2))

        manual = estimate(1.2 * v_stall)
        at_simulated = _at_speed(estimate(measured.liftoff_speed_mps), measured.liftoff_speed_mps,
                                 "net_force_n")
        ratios = {"ground_roll": measured.ground_roll_m / manual.ground_roll_m,
                  "liftoff_speed": measured.liftoff_speed_mps / manual.liftoff_speed_mps,
                  "ground_roll_at_simulated_liftoff_speed": measured.ground_roll_m / at_simulated.ground_roll_m}
    else:
        measured = measure_landing(trace, spec.obstacle_heights_ft[0], **columns,
                                   main_gear_units=[units.index(c) for c in mains])
        if not measured.stopped:
            raise SortieError("the run ends before the aircraft stops: no landing ground roll to compare")

        def estimate(touchdown_speed_mps: float):
            state = _state_at_speed(trace, average_speed_mps(touchdown_speed_mps), measured.touchdown_time_s,
                                    measured.stop_time_s)
            brake = 0.5 * (state["fcs/left-brake-cmd-norm"] + state["fcs/right-brake-cmd-norm"])
            forces = _forces_si(state, wing_area_m2)
            reverse_n = -forces.pop("thrust_n")  # T_R: positive when it retards (reverser), negative for idle thrust
            return landing_estimate(cl_max=cl_max, reverse_thrust_n=reverse_n,
                                    braking_friction=rolling * (1.0 - brake) + static * brake, **forces)

        manual = estimate(1.3 * v_stall)
        at_simulated = _at_speed(estimate(measured.touchdown_speed_mps), measured.touchdown_speed_mps,
                                 "decelerating_force_n")
        ratios = {"ground_roll": measured.ground_roll_m / manual.ground_roll_m,
                  "touchdown_speed": measured.touchdown_speed_mps / manual.touchdown_speed_mps,
                  "ground_roll_at_simulated_touchdown_speed": measured.ground_roll_m / at_simulated.ground_roll_m}
    return FieldPerformanceReport(kind=spec.kind, cl_max=cl_max, cl_max_source=cl_source, measured=measured,
                                  estimate=manual, estimate_at_simulated_speed=at_simulated, ratios=ratios)


def add_field_performance(result: RunResult) -> RunResult:
    """The take-off or landing figures (or why they could not be had) in the record of a run whose
    plan asks for them (the after-step that decides is
    :func:`sortie.runner.studies.after_flight.add_field_figures`)."""
    plan, record = result.plan, result.record
    try:
        record.field_performance = report_field_performance(plan.scenario, plan.model, result.trace, record,
                                                            plan.wing_area_ft2 * FT**2)
    except SortieError as exc:
        record.field_performance = FieldPerformanceFailure(plan.scenario.field_performance.kind, str(exc))
    record.write(result.run_dir)
    return result


def _at_speed(estimate: TakeoffEstimate | LandingEstimate, speed_mps: float, force_key: str) -> AtSimulatedSpeed:
    """The formula's ground roll with a simulated speed in place of the manual's,
    S = W V^2 / (2 g F(0.7 V)): the forces of ``estimate`` were read at 0.7 ``speed_mps``."""
    keep = ("thrust_n", "reverse_thrust_n", "drag_n", "lift_n", "rolling_friction", "braking_friction")
    force_n = getattr(estimate, force_key)
    return AtSimulatedSpeed(speed_mps=speed_mps, average_speed_mps=average_speed_mps(speed_mps),
                            **{k: getattr(estimate, k) for k in keep if hasattr(estimate, k)}, **{force_key: force_n},
                            ground_roll_m=estimate.weight_n * speed_mps ** 2 / (2.0 * estimate.g * force_n))


def summary_line(report: FieldPerformanceReport | FieldPerformanceFailure) -> str:
    """One line for the run summary: the measured figures and their ratios to the estimate."""
    if isinstance(report, FieldPerformanceFailure):
        return f"{report.kind}: not measured ({report.error})"
    m, r = report.measured, report.ratios
    if report.kind == "takeoff":
        clear = ", ".join(f"{h:g} ft at {d:.0f} m" for h, d in m.distance_to_clear_m.items() if not math.isnan(d))
        return (f"take-off: ground roll {m.ground_roll_m:.0f} m ({r['ground_roll']:.2f} x the manual's), "
                f"V_LO {m.liftoff_speed_mps:.1f} m/s ({r['liftoff_speed']:.2f} x 1.2 V_stall), "
                f"lift-off at {m.liftoff_time_s:.1f} s; clears {clear or 'no obstacle height'}")
    return (f"landing: V_T {m.touchdown_speed_mps:.1f} m/s ({r['touchdown_speed']:.2f} x 1.3 V_stall), "
            f"air distance {m.air_distance_m:.0f} m, ground roll {m.ground_roll_m:.0f} m "
            f"({r['ground_roll']:.2f} x the manual's)")
