"""The scenario model: frozen dataclasses for what a scenario file says, and its vocabulary."""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from sortie.io import jsonable
from sortie.provenance import scenario_text_hash
from sortie.runner.scenario.planet import (
    EARTH_GM_FT3_S2,
    EARTH_J2,
    EARTH_ROTATION_RAD_S,
    WGS84_SEMIMAJOR_FT,
    WGS84_SEMIMINOR_FT,
)
from sortie.units import FT, KT

# A scenario's airspeed_kts in ft/s: the knot (KT / FT) to ten decimals, as the shipped references were
# flown. The exact factor is 7e-13 larger, and that moves f18-landing's rollout past its tolerances.
KTS_TO_FPS = round(KT / FT, 10)

# JSBSim's simulation/integrator/{rate,position}/{rotational,translational} codes (0 = none).
INTEGRATOR_CODES = {
    "rectangular": 1,
    "trapezoidal": 2,
    "adams-bashforth-2": 3,
    "adams-bashforth-3": 4,
    "adams-bashforth-4": 5,
    "buss1": 6,
    "buss2": 7,
    "local-linearization": 8,
}
INTEGRATOR_KEYS = ("rotational", "translational", "rotational_position", "translational_position")
DEFAULT_INTEGRATORS = MappingProxyType(
    {"rotational": "adams-bashforth-2", "translational": "adams-bashforth-2"}
)
# what JSBSim 1.3.3 integrates with where a scenario gives no integrator (read from a new FGFDMExec)
JSBSIM_INTEGRATORS = MappingProxyType({"rotational": "rectangular", "translational": "adams-bashforth-2",
                                       "rotational_position": "rectangular",
                                       "translational_position": "adams-bashforth-3"})


BODY_RATE_FRAMES = ("earth", "inertial")
PLANET_SHAPES = ("wgs84", "sphere")
GRAVITY_MODELS = {"spherical": 0, "j2": 1}  # JSBSim's simulation/gravity-model codes
# JSBSim 1.3's FGStandardAtmosphere (the only atmosphere it builds): "jsbsim" as it comes (sea-level
# pressure 2116.228 psf), "us1976" with the US 1976 standard's sea-level pressure, 101 325 Pa.
ATMOSPHERE_MODELS = ("jsbsim", "us1976")


JSBSIM_PLANET = "jsbsim"  # Planet.source: JSBSim's own, nothing loaded
SCENARIO_PLANET = "scenario"  # Planet.source: the scenario's [planet] keys


@dataclass(frozen=True)
class Planet:
    """The planet flown on: JSBSim's ``<planet>`` (ellipsoid, GM, J2, rotation) and its gravity model.

    The defaults are JSBSim's own (``FGInertial``: the rotating WGS-84 Earth, J2 gravity).
    ``source`` says where the values come from: ``"jsbsim"`` (nothing is loaded), ``"scenario"``
    (the ``[planet]`` keys: sortie writes a ``<planet>`` file of them) or the path of a JSBSim planet
    file (loaded as it is; the values are read from it).
    """

    semimajor_axis_ft: float = WGS84_SEMIMAJOR_FT  # equatorial radius [ft]
    semiminor_axis_ft: float = WGS84_SEMIMINOR_FT  # polar radius [ft]; = the semimajor axis: a sphere
    gm_ft3_s2: float = EARTH_GM_FT3_S2  # gravitational parameter [ft^3/s^2]
    j2: float = EARTH_J2  # second zonal harmonic [-] (used by gravity "j2")
    rotation_rate_rad_s: float = EARTH_ROTATION_RAD_S  # about the polar axis [rad/s]; 0: not rotating
    gravity: str = "j2"  # one of GRAVITY_MODELS
    source: str = JSBSIM_PLANET

    @property
    def loaded(self) -> bool:
        """Whether the runner gives JSBSim a planet (else JSBSim keeps its own)."""
        return self.source != JSBSIM_PLANET


