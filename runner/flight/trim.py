"""Trim an aircraft with JSBSim's trimmer and report the equilibrium and its residuals."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from types import MappingProxyType

import jsbsim

from sortie.errors import TrimError
from sortie.runner.flight.earth_trim import refine_level_over_earth
from sortie.runner.flight.fdm import (
    AircraftModel,
    captured_native_output,
    create_fdm,
    resolve_aircraft,
)
from sortie.runner.scenario.model import CHANNEL_TARGETS, TRIM_COMMANDS, TrimMode

# What JSBSim's FGTrim does for each trim mode: (its mode number, its name); NONE skips trimming.
_FGTRIM = MappingProxyType({
    TrimMode.LEVEL: (1, "full"),  # the full trim; level from the initial condition's zero climb angle
    TrimMode.FULL: (1, "full"),
    TrimMode.LONGITUDINAL: (0, "longitudinal"),
    TrimMode.GROUND: (2, "ground"),
    TrimMode.PULLUP: (3, "pullup"),
    TrimMode.LEVEL_OVER_EARTH: (0, "longitudinal"),  # then refined (earth_trim)
    TrimMode.TURN: (5, "turn"),
    TrimMode.NONE: (None, "none"),
})

STATE_PROPERTIES = {
    "alpha_deg": "aero/alpha-deg",
    "beta_deg": "aero/beta-deg",
    "theta_deg": "attitude/theta-deg",
    "phi_deg": "attitude/phi-deg",
    "gamma_deg": "flight-path/gamma-deg",
    "mach": "velocities/mach",
    "vt_fps": "velocities/vt-fps",
    "altitude_ft": "position/h-sl-ft",
}
COMMAND_PROPERTIES = (CHANNEL_TARGETS["throttle"], CHANNEL_TARGETS["elevator"], TRIM_COMMANDS["elevator"],
                      CHANNEL_TARGETS["aileron"], CHANNEL_TARGETS["rudder"])
SURFACE_PROPERTIES = (
    "fcs/elevator-pos-deg",
    "fcs/elevator-pos-rad",
    "fcs/aileron-pos-deg",
    "fcs/aileron-pos-rad",
    "fcs/left-aileron-pos-deg",
    "fcs/rudder-pos-deg",
    "fcs/rudder-pos-rad",
    "fcs/throttle-pos-norm",
)
RESIDUAL_PROPERTIES = {
    "udot_ft_s2": "accelerations/udot-ft_sec2",
    "vdot_ft_s2": "accelerations/vdot-ft_sec2",
    "wdot_ft_s2": "accelerations/wdot-ft_sec2",
    "pdot_rad_s2": "accelerations/pdot-rad_sec2",
    "qdot_rad_s2": "accelerations/qdot-rad_sec2",
    "rdot_rad_s2": "accelerations/rdot-rad_sec2",
}
SATURATION_MARGIN = 1e-3
THRUST_SCALE_PROPERTY = "propulsion/thrust-scale"  # sortie models: a multiplier on the thrust law
DIAGNOSTIC_THRUST_SCALE = 4.0


@dataclass(frozen=True)
class TrimResult:
    """An equilibrium found by JSBSim's trimmer (or the initial state when trimming is off)."""

    aircraft: str
    mode: str
    state: dict[str, float]
    commands: dict[str, float]
    surfaces: dict[str, float]
    residuals: dict[str, float]
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)


def trim_fdm(fdm: jsbsim.FGFDMExec, mode: TrimMode, aircraft: str, condition: str,
             refine_with: Mapping[str, float] = MappingProxyType({})) -> TrimResult:
    """Trim an initialised JSBSim instance in place.

    Parameters
    ----------
    fdm
        Instance whose initial condition is set and applied (``run_ic`` done).
    mode
        Trim mode (a scenario's ``trim``).
    aircraft, condition
        Names used in the result and in error messages.
    refine_with
        ``level-over-earth`` only: properties set after JSBSim's trim, before the refinement.

    Raises
    ------
    TrimError
        The trimmer did not converge; the message says which controls saturated.
    """
    mode = TrimMode(mode)
    if mode is not TrimMode.NONE:
        # before the trimmer moves the state: an airborne trim with the wheels on the ground
        wheels_down = mode is not TrimMode.GROUND and _has(fdm, "gear/wow") and fdm["gear/wow"] > 0.0
        agl_ft = fdm["position/h-agl-ft"]
        with captured_native_output() as jsbsim_words:
            try:
                fdm.do_trim(_FGTRIM[mode][0])
                failed = False
            except jsbsim.TrimFailureError:
                failed = True
        if failed and wheels_down:
            raise TrimError(f"{aircraft}: no {_FGTRIM[mode][1]} trim at {condition}: the wheels are on the ground "
                            f"there (CG {agl_ft:.1f} ft above the terrain): trim higher, or on the ground "
                            f"(trim = \"ground\")")
        if failed:
            raise TrimError(_explain_failure(fdm, aircraft, condition, mode, jsbsim_words[0]))
        if mode is TrimMode.LEVEL_OVER_EARTH:
            for name, value in refine_with.items():
                fdm[name] = value
            refine_level_over_earth(fdm, aircraft)
    return read_trim_result(fdm, aircraft, mode)