@dataclass(frozen=True)
class WindProfile:
    """Wind [ft/s] towards north, east and down, linear in altitude between breakpoints, held beyond."""

    altitude_ft: tuple[float, ...]  # increasing
    north_fps: tuple[float, ...]
    east_fps: tuple[float, ...]
    down_fps: tuple[float, ...]

    def at(self, altitude_ft: float) -> tuple[float, float, float]:
        """The wind (north, east, down) [ft/s] at an altitude [ft]."""
        return tuple(_interpolate(altitude_ft, self.altitude_ft, values)
                     for values in (self.north_fps, self.east_fps, self.down_fps))


@dataclass(frozen=True)
class Atmosphere:
    """The atmosphere model and the wind: constant (``wind_ned_fps``) or by altitude (``wind_profile``)."""

    model: str = "jsbsim"  # one of ATMOSPHERE_MODELS
    wind_ned_fps: tuple[float, float, float] = (0.0, 0.0, 0.0)  # towards north, east, down [ft/s]
    wind_profile: WindProfile | None = None


def _interpolate(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    """Piecewise-linear ys(x), held constant outside xs (no numpy: the scenario model stays light)."""
    if x <= xs[0]:
        return ys[0]
    for i in range(1, len(xs)):
        if x <= xs[i]:
            return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - xs[i - 1]) / (xs[i] - xs[i - 1])
    return ys[-1]


class TrimMode(enum.StrEnum):
    """How a scenario is trimmed before it flies; the values are the scenario file's ``trim`` strings."""

    LEVEL = "level"  # JSBSim's full trim (the initial condition's zero climb angle makes it level)
    FULL = "full"
    LONGITUDINAL = "longitudinal"
    GROUND = "ground"
    TURN = "turn"
    PULLUP = "pullup"
    LEVEL_OVER_EARTH = "level-over-earth"  # longitudinal, refined to level flight over the curved, rotating Earth
    NONE = "none"  # fly from the initial condition as given

    def __repr__(self) -> str:
        return repr(self.value)  # as the plain string: messages that list the choices keep today's text


# The pilot's commands (JSBSim's FCS inputs) by channel: the one table of these property names,
# for inputs, pilot models, trims, linearizations and studies.
CHANNEL_TARGETS = MappingProxyType({
    "elevator": "fcs/elevator-cmd-norm",
    "aileron": "fcs/aileron-cmd-norm",
    "rudder": "fcs/rudder-cmd-norm",
    "throttle": "fcs/throttle-cmd-norm",
})
# The trim commands that add to a surface's pilot command, by channel.
TRIM_COMMANDS = MappingProxyType({
    "elevator": "fcs/pitch-trim-cmd-norm",
    "aileron": "fcs/roll-trim-cmd-norm",
    "rudder": "fcs/yaw-trim-cmd-norm",
})
SURFACE_CHANNELS = ("elevator", "aileron", "rudder")  # the channels that accept degrees
SHAPES = ("pulse", "step", "doublet", "3211", "ramp", "sine", "chirp", "piecewise")
UNITS = ("deg", "norm")
DEFAULT_LOG_RATE_HZ = 50.0
OPERATORS = ("<", "<=", ">", ">=", "==", "!=")


def _empty_mapping() -> Mapping[str, float]:
    return MappingProxyType({})


@dataclass(frozen=True)
class InitialCondition:
    """The state to trim about. Exactly one of ``mach`` / ``vt_fps`` is set (airspeed_kts -> vt_fps)."""

    altitude_ft: float
    mach: float | None
    vt_fps: float | None  # true airspeed [ft/s]
    heading_deg: float = 0.0
    gamma_deg: float = 0.0
    latitude_deg: float = 0.0
    longitude_deg: float = 0.0
    cg_shift_x_in: float = 0.0  # shift of the CG aft (+) along structural x [in]
    mass_scale: float = 1.0  # multiplies the empty weight
    thrust_scale: float = 1.0  # propulsion/thrust-scale (sortie models only)
    properties: Mapping[str, float] = field(default_factory=_empty_mapping)  # set before trim
    # level-over-earth only: set after JSBSim's trim, before the refinement (a feedback law engaged in the trim)
    refine_with: Mapping[str, float] = field(default_factory=_empty_mapping)
    # the state given directly instead of by airspeed (vt_fps and mach are then None)
    velocity_ned_fps: tuple[float, float, float] | None = None  # relative to the Earth [ft/s]
    pitch_deg: float | None = None  # theta, only with velocity_ned_fps
    roll_deg: float | None = None  # phi, only with velocity_ned_fps
    body_rates_deg_s: tuple[float, float, float] | None = None  # p, q, r [deg/s]
    body_rates_frame: str = "earth"  # one of BODY_RATE_FRAMES: rates relative to the Earth or to inertial space


@dataclass(frozen=True)
class InputSignal:
    """A test input added to a JSBSim property on top of its trim value."""

    name: str
    target: str  # JSBSim property the input is added to
    channel: str | None  # "elevator" | "aileron" | "rudder" | "throttle", or None for a raw property
    shape: str  # one of SHAPES
    amplitude: float  # in ``unit`` (0.0 for piecewise, whose values carry the size)
    unit: str  # "deg" (surface degrees) | "norm" (normalised command, or the raw property's unit)
    start_s: float | None  # None when start_on is given
    start_on: str | None  # name of the event that starts it
    duration_s: float  # whole length (ramp: rise time); math.inf for a step without one
    frequency_hz: float | None = None  # sine
    start_frequency_hz: float | None = None  # chirp
    end_frequency_hz: float | None = None  # chirp
    times_s: tuple[float, ...] = ()  # piecewise breakpoints relative to start, increasing
    values: tuple[float, ...] = ()  # piecewise values at the breakpoints, in ``unit``


@dataclass(frozen=True)
class Condition:
    """``PROPERTY OP NUMBER``, e.g. ``position/h-agl-ft < 50``."""

    property: str
    operator: str  # one of OPERATORS
    value: float
    text: str  # as written

    def evaluate(self, property_value: float) -> bool:
        """Whether the condition holds for the property's current value."""
        return _OPERATOR_FUNCTIONS[self.operator](property_value, self.value)


@dataclass(frozen=True)
class TrimmedValue:
    """A value taken from the trimmed state: ``property``'s value at scenario time 0, plus ``add``."""

    property: str
    add: float = 0.0  # in the property's unit


@dataclass(frozen=True)
class Event:
    """Something that happens at a time or when a condition first holds."""

    name: str
    at_s: float | None  # exactly one of at_s / when
    when: Condition | None
    set_properties: Mapping[str, float]  # TOML key "set"
    start_inputs: tuple[str, ...]  # names of inputs to start
    end_run: bool = False
    start_controllers: tuple[str, ...] = ()  # names of controllers to start
    stop_controllers: tuple[str, ...] = ()  # names of controllers to stop (their commands keep their value)
    release_stores: tuple[str, ...] = ()  # names of stores to release
    set_trimmed: Mapping[str, TrimmedValue] = field(default_factory=lambda: MappingProxyType({}))  # TOML "set_trimmed"


@dataclass(frozen=True)
class StoreTarget:
    """A target moving at constant speed along the carrier's track; the store is released to hit it."""

    distance_m: float  # ahead of the carrier at scenario time 0, along the carrier's track [m]
    speed_m_s: float = 0.0  # along the carrier's track [m/s] (< 0: towards the carrier)


@dataclass(frozen=True)
class Store:
    """A store carried at a station of the aircraft, released by an event or for a hit on a target."""

    name: str  # names its folder stores/<name>/ and its Rerun entities
    model: str  # a model for sortie.runner.flight.fdm.resolve_aircraft (e.g. the jsbsim package's "mk82")
    station: str  # a store station of the carrier
    aerodynamics: bool = True  # False: flown with its <aerodynamics> emptied (vacuum)
    release_on: str | None = None  # the event that releases it (None: released for its target)
    target: StoreTarget | None = None