def read_trim_result(fdm: jsbsim.FGFDMExec, aircraft: str, mode: TrimMode) -> TrimResult:
    """The current state, commands, surfaces and accelerations of ``fdm``."""
    return TrimResult(
        aircraft=aircraft,
        mode=_FGTRIM[TrimMode(mode)][1],  # JSBSim's name: a level trim is its full trim
        state={key: fdm[prop] for key, prop in STATE_PROPERTIES.items()},
        commands={prop: fdm[prop] for prop in COMMAND_PROPERTIES if _has(fdm, prop)},
        surfaces={prop: fdm[prop] for prop in SURFACE_PROPERTIES if _has(fdm, prop)},
        residuals={key: fdm[prop] for key, prop in RESIDUAL_PROPERTIES.items()},
    )


def trim_aircraft(
    aircraft: str | AircraftModel,
    mach: float,
    altitude_ft: float,
    gamma_deg: float = 0.0,
    heading_deg: float = 0.0,
    mode: TrimMode = TrimMode.FULL,
) -> TrimResult:
    """Trim an aircraft in straight flight at a Mach number and altitude.

    Parameters
    ----------
    aircraft
        Sortie or stock JSBSim aircraft name.
    mach
        Mach number [-].
    altitude_ft
        Altitude above sea level [ft].
    gamma_deg
        Flight-path angle [deg]; 0 for level flight.
    heading_deg
        True heading [deg].
    mode
        Trim mode.
    """
    model = resolve_aircraft(aircraft) if isinstance(aircraft, str) else aircraft
    fdm = create_fdm(model)
    fdm["ic/h-sl-ft"] = altitude_ft
    fdm["ic/mach"] = mach
    fdm["ic/gamma-deg"] = gamma_deg
    fdm["ic/psi-true-deg"] = heading_deg
    initialize_with_engines(fdm)
    condition = f"Mach {mach:g}, {altitude_ft:g} ft, flight-path angle {gamma_deg:g} deg"
    return trim_fdm(fdm, mode, model.name, condition)


def start_engines(fdm: jsbsim.FGFDMExec) -> None:
    """Start every engine (stock piston and turbine models begin stopped)."""
    fdm["propulsion/set-running"] = -1


def initialize_with_engines(fdm: jsbsim.FGFDMExec) -> None:
    """``run_ic()`` with every engine running: started before it, and again after it where it left one
    stopped (the stock c182's piston engine: stopped by ``run_ic()``, it leaves no trim, "udot doesn't
    appear to be trimmable"). An engine that runs is not started again, so its state is not reset."""
    start_engines(fdm)
    fdm.run_ic()
    propulsion = fdm.get_propulsion()
    for k in range(propulsion.get_num_engines()):
        if not fdm[f"propulsion/engine[{k}]/set-running"]:
            propulsion.init_running(k)


def _explain_failure(
    fdm: jsbsim.FGFDMExec, aircraft: str, condition: str, mode: TrimMode, jsbsim_words: str
) -> str:
    """Say why a trim failed, in terms of the controls, after the trimmer gave up."""
    said = "; ".join(line.strip() for line in jsbsim_words.splitlines() if "trimmable" in line)
    reasons = [f"JSBSim's trimmer: {said}"] if said else []
    needed_throttle = _throttle_needed(fdm, mode)
    if needed_throttle is not None and needed_throttle > 1.0:
        reasons.append(
            f"the condition needs {needed_throttle:.4f} x full throttle, more thrust than the engine gives"
        )
    else:
        pitch = fdm[TRIM_COMMANDS["elevator"]] + fdm[CHANNEL_TARGETS["elevator"]]
        alpha_deg = fdm["aero/alpha-deg"]
        if abs(pitch) >= 1.0 - SATURATION_MARGIN:
            reasons.append(f"the pitch control reached its stop ({pitch:+.2f}): not enough elevator authority")
        else:
            reasons.append(
                f"no control saturated (last iterate alpha = {alpha_deg:.1f} deg): the condition may be "
                f"beyond maximum lift or outside the model's data"
            )
    return f"{aircraft}: no {_FGTRIM[mode][1]} trim at {condition}: {'; '.join(reasons)}."


def _throttle_needed(fdm: jsbsim.FGFDMExec, mode: TrimMode) -> float | None:
    """Throttle a trim would need if the engine were stronger (sortie models only), else None."""
    if not _has(fdm, THRUST_SCALE_PROPERTY):
        return None
    scale = fdm[THRUST_SCALE_PROPERTY]
    fdm[THRUST_SCALE_PROPERTY] = scale * DIAGNOSTIC_THRUST_SCALE
    try:
        fdm.run_ic()
        with captured_native_output():
            fdm.do_trim(_FGTRIM[mode][0])
        return fdm[CHANNEL_TARGETS["throttle"]] * DIAGNOSTIC_THRUST_SCALE
    except jsbsim.TrimFailureError:
        return None
    finally:
        fdm[THRUST_SCALE_PROPERTY] = scale


def _has(fdm: jsbsim.FGFDMExec, prop: str) -> bool:
    return fdm.get_property_manager().hasNode(prop)