@dataclass(frozen=True)
class Controller:
    """A pilot-model controller (runner/controllers.py) adding its command on top of the trim."""

    name: str
    kind: str  # one of CONTROLLER_KINDS
    command: str  # the JSBSim property it writes
    start_s: float | None  # None when start_on is given
    start_on: str | None  # name of the event that starts it
    target: float | None  # held value in the kind's unit (ft, deg, kt); None: the value at the start
    gains: Mapping[str, float]  # every gain of the kind: the file's, else the default


@dataclass(frozen=True)
class StopConditions:
    """When a run stops before its duration."""

    ground_contact: bool = True
    alpha_range_deg: tuple[float, float] | None = None  # None: the aircraft model's own range
    divergence: bool = True  # NaN or a state beyond sane bounds
    max_rate_rad_s: float = 10.0  # divergence bound on |p|, |q|, |r|
    structure_contact: bool = True  # a STRUCTURE contact point (e.g. the F-18's TAIL) touching the ground
    max_touchdown_sink_fps: float = 10.0  # ground contact: a wheel touching down faster than this [ft/s]
    after_stores_impact_s: float | None = None  # end the run this long after every store hit the ground


@dataclass(frozen=True)
class FieldPerformance:
    """What to measure and estimate for a take-off or a landing (runner/field_performance.py)."""

    kind: str  # one of FIELD_PERFORMANCE_KINDS
    cl_max: float | None = None  # None: the sortie model's C_L at its tail-strike angle of attack
    obstacle_heights_ft: tuple[float, ...] = (35.0, 50.0)  # take-off: heights to clear; landing: the first
    brake_release_event: str | None = None  # take-off: the event releasing the brakes (None: time 0)


@dataclass(frozen=True)
class LogSpec:
    """What is recorded and how often."""

    rate_hz: float = 50.0  # divides the integration rate
    signals: tuple[str, ...] = ()  # empty: the runner's default list; else exactly these
    extra_signals: tuple[str, ...] = ()  # TOML key "add": appended to the default list


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """A validated scenario file."""

    name: str
    description: str
    aircraft: str
    duration_s: float
    rate_hz: float = 120.0  # integration rate [Hz]
    integrators: Mapping[str, str] = field(default_factory=lambda: DEFAULT_INTEGRATORS)
    initial: InitialCondition
    trim: TrimMode = TrimMode.LEVEL
    baseline_run: bool = False  # also fly a companion run without the inputs (for drift removal)
    log: LogSpec
    inputs: tuple[InputSignal, ...] = ()
    events: tuple[Event, ...] = ()
    controllers: tuple[Controller, ...] = ()
    stores: tuple[Store, ...] = ()
    stop: StopConditions
    field_performance: FieldPerformance | None = None
    planet: Planet = Planet()  # default: JSBSim's own (WGS-84, rotating, J2), not loaded
    atmosphere: Atmosphere | None = None  # None: JSBSim's standard atmosphere, still air
    source_path: Path | None
    source_text: str  # the file's text, for hashing

    def scenario_hash(self) -> str:
        """SHA-256 of the scenario file's text, without its editor ``#:schema`` line (not what is flown)."""
        return scenario_text_hash(self.source_text)

    def to_dict(self) -> dict:
        """The scenario as JSON data (:mod:`sortie.io`'s policy: an infinite duration is ``null``), with
        its hash but not its file's text (``run.json`` keeps that once, as ``scenario_text``)."""
        plain = jsonable({f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "source_text"},
                         "scenario")
        plain["scenario_hash"] = self.scenario_hash()
        return plain


_OPERATOR_FUNCTIONS = {
    "<": lambda a, b: a < b,
    "<=": lambda a, b: a <= b,
    ">": lambda a, b: a > b,
    ">=": lambda a, b: a >= b,
    "==": lambda a, b: a == b,
    "!=": lambda a, b: a != b,
}
