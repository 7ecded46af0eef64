"""Scenario files (TOML): what to fly, parsed into frozen dataclasses and checked strictly.

The file layout is documented in ``docs/scenarios.md``. Every error is a
:class:`~sortie.errors.ScenarioError` whose message names the file, the key path, the value and
what was expected.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

from sortie.errors import ScenarioError
from sortie.limits import MAX_LOG_SAMPLES, MAX_STEPS
from sortie.runner.scenario.link import strip_zero_index
from sortie.runner.scenario.model import (
    ATMOSPHERE_MODELS,
    BODY_RATE_FRAMES,
    CHANNEL_TARGETS,
    DEFAULT_INTEGRATORS,
    DEFAULT_LOG_RATE_HZ,
    GRAVITY_MODELS,
    INTEGRATOR_CODES,
    INTEGRATOR_KEYS,
    KTS_TO_FPS,
    PLANET_SHAPES,
    SCENARIO_PLANET,
    SHAPES,
    SURFACE_CHANNELS,
    Atmosphere,
    Condition,
    Controller,
    Event,
    FieldPerformance,
    InitialCondition,
    InputSignal,
    LogSpec,
    Planet,
    Scenario,
    StopConditions,
    Store,
    StoreTarget,
    TrimmedValue,
    TrimMode,
    WindProfile,
)
from sortie.runner.scenario.pilot_models import (
    COMMANDS,
    CONTROLLER_KINDS,
    DEFAULT_GAINS,
    TARGET_UNITS,
)
from sortie.runner.scenario.planet import (
    EARTH_GM_FT3_S2,
    EARTH_J2,
    EARTH_ROTATION_RAD_S,
    WGS84_SEMIMAJOR_FT,
    WGS84_SEMIMINOR_FT,
    PlanetFileError,
    planet_problem,
    read_planet_file,
)
from sortie.schema import (
    ALTITUDE_FT_RANGE,
    DESCRIPTION_MAX_CHARS,
    FOLDER_NAME,
    GAMMA_DEG_RANGE,
    MACH_RANGE,
    MISSING,
    Anything,
    ArrayOf,
    Boolean,
    Choice,
    Key,
    MapOf,
    Number,
    Reader,
    String,
    Table,
    Variant,
    join_names,
    key_path,
    parse_toml,
    quote_key,
    read_toml,
    show_value,
)

# A JSBSim property name: slash-separated parts, each optionally indexed, e.g. propulsion/engine[1]/thrust-lbs;
# or a DAVE-ML variable by its name (daveml:VARID, daveml:MODEL/VARID: runner/scenario/link.py).
_PROPERTY_RE = re.compile(r"(daveml:)?[A-Za-z0-9_][A-Za-z0-9_.\-]*(\[\d+\])?(/[A-Za-z0-9_][A-Za-z0-9_.\-]*(\[\d+\])?)*")
_CONDITION_RE = re.compile(r"\s*(?P<property>[^<>=!\s]+)\s*(?P<operator><=|>=|==|!=|<|>)\s*(?P<value>\S+)\s*")
_DIGITS = r"\d(?:_?\d)*"  # as Python's float() reads them
_FLOAT = rf"[+-]?(?:{_DIGITS}(?:\.(?:{_DIGITS})?)?|\.{_DIGITS})(?:[eE][+-]?{_DIGITS})?"

# The declared keys of a scenario file (sortie.schema's vocabulary): the parser reads by them and
# `sortie schema scenario` turns them into JSON Schema. Rules between keys or files (names that
# link, rates that divide, frequencies under Nyquist...) stay in the parser: docs/schemas.md.
PROPERTY_NAME = String(pattern=_PROPERTY_RE.pattern, what="a JSBSim property name")
_CONDITION = String(pattern=rf"\s*{_PROPERTY_RE.pattern}\s*(?:<=|>=|==|!=|<|>)\s*{_FLOAT}\s*",
                    what="'PROPERTY OP NUMBER' with OP one of < <= > >= == !=, e.g. 'position/h-agl-ft < 50'")
_PROPERTY_VALUES = MapOf(Number(), _PROPERTY_RE.pattern, 'a table of property = number, e.g. { "ic/phi-deg" = 0.0 }')
_NAME = String(non_empty=False)  # a name another key refers to
_NAMES = ArrayOf(_NAME)
_VECTOR = Number()

_SCENARIO_KEYS = Table("[scenario]", {
    "name": Key(FOLDER_NAME, True, doc="the run folder's and the reference's name"),
    "description": Key(String(non_empty=False, max_length=DESCRIPTION_MAX_CHARS), True),
    "aircraft": Key(String(), True, doc="a sortie aircraft or a JSBSim model name"),
    "duration_s": Key(Number(low=0.0, low_open=True), True, doc="how long to fly [s]"),
    "rate_hz": Key(Number(low=1.0, high=1e5), default=120.0, doc="integration rate [Hz]"),
    "integrators": Key(Table("scenario.integrators", {
        key: Key(Choice(tuple(INTEGRATOR_CODES)), default=DEFAULT_INTEGRATORS.get(key)) for key in INTEGRATOR_KEYS})),
    "trim": Key(Choice(tuple(TrimMode)), default=TrimMode.LEVEL),
    "baseline_run": Key(Boolean(), default=False, doc="also fly the scenario without its inputs"),
})
_SPEED_KEYS = ("mach", "airspeed_kts", "vt_fps", "velocity_ned_fps")
_INITIAL_KEYS = Table("[initial]", {
    "altitude_ft": Key(Number(low=ALTITUDE_FT_RANGE[0], high=ALTITUDE_FT_RANGE[1]), True),
    "mach": Key(Number(low=MACH_RANGE[0], high=MACH_RANGE[1])),
    "airspeed_kts": Key(Number(low=0.0)),
    "vt_fps": Key(Number(low=0.0)),
    "heading_deg": Key(Number(), default=0.0),
    "gamma_deg": Key(Number(low=GAMMA_DEG_RANGE[0], high=GAMMA_DEG_RANGE[1]), default=0.0),
    "latitude_deg": Key(Number(low=-90.0, high=90.0), default=0.0),
    "longitude_deg": Key(Number(low=-180.0, high=360.0), default=0.0),
    "cg_shift_x_in": Key(Number(), default=0.0),
    "mass_scale": Key(Number(low=0.0, low_open=True), default=1.0),
    "thrust_scale": Key(Number(low=0.0), default=1.0),
    "properties": Key(_PROPERTY_VALUES, doc="JSBSim initial-condition properties set before the trim"),
    "refine_with": Key(_PROPERTY_VALUES),
    "velocity_ned_fps": Key(ArrayOf(_VECTOR, 3, what="[north, east, down] velocity relative to the Earth [ft/s]")),
    "pitch_deg": Key(Number(low=-90.0, high=90.0)),
    "roll_deg": Key(Number(low=-180.0, high=180.0)),
    "body_rates_deg_s": Key(ArrayOf(_VECTOR, 3, what="[p, q, r] [deg/s]")),
    "body_rates_frame": Key(Choice(BODY_RATE_FRAMES), default="earth"),
}, exactly_one=(_SPEED_KEYS,))
_PLANET_KEYS = Table("[planet]", {
    "shape": Key(Choice(PLANET_SHAPES), default="wgs84",
                 doc="wgs84 (JSBSim's Earth) or sphere (radius: the WGS-84 semimajor axis); or give the axes"),
    "rotating": Key(Boolean(), default=True, doc="false: rotation rate 0; or give rotation_rate_rad_s"),
    "gravity": Key(Choice(tuple(GRAVITY_MODELS)), default="j2"),
    "radius_ft": Key(Number(low=0.0, low_open=True), doc="a sphere of this radius [ft] (instead of shape)"),
    "semimajor_axis_ft": Key(Number(low=0.0, low_open=True), default=WGS84_SEMIMAJOR_FT,
                             doc="equatorial radius [ft], with semiminor_axis_ft (instead of shape)"),
    "semiminor_axis_ft": Key(Number(low=0.0, low_open=True), default=WGS84_SEMIMINOR_FT,
                             doc="polar radius [ft], at most the semimajor axis"),
    "gm_ft3_s2": Key(Number(low=0.0, low_open=True), default=EARTH_GM_FT3_S2, doc="gravitational parameter GM [ft^3/s^2]"),
    "j2": Key(Number(low=0.0, high=1.0, high_open=True), default=EARTH_J2, doc="second zonal harmonic (gravity j2)"),
    "rotation_rate_rad_s": Key(Number(), default=EARTH_ROTATION_RAD_S, doc="about the polar axis [rad/s] (instead of rotating)"),
    "file": Key(String(what="the path of a JSBSim <planet> file"),
                doc="a JSBSim <planet> file, loaded as it is (relative to the scenario file); only gravity goes with it"),
}, at_most_one=(("shape", "radius_ft", "semimajor_axis_ft"), ("radius_ft", "semiminor_axis_ft"),
                ("rotating", "rotation_rate_rad_s")))
_PLANET_AXES = ("radius_ft", "semimajor_axis_ft", "semiminor_axis_ft")
_WIND_COLUMNS = ("north_fps", "east_fps", "down_fps")
_WIND_PROFILE_KEYS = Table("[atmosphere.wind_profile]", {
    "altitude_ft": Key(ArrayOf(Number(), min_items=1, what="at least one altitude [ft]"), True),
    **{key: Key(ArrayOf(Number())) for key in _WIND_COLUMNS},
}, extra={"anyOf": [{"required": [key]} for key in _WIND_COLUMNS]})
_ATMOSPHERE_KEYS = Table("[atmosphere]", {
    "model": Key(Choice(ATMOSPHERE_MODELS), default="jsbsim"),
    "wind_ned_fps": Key(ArrayOf(_VECTOR, 3, what="[north, east, down]: the wind's velocity towards them [ft/s]")),
    "wind_profile": Key(_WIND_PROFILE_KEYS),
}, at_most_one=(("wind_ned_fps", "wind_profile"),))
_LOG_KEYS = Table("[log]", {
    "rate_hz": Key(Number(low=0.0, low_open=True), doc="logging rate, dividing scenario.rate_hz [Hz]"),
    "signals": Key(ArrayOf(PROPERTY_NAME), doc="exactly these signals"),
    "add": Key(ArrayOf(PROPERTY_NAME), doc="signals appended to the default list"),
}, at_most_one=(("signals", "add"),))
_STOP_KEYS = Table("[stop]", {
    "ground_contact": Key(Boolean(), default=True),
    "alpha_range_deg": Key(ArrayOf(Number(), 2, what="[low, high] in degrees, low < high")),
    "divergence": Key(Boolean(), default=True),
    "max_rate_rad_s": Key(Number(low=0.0, low_open=True), default=10.0),
    "structure_contact": Key(Boolean(), default=True),
    "after_stores_impact_s": Key(Number(low=0.0)),
    "max_touchdown_sink_fps": Key(Number(low=0.0, low_open=True), default=10.0),
})
FIELD_PERFORMANCE_KINDS = ("takeoff", "landing")
_FIELD_PERFORMANCE_KEYS = Table("[field_performance]", {
    "kind": Key(Choice(FIELD_PERFORMANCE_KINDS), True),
    "cl_max": Key(Number(low=0.0, low_open=True)),
    "obstacle_heights_ft": Key(ArrayOf(Number(low=0.0, low_open=True), min_items=1,
                                       what="positive heights in ft (a landing takes exactly one, e.g. [50.0])")),
    "brake_release_event": Key(String(), doc="the event that releases the brakes (takeoff)"),
}, variants=("kind", {
    "takeoff": Variant(("kind", "cl_max", "obstacle_heights_ft", "brake_release_event")),
    "landing": Variant(("kind", "cl_max", "obstacle_heights_ft"),
                       kinds={"obstacle_heights_ft": ArrayOf(Number(low=0.0, low_open=True), 1)}),
}))
_EVENT_KEYS = Table("[[events]]", {
    "name": Key(String(), True),
    "at_s": Key(Number(low=0.0), doc="when, from the start [s] (at most scenario.duration_s)"),
    "when": Key(_CONDITION, doc="or when a condition first holds"),
    "set": Key(_PROPERTY_VALUES),
    "start_inputs": Key(_NAMES),
    "start_controllers": Key(_NAMES),
    "stop_controllers": Key(_NAMES),
    "release_stores": Key(_NAMES),
    "end_run": Key(Boolean(), default=False),
    "set_trimmed": Key(MapOf(Anything('"SIGNAL" or { property = "SIGNAL", add = number }'), _PROPERTY_RE.pattern,
                             'a table of property = "signal" or { property = "signal", add = number }'),
                       doc="properties set to a signal's value at the trimmed state (plus add)"),
}, exactly_one=(("at_s", "when"),))
_TRIMMED_KEYS = Table("a trimmed value", {
    "property": Key(PROPERTY_NAME, True, doc="the signal whose trimmed value is taken"),
    "add": Key(Number(), default=0.0, doc="added to it, in its unit"),
})
_CONTROLLER_COMMON_KEYS = ("name", "kind", "start_s", "start_on", "gains")
_CONTROLLER_KEYS = Table("[[controllers]]", {
    "name": Key(String(), doc="the controller's name (default <kind>-<index>)"),
    "kind": Key(Choice(CONTROLLER_KINDS), True, doc="the pilot model; it decides the gains"),
    "start_s": Key(Number(low=0.0)),
    "start_on": Key(String()),
    "target": Key(Number(), doc="the held value, in the kind's unit (default: the value at the start)"),
    "gains": Key(MapOf(Number(low=0.0), what="a table of gain = number")),
}, at_most_one=(("start_s", "start_on"),), common=_CONTROLLER_COMMON_KEYS, variants=("kind", {
    kind: Variant(("target",) if TARGET_UNITS[kind] else (), kinds={"gains": Table(
        f"the gains of kind {kind!r}", {gain: Key(Number(low=0.0), default=value) for gain, value in gains.items()})})
    for kind, gains in DEFAULT_GAINS.items()}))
_STORE_TARGET_KEYS = Table("[stores.target]", {
    "distance_m": Key(Number(low=0.0, low_open=True), True),
    "speed_m_s": Key(Number(), default=0.0),
})
_STORE_KEYS = Table("[[stores]]", {
    "name": Key(FOLDER_NAME, True),
    "model": Key(String(), True),
    "station": Key(String(), True),
    "aerodynamics": Key(Boolean(), default=True),
    "target": Key(_STORE_TARGET_KEYS),
})
_INPUT_COMMON_KEYS = ("name", "channel", "property", "shape", "start_s", "start_on")
# Keys each shape takes besides the common ones (the amplitude pair counts as one choice).
_SHAPE_KEYS = {
    "pulse": ("duration_s", "amplitude_deg", "amplitude_norm"),
    "step": ("duration_s", "amplitude_deg", "amplitude_norm"),
    "doublet": ("duration_s", "amplitude_deg", "amplitude_norm"),
    "3211": ("duration_s", "amplitude_deg", "amplitude_norm"),
    "ramp": ("duration_s", "amplitude_deg", "amplitude_norm"),
    "sine": ("duration_s", "amplitude_deg", "amplitude_norm", "frequency_hz"),
    "chirp": ("duration_s", "amplitude_deg", "amplitude_norm", "start_frequency_hz", "end_frequency_hz"),
    "piecewise": ("times_s", "values_deg", "values_norm"),
}
_INPUT_KINDS = {
    "name": Key(String(), doc="the input's name (default <channel or property>-<shape>-<index>)"),
    "channel": Key(Choice(tuple(CHANNEL_TARGETS)), doc="the pilot command it adds to (or property)"),
    "property": Key(PROPERTY_NAME, doc="the JSBSim property it adds to (or channel)"),
    "shape": Key(Choice(SHAPES), doc="the input's shape; it decides the other keys"),
    "start_s": Key(Number(low=0.0), doc="when it starts [s] (at most scenario.duration_s)"),
    "start_on": Key(String(), doc="the event that starts it"),
    "duration_s": Key(Number(low=0.0, low_open=True), doc="how long [s] (a step: inf, or absent, holds to the end)"),
    "amplitude_deg": Key(Number(), doc="surface channels only"),
    "amplitude_norm": Key(Number()),
    "frequency_hz": Key(Number(low=0.0, low_open=True), doc="below half scenario.rate_hz"),
    "start_frequency_hz": Key(Number(low=0.0, low_open=True), doc="below half scenario.rate_hz"),
    "end_frequency_hz": Key(Number(low=0.0, low_open=True), doc="below half scenario.rate_hz"),
    "times_s": Key(ArrayOf(Number(low=0.0), min_items=1, what="at least one breakpoint time [s], increasing")),
    "values_deg": Key(ArrayOf(Number())),
    "values_norm": Key(ArrayOf(Number())),
}
_STEP_DURATION = Number(low=0.0, low_open=True, allow_inf=True)  # a step holds to the end without one


def _shape_variant(shape: str) -> Variant:
    keys = _SHAPE_KEYS[shape]
    if shape == "piecewise":
        return Variant(keys, ("times_s",), (("values_deg", "values_norm"),))
    required = tuple(k for k in keys if k not in ("amplitude_deg", "amplitude_norm") and
                     not (shape == "step" and k == "duration_s"))
    return Variant(keys, required, (("amplitude_deg", "amplitude_norm"),),
                   kinds={"duration_s": _STEP_DURATION} if shape == "step" else {})


_INPUT_KEYS = Table("[[inputs]]", {key: _INPUT_KINDS[key] for key in
                                   dict.fromkeys(_INPUT_COMMON_KEYS + sum(_SHAPE_KEYS.values(), ()))},
                    exactly_one=(("channel", "property"),), at_most_one=(("start_s", "start_on"),),
                    common=_INPUT_COMMON_KEYS, variants=("shape", {s: _shape_variant(s) for s in SHAPES}),
                    extra={"required": ["shape"]})
SCENARIO_FILE = Table("the scenario file", {
    "scenario": Key(_SCENARIO_KEYS, True), "initial": Key(_INITIAL_KEYS, True), "log": Key(_LOG_KEYS),
    "inputs": Key(ArrayOf(_INPUT_KEYS)), "events": Key(ArrayOf(_EVENT_KEYS)),
    "controllers": Key(ArrayOf(_CONTROLLER_KEYS)), "stop": Key(_STOP_KEYS),
    "field_performance": Key(_FIELD_PERFORMANCE_KEYS), "stores": Key(ArrayOf(_STORE_KEYS)),
    "planet": Key(_PLANET_KEYS), "atmosphere": Key(_ATMOSPHERE_KEYS),
})
_TOP_KEYS = SCENARIO_FILE


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path
        The scenario's TOML file.

    Raises
    ------
    ScenarioError
        The file cannot be read, is not TOML, or has an unknown, missing, ill-typed or
        inconsistent key; the message names the file, the key path, the value and what was expected.
    """
    text, data = read_toml(path, ScenarioError, "scenario file")
    return _Parser(str(path)).scenario(data, text, Path(path))


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    """Validate a scenario given as TOML text; ``source`` names it in error messages.

    Raises
    ------
    ScenarioError
        As :func:`load_scenario`.
    """
    if not isinstance(text, str):
        raise ScenarioError(f"{source}: expected the scenario as text, got {type(text).__name__}")
    return _Parser(source).scenario(parse_toml(text, source, ScenarioError), text, None)


class _Parser(Reader):
    """Reads the TOML data of one scenario; every check raises ScenarioError naming ``source``."""

    def __init__(self, source: str) -> None:
        super().__init__(source, ScenarioError)

    # -- scenario-specific values --------------------------------------------------------------

    def property_name(self, value: Any, where: str) -> str:
        if not isinstance(value, str):
            raise self.bad_value(where, value, "is not a string", "a JSBSim property name")
        if not _PROPERTY_RE.fullmatch(value):
            raise self.bad_value(where, value, "is not a property name",
                                 "a JSBSim property name such as 'fcs/elevator-cmd-norm' or 'propulsion/engine[1]/thrust-lbs'")
        return value

    def property_names(self, table: Mapping[str, Any], key: str, where: str) -> tuple[str, ...]:
        items = self.array(table, key, where)
        where = key_path(where, key)
        return tuple(self.property_name(item, f"{where}[{i}]") for i, item in enumerate(items))

    def property_values(self, table: Mapping[str, Any], key: str, where: str) -> Mapping[str, float]:
        if key not in table:
            return MappingProxyType({})
        where = key_path(where, key)
        value = self.mapping(table[key], where, 'a table of property = number, e.g. { "ic/phi-deg" = 0.0 }')
        result = {}
        for prop, number in value.items():
            item_where = key_path(where, prop)
            self.property_name(prop, item_where)
            result[prop] = self.as_number(number, item_where)
        return MappingProxyType(result)

    # -- sections ------------------------------------------------------------------------------

    def scenario(self, data: dict[str, Any], text: str, source_path: Path | None) -> Scenario:
        self.table(data, "", _TOP_KEYS, "the scenario file")
        head = self.table(data["scenario"], "scenario", _SCENARIO_KEYS, "[scenario]")
        name = self.folder_name(head, "name", "scenario")  # the run directory's and the reference's name
        description = self.read(head, "description", "scenario", _SCENARIO_KEYS)
        aircraft = self.read(head, "aircraft", "scenario", _SCENARIO_KEYS)
        duration_s = self.read(head, "duration_s", "scenario", _SCENARIO_KEYS)
        rate_hz = self.read(head, "rate_hz", "scenario", _SCENARIO_KEYS)
        self.within(MAX_STEPS, duration_s * rate_hz, "scenario.duration_s", duration_s,
                    f"duration_s x rate_hz at most {MAX_STEPS.value():g}")
        integrators = self.integrators(head)
        trim = TrimMode(self.read(head, "trim", "scenario", _SCENARIO_KEYS))
        baseline_run = self.read(head, "baseline_run", "scenario", _SCENARIO_KEYS)

        initial = self.initial(data["initial"])
        if initial.refine_with and trim is not TrimMode.LEVEL_OVER_EARTH:
            raise self.fail("initial.refine_with", f'expected it only with scenario.trim = "level-over-earth" (trim is {trim.value!r})')
        for key, given in (("velocity_ned_fps", initial.velocity_ned_fps), ("body_rates_deg_s", initial.body_rates_deg_s)):
            if given is not None and trim != TrimMode.NONE:
                raise self.fail(f"initial.{key}", f"a state given directly is flown as given (a trim would replace it); "
                                                  f"expected scenario.trim = 'none', not {trim.value!r}")
        log = self.log(data.get("log", {}), rate_hz, duration_s)
        inputs = [self.input_signal(item, i, duration_s, rate_hz)
                  for i, item in enumerate(self.array(data, "inputs", ""))]
        events = [self.event(item, i, duration_s) for i, item in enumerate(self.array(data, "events", ""))]
        controllers = [self.controller(item, i, duration_s)
                       for i, item in enumerate(self.array(data, "controllers", ""))]
        stop = self.stop(data.get("stop", {}))
        self.unique_names(events, "events")
        inputs_t, events_t = self.link_starts(inputs, events, "input", self.never_started)
        controllers_t, events_t = self.link_starts(controllers, list(events_t), "controller",
                                                   lambda c, where: dataclasses.replace(c, start_s=0.0))  # from the trim
        controller_index = {c.name: i for i, c in enumerate(controllers_t)}
        self.listed_by_events(events_t, "stop_controllers", controller_index, "controller", "")
        self.check_writers(inputs_t, events_t, controllers_t)
        stores = [self.store(item, i) for i, item in enumerate(self.array(data, "stores", ""))]
        stores_t = self.link_stores(stores, events_t)
        if stop.after_stores_impact_s is not None and not stores_t:
            raise self.fail("stop.after_stores_impact_s", "the scenario has no [[stores]]; expected it only with stores")
        field_performance = None
        if "field_performance" in data:
            field_performance = self.field_performance(data["field_performance"], events_t)
        planet = self.planet(data["planet"], source_path) if "planet" in data else Planet()
        atmosphere = self.atmosphere(data["atmosphere"]) if "atmosphere" in data else None
        if atmosphere is not None:
            self.check_wind_state(atmosphere, initial)
        return Scenario(
            name=name, description=description, aircraft=aircraft, duration_s=duration_s,
            planet=planet, atmosphere=atmosphere,
            rate_hz=rate_hz, integrators=integrators, initial=initial, trim=trim, log=log,
            inputs=inputs_t, events=events_t, controllers=controllers_t, stores=stores_t, stop=stop,
            source_path=source_path, source_text=text,
            baseline_run=baseline_run, field_performance=field_performance,
        )

    def integrators(self, head: Mapping[str, Any]) -> Mapping[str, str]:
        if "integrators" not in head:
            return DEFAULT_INTEGRATORS
        where = "scenario.integrators"
        spec = _SCENARIO_KEYS.keys["integrators"].kind
        given = self.table(head["integrators"], where, spec, "scenario.integrators")
        result = dict(DEFAULT_INTEGRATORS)
        for key in given:
            result[key] = self.read(given, key, where, spec)
        return MappingProxyType(result)

    def initial(self, value: Any) -> InitialCondition:
        where = "initial"
        table = self.table(value, where, _INITIAL_KEYS, "[initial]")
        speed_key = self.exactly_one(table, _SPEED_KEYS, where)
        mach = vt_fps = velocity_ned = None
        if speed_key == "velocity_ned_fps":
            velocity_ned = self.numbers(table[speed_key], f"{where}.{speed_key}", 3,
                                        "[north, east, down] velocity relative to the Earth [ft/s]")
            if "gamma_deg" in table:
                raise self.fail(f"{where}.gamma_deg", "the flight path follows from velocity_ned_fps; expected "
                                                      "gamma_deg only with mach, airspeed_kts or vt_fps")
        else:
            speed = self.read(table, speed_key, where, _INITIAL_KEYS)
            mach = speed if speed_key == "mach" else None
            vt_fps = {"mach": None, "airspeed_kts": speed * KTS_TO_FPS, "vt_fps": speed}[speed_key]
            for key in ("pitch_deg", "roll_deg"):
                if key in table:
                    raise self.fail(f"{where}.{key}", "the attitude follows from the trim with an airspeed; expected "
                                                      f"{key} only with velocity_ned_fps")
        rates = None
        if "body_rates_deg_s" in table:
            rates = self.numbers(table["body_rates_deg_s"], f"{where}.body_rates_deg_s", 3, "[p, q, r] [deg/s]")
        elif "body_rates_frame" in table:
            raise self.fail(f"{where}.body_rates_frame", "expected it only with body_rates_deg_s")
        return InitialCondition(
            altitude_ft=self.read(table, "altitude_ft", where, _INITIAL_KEYS),
            mach=mach,
            vt_fps=vt_fps,
            **{key: self.read(table, key, where, _INITIAL_KEYS) for key in (
                "heading_deg", "gamma_deg", "latitude_deg", "longitude_deg", "cg_shift_x_in", "mass_scale",
                "thrust_scale")},
            properties=self.property_values(table, "properties", where),
            refine_with=self.property_values(table, "refine_with", where),
            velocity_ned_fps=velocity_ned,
            pitch_deg=self.read(table, "pitch_deg", where, _INITIAL_KEYS),
            roll_deg=self.read(table, "roll_deg", where, _INITIAL_KEYS),
            body_rates_deg_s=rates,
            body_rates_frame=self.read(table, "body_rates_frame", where, _INITIAL_KEYS),
        )

    def planet(self, value: Any, source_path: Path | None) -> Planet:
        where = "planet"
        table = self.table(value, where, _PLANET_KEYS, "[planet]")
        gravity = self.read(table, "gravity", where, _PLANET_KEYS)
        if "file" in table:
            return self.planet_file(table, gravity, source_path)
        axes = [key for key in _PLANET_AXES if key in table]
        if "shape" in table and axes:
            raise self.fail(where, f"give shape (a named planet) or {', '.join(axes)} (its size), not both")
        if "radius_ft" in table and len(axes) > 1:
            raise self.fail(where, "give radius_ft (a sphere) or semimajor_axis_ft and semiminor_axis_ft, not both")
        if len(axes) == 1 and axes[0] != "radius_ft":
            raise self.fail(key_path(where, axes[0]), "expected semimajor_axis_ft and semiminor_axis_ft together "
                                                     "(or radius_ft for a sphere)")
        if "rotating" in table and "rotation_rate_rad_s" in table:
            raise self.fail(where, "give rotating or rotation_rate_rad_s, not both")
        shape = self.read(table, "shape", where, _PLANET_KEYS)
        a = self.read(table, "semimajor_axis_ft", where, _PLANET_KEYS)
        b = self.read(table, "semiminor_axis_ft", where, _PLANET_KEYS, a if shape == "sphere" else WGS84_SEMIMINOR_FT)
        if "radius_ft" in table:
            a = b = self.read(table, "radius_ft", where, _PLANET_KEYS)
        rotating = self.read(table, "rotating", where, _PLANET_KEYS)
        planet = Planet(
            semimajor_axis_ft=a, semiminor_axis_ft=b,
            gm_ft3_s2=self.read(table, "gm_ft3_s2", where, _PLANET_KEYS),
            j2=self.read(table, "j2", where, _PLANET_KEYS),
            rotation_rate_rad_s=self.read(table, "rotation_rate_rad_s", where, _PLANET_KEYS,
                                          EARTH_ROTATION_RAD_S if rotating else 0.0),
            gravity=gravity, source=SCENARIO_PLANET)
        return self.physical_planet(planet, where, "radius_ft" in table)

    def planet_file(self, table: Mapping[str, Any], gravity: str, source_path: Path | None) -> Planet:
        """``[planet] file``: a JSBSim planet file, loaded as it is; its values read for the record."""
        where = key_path("planet", "file")
        others = [key for key in table if key not in ("file", "gravity")]
        if others:
            raise self.fail("planet", f"give file (a JSBSim planet file) or {', '.join(others)}, not both "
                                      f"(gravity goes with either)")
        name = self.read(table, "file", "planet", _PLANET_KEYS)
        path = Path(name) if Path(name).is_absolute() or source_path is None else source_path.parent / name
        if not path.is_file():
            raise self.bad_value(where, name, f"is not a file ({path})", "the path of a JSBSim <planet> file, "
                                 "absolute or relative to the scenario file")
        try:
            values = read_planet_file(path)
        except PlanetFileError as exc:
            raise self.fail(where, str(exc)) from None
        planet = Planet(**values, gravity=gravity, source=str(path.resolve()))
        return self.physical_planet(planet, where)

    def physical_planet(self, planet: Planet, where: str, radius_given: bool = False) -> Planet:
        """``planet`` when it is physical (:func:`planet_problem`), else the error naming the key (or the file)."""
        problem = planet_problem(planet.semimajor_axis_ft, planet.semiminor_axis_ft, planet.gm_ft3_s2, planet.j2,
                                 planet.rotation_rate_rad_s)
        if problem is None:
            return planet
        name, message = problem
        if planet.source == SCENARIO_PLANET:
            key = "radius_ft" if radius_given and name.endswith("axis_ft") else name
            raise self.fail(key_path(where, key), f"value {message}")
        raise self.fail(where, f"{planet.source}: {name} {message}")

    def atmosphere(self, value: Any) -> Atmosphere:
        where = "atmosphere"
        table = self.table(value, where, _ATMOSPHERE_KEYS, "[atmosphere]")
        if "wind_ned_fps" in table and "wind_profile" in table:
            raise self.fail(where, "give wind_ned_fps (constant) or wind_profile (by altitude), not both")
        wind = (0.0, 0.0, 0.0)
        if "wind_ned_fps" in table:
            wind = self.numbers(table["wind_ned_fps"], f"{where}.wind_ned_fps", 3,
                                "[north, east, down]: the wind's velocity towards them [ft/s]")
        profile = self.wind_profile(table["wind_profile"]) if "wind_profile" in table else None
        return Atmosphere(model=self.read(table, "model", where, _ATMOSPHERE_KEYS),
                          wind_ned_fps=wind, wind_profile=profile)

    def check_wind_state(self, atmosphere: Atmosphere, initial: InitialCondition) -> None:
        """A wind needs the state as a velocity relative to the Earth, flown untrimmed: JSBSim's trim
        re-runs its initial condition, which resets the wind, and its initial wind changes what an
        airspeed means."""
        key = "wind_profile" if atmosphere.wind_profile is not None else "wind_ned_fps"
        if atmosphere.wind_profile is None and not any(atmosphere.wind_ned_fps):
            return
        if initial.velocity_ned_fps is None:
            raise self.fail(f"atmosphere.{key}", "a wind needs initial.velocity_ned_fps (and so scenario.trim = "
                                                 "'none'): JSBSim's trim and airspeed initial conditions do not keep it")

    def wind_profile(self, value: Any) -> WindProfile:
        where = "atmosphere.wind_profile"
        table = self.table(value, where, _WIND_PROFILE_KEYS, "[atmosphere.wind_profile]")
        heights = self.array(table, "altitude_ft", where)
        if not heights:
            raise self.bad_value(f"{where}.altitude_ft", heights, "is empty", "at least one altitude [ft]")
        altitude_ft = tuple(self.as_number(h, f"{where}.altitude_ft[{i}]") for i, h in enumerate(heights))
        for i in range(1, len(altitude_ft)):
            if not altitude_ft[i] > altitude_ft[i - 1]:
                raise self.bad_value(f"{where}.altitude_ft[{i}]", heights[i],
                                     f"is not above altitude_ft[{i - 1}] = {altitude_ft[i - 1]:g}",
                                     "strictly increasing altitudes")
        if not any(key in table for key in ("north_fps", "east_fps", "down_fps")):
            raise self.fail(where, "missing key: give at least one of north_fps, east_fps, down_fps")
        columns = {}
        for key in ("north_fps", "east_fps", "down_fps"):
            if key not in table:
                columns[key] = (0.0,) * len(altitude_ft)
                continue
            values = self.array(table, key, where)
            if len(values) != len(altitude_ft):
                raise self.fail(where, f"altitude_ft has {len(altitude_ft)} entries but {key} has {len(values)}; "
                                       "expected the same number")
            columns[key] = tuple(self.as_number(v, f"{where}.{key}[{i}]") for i, v in enumerate(values))
        return WindProfile(altitude_ft=altitude_ft, **columns)

    def log(self, value: Any, integration_rate_hz: float, duration_s: float) -> LogSpec:
        where = "log"
        table = self.table(value, where, _LOG_KEYS, "[log]")
        if "signals" in table and "add" in table:
            raise self.fail(where, "give signals (exactly these) or add (appended to the default list), not both")
        if "rate_hz" in table:
            rate_hz = self.read(table, "rate_hz", where, _LOG_KEYS)
            ratio = integration_rate_hz / rate_hz
            if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-9 * ratio:
                divisors = [integration_rate_hz / n for n in range(1, 9)]
                raise self.bad_value(
                    "log.rate_hz", table["rate_hz"],
                    f"does not divide the integration rate (scenario.rate_hz = {integration_rate_hz:g} Hz)",
                    "scenario.rate_hz / log.rate_hz to be a whole number, e.g. log.rate_hz one of "
                    + ", ".join(f"{d:g}" for d in divisors),
                )
        else:
            # 50 Hz when that divides the integration rate, else the highest lower rate that does.
            rate_hz = integration_rate_hz / math.ceil(integration_rate_hz / DEFAULT_LOG_RATE_HZ - 1e-9)
        self.within(MAX_LOG_SAMPLES, duration_s * rate_hz, "log.rate_hz" if "rate_hz" in table else "scenario.duration_s",
                    table.get("rate_hz", duration_s), f"duration_s x log.rate_hz at most {MAX_LOG_SAMPLES.value():g}")
        return LogSpec(
            rate_hz=rate_hz,
            signals=self.property_names(table, "signals", where),
            extra_signals=self.property_names(table, "add", where),
        )

    def stop(self, value: Any) -> StopConditions:
        where = "stop"
        table = self.table(value, where, _STOP_KEYS, "[stop]")
        alpha_range: tuple[float, float] | None = None
        if "alpha_range_deg" in table:
            pair = table["alpha_range_deg"]
            low, high = self.numbers(pair, "stop.alpha_range_deg", 2, "[low, high] in degrees, low < high")
            if not low < high:
                raise self.bad_value("stop.alpha_range_deg", pair, "is not increasing", "[low, high] with low < high")
            alpha_range = (low, high)
        return StopConditions(
            alpha_range_deg=alpha_range,
            **{key: self.read(table, key, where, _STOP_KEYS) for key in (
                "ground_contact", "divergence", "max_rate_rad_s", "structure_contact", "max_touchdown_sink_fps",
                "after_stores_impact_s")},
        )

    def field_performance(self, value: Any, events: tuple[Event, ...]) -> FieldPerformance:
        where = "field_performance"
        table = self.table(value, where, _FIELD_PERFORMANCE_KEYS, "[field_performance]")
        kind = self.read(table, "kind", where, _FIELD_PERFORMANCE_KEYS)
        heights = (35.0, 50.0) if kind == "takeoff" else (50.0,)
        if "obstacle_heights_ft" in table:
            given = self.array(table, "obstacle_heights_ft", where)
            heights = tuple(self.as_number(v, f"{where}.obstacle_heights_ft[{i}]") for i, v in enumerate(given))
            if not heights or any(h <= 0 for h in heights) or (kind == "landing" and len(heights) != 1):
                raise self.bad_value(f"{where}.obstacle_heights_ft", given, "is not a valid list of heights",
                                     "positive heights in ft (a landing takes exactly one, e.g. [50.0])")
        release = None
        if "brake_release_event" in table:
            if kind != "takeoff":
                raise self.fail(f"{where}.brake_release_event", "applies to kind 'takeoff' only")
            release = self.read(table, "brake_release_event", where, _FIELD_PERFORMANCE_KEYS)
            names = [e.name for e in events]
            if release not in names:
                raise self.bad_value(f"{where}.brake_release_event", release, "names no event",
                                     f"one of the event names {join_names(names) or '(none defined)'}")
        return FieldPerformance(
            kind=kind, cl_max=self.read(table, "cl_max", where, _FIELD_PERFORMANCE_KEYS),
            obstacle_heights_ft=heights, brake_release_event=release,
        )

    def input_signal(self, value: Any, index: int, scenario_duration_s: float, rate_hz: float) -> InputSignal:
        where = f"inputs[{index}]"
        table = self.table(value, where, _INPUT_KEYS, "[[inputs]]")
        shape = self.read(table, "shape", where, _INPUT_KEYS, MISSING)
        allowed = _INPUT_COMMON_KEYS + _SHAPE_KEYS[shape]
        for key in table:
            if key not in allowed:
                raise self.fail(
                    key_path(where, key),
                    f"key {key!r} (value {show_value(table[key])}) does not apply to shape {shape!r}; "
                    f"keys for {shape}: {', '.join(allowed)}",
                )

        source_key = self.exactly_one(table, ("channel", "property"), where)
        if source_key == "channel":
            channel = self.read(table, "channel", where, _INPUT_KEYS)
            target = CHANNEL_TARGETS[channel]
        else:
            channel = None
            target = self.property_name(table["property"], f"{where}.property")

        start_key = self.exactly_one(table, ("start_s", "start_on"), where, required=False)
        start_s = start_on = None
        if start_key == "start_s":
            start_s = self.read(table, "start_s", where, _INPUT_KEYS, high=scenario_duration_s)
        elif start_key == "start_on":
            start_on = self.read(table, "start_on", where, _INPUT_KEYS)

        if shape == "piecewise":
            unit_key = self.exactly_one(table, ("values_deg", "values_norm"), where)
            unit = unit_key.removeprefix("values_")
            self.check_unit(unit, unit_key, channel, where)
            times_s, values = self.breakpoints(table, unit_key, where)
            amplitude = 0.0
            duration_s = times_s[-1]
            kwargs: dict[str, Any] = {"times_s": times_s, "values": values}
        else:
            unit_key = self.exactly_one(table, ("amplitude_deg", "amplitude_norm"), where)
            unit = unit_key.removeprefix("amplitude_")
            self.check_unit(unit, unit_key, channel, where)
            amplitude = self.read(table, unit_key, where, _INPUT_KEYS)
            if shape == "step":
                duration_s = self.read(table, "duration_s", where, _INPUT_KEYS, math.inf, allow_inf=True)
            else:
                duration_s = self.read(table, "duration_s", where, _INPUT_KEYS, MISSING)
            kwargs = {}
            nyquist = rate_hz / 2.0
            for key in ("frequency_hz", "start_frequency_hz", "end_frequency_hz"):
                if key in _SHAPE_KEYS[shape]:
                    frequency = self.read(table, key, where, _INPUT_KEYS, MISSING)
                    if frequency >= nyquist:
                        raise self.bad_value(
                            key_path(where, key), table[key],
                            f"is not below half the integration rate (scenario.rate_hz = {rate_hz:g} Hz)",
                            f"a frequency < {nyquist:g} Hz",
                        )
                    kwargs[key] = frequency

        name = self.read(table, "name", where, _INPUT_KEYS, f"{channel or target}-{shape}-{index}")
        return InputSignal(
            name=name, target=target, channel=channel, shape=shape, amplitude=amplitude, unit=unit,
            start_s=start_s, start_on=start_on, duration_s=duration_s, **kwargs,
        )

    def check_unit(self, unit: str, key: str, channel: str | None, where: str) -> None:
        if unit == "deg" and channel not in SURFACE_CHANNELS:
            what = f"channel {channel!r}" if channel else "a raw property"
            raise self.fail(
                key_path(where, key),
                f"degrees are only for the {', '.join(SURFACE_CHANNELS)} channels, not {what}; "
                f"use {key.replace('_deg', '_norm')} (the command's own unit)",
            )

    def breakpoints(self, table: Mapping[str, Any], values_key: str, where: str
                    ) -> tuple[tuple[float, ...], tuple[float, ...]]:
        if "times_s" not in table:
            raise self.fail(key_path(where, "times_s"), "missing required key 'times_s' for shape 'piecewise'")
        times = self.array(table, "times_s", where)
        values = self.array(table, values_key, where)
        times_where, values_where = key_path(where, "times_s"), key_path(where, values_key)
        if not times:
            raise self.bad_value(times_where, times, "is empty", "at least one breakpoint time [s]")
        if len(times) != len(values):
            raise self.fail(
                where,
                f"times_s has {len(times)} entries but {values_key} has {len(values)}; expected the same number",
            )
        times_s = tuple(self.as_number(t, f"{times_where}[{i}]", low=0.0) for i, t in enumerate(times))
        for i in range(1, len(times_s)):
            if not times_s[i] > times_s[i - 1]:
                raise self.bad_value(
                    f"{times_where}[{i}]", times[i], f"is not after times_s[{i - 1}] = {times_s[i - 1]:g}",
                    "strictly increasing times",
                )
        return times_s, tuple(self.as_number(v, f"{values_where}[{i}]") for i, v in enumerate(values))

    def event(self, value: Any, index: int, scenario_duration_s: float) -> Event:
        where = f"events[{index}]"
        table = self.table(value, where, _EVENT_KEYS, "[[events]]")
        name = self.read(table, "name", where, _EVENT_KEYS)
        trigger = self.exactly_one(table, ("at_s", "when"), where)
        at_s = when = None
        if trigger == "at_s":
            at_s = self.read(table, "at_s", where, _EVENT_KEYS, high=scenario_duration_s)
        else:
            when = self.condition(table["when"], f"{where}.when")
        starts = {key: self.strings(table, key, where, f"the name of {what}")
                  for key, what in (("start_inputs", "an input"), ("start_controllers", "a controller"),
                                    ("stop_controllers", "a controller"), ("release_stores", "a store"))}
        return Event(
            name=name, at_s=at_s, when=when,
            set_properties=self.property_values(table, "set", where),
            start_inputs=starts["start_inputs"],
            end_run=self.read(table, "end_run", where, _EVENT_KEYS),
            start_controllers=starts["start_controllers"],
            stop_controllers=starts["stop_controllers"],
            release_stores=starts["release_stores"],
            set_trimmed=self.trimmed_values(table, where),
        )

    def trimmed_values(self, table: Mapping[str, Any], where: str) -> Mapping[str, TrimmedValue]:
        """``set_trimmed``: property = "SIGNAL" or { property = "SIGNAL", add = number } (the trimmed value)."""
        if "set_trimmed" not in table:
            return MappingProxyType({})
        where = key_path(where, "set_trimmed")
        value = self.mapping(table["set_trimmed"], where, 'a table of property = "signal" or '
                             '{ property = "signal", add = number }, e.g. { "ap/airspeed-cmd-kts" = "velocities/ve-kts" }')
        result = {}
        for prop, source in value.items():
            item_where = key_path(where, prop)
            self.property_name(prop, item_where)
            if isinstance(source, dict):
                entry = self.table(source, item_where, _TRIMMED_KEYS, "a trimmed value")
                source_name = self.property_name(entry["property"], key_path(item_where, "property"))
                result[prop] = TrimmedValue(source_name, self.read(entry, "add", item_where, _TRIMMED_KEYS))
            else:
                result[prop] = TrimmedValue(self.property_name(source, item_where))
        return MappingProxyType(result)

    def controller(self, value: Any, index: int, scenario_duration_s: float) -> Controller:
        where = f"controllers[{index}]"
        table = self.table(value, where, _CONTROLLER_KEYS, "[[controllers]]")
        kind = self.read(table, "kind", where, _CONTROLLER_KEYS)
        start_key = self.exactly_one(table, ("start_s", "start_on"), where, required=False)
        start_s = start_on = None  # neither: link_starts makes it 0 unless an event starts it
        if start_key == "start_s":
            start_s = self.read(table, "start_s", where, _CONTROLLER_KEYS, high=scenario_duration_s)
        elif start_key == "start_on":
            start_on = self.read(table, "start_on", where, _CONTROLLER_KEYS)
        target = self.read(table, "target", where, _CONTROLLER_KEYS)
        if target is not None and not TARGET_UNITS[kind]:
            raise self.fail(f"{where}.target", f"kind {kind!r} takes no target (its path is set by its gains)")
        defaults = DEFAULT_GAINS[kind]
        gains = dict(defaults)
        if "gains" in table:
            spec = _CONTROLLER_KEYS.variants[1][kind].kinds["gains"]
            given = self.table(table["gains"], f"{where}.gains", spec, spec.label)
            for key in given:
                gains[key] = self.read(given, key, f"{where}.gains", spec, MISSING)
        return Controller(
            name=self.read(table, "name", where, _CONTROLLER_KEYS, f"{kind}-{index}"), kind=kind, command=COMMANDS[kind],
            start_s=start_s, start_on=start_on, target=target, gains=MappingProxyType(gains),
        )

    def store(self, value: Any, index: int) -> Store:
        where = f"stores[{index}]"
        table = self.table(value, where, _STORE_KEYS, "[[stores]]")
        target = None
        if "target" in table:
            target_where = f"{where}.target"
            given = self.table(table["target"], target_where, _STORE_TARGET_KEYS, "[stores.target]")
            target = StoreTarget(distance_m=self.read(given, "distance_m", target_where, _STORE_TARGET_KEYS),
                                 speed_m_s=self.read(given, "speed_m_s", target_where, _STORE_TARGET_KEYS))
        name = self.folder_name(table, "name", where)  # a store's name is a folder name
        return Store(
            name=name, model=self.read(table, "model", where, _STORE_KEYS),
            station=self.read(table, "station", where, _STORE_KEYS),
            aerodynamics=self.read(table, "aerodynamics", where, _STORE_KEYS), target=target,
        )

    def condition(self, value: Any, where: str) -> Condition:
        expected = "'PROPERTY OP NUMBER' with OP one of < <= > >= == !=, e.g. 'position/h-agl-ft < 50'"
        if not isinstance(value, str):
            raise self.bad_value(where, value, "is not a string", expected)
        match = _CONDITION_RE.fullmatch(value)
        if not match:
            raise self.bad_value(where, value, "is not a condition", expected)
        prop = match["property"]
        if not _PROPERTY_RE.fullmatch(prop):
            raise self.bad_value(where, value, f"does not start with a property name ({prop!r} is not one)", expected)
        try:
            number = float(match["value"])
        except ValueError:
            raise self.bad_value(where, value, f"does not end with a number ({match['value']!r} is not one)",
                                 expected) from None
        if not math.isfinite(number):
            raise self.bad_value(where, value, "compares with a number that is not finite", expected)
        return Condition(property=prop, operator=match["operator"], value=number, text=value)

    # -- cross-checks --------------------------------------------------------------------------

    def link_starts(self, items: list[Any], events: list[Event], kind: str, never: Callable[[Any, str], Any]
                    ) -> tuple[tuple[Any, ...], tuple[Event, ...]]:
        """Who starts each input or controller (``kind``): its start_s, its start_on, or an event's
        ``start_<kind>s``, one of them; fills start_on and the events' lists so both sides agree.

        ``never(item, where)`` gives the item for one that none of them starts (or raises).
        """
        key = f"start_{kind}s"
        started_by = self.listed_by_events(events, key, self.unique_names(items, f"{kind}s"), kind, "started")
        event_names = [e.name for e in events]
        linked = []
        for i, item in enumerate(items):
            where = f"{kind}s[{i}]"
            by_event = started_by.get(item.name)
            if item.start_on is not None:
                if item.start_on not in event_names:
                    raise self.bad_value(f"{where}.start_on", item.start_on, "names no event",
                                         f"one of the event names {join_names(event_names) or '(none defined)'}")
                if by_event is not None and by_event != item.start_on:
                    raise self.bad_value(f"{where}.start_on", item.start_on,
                                         f"disagrees with event {by_event!r}, whose {key} lists {item.name!r}",
                                         f"one event starting each {kind}")
            elif item.start_s is not None:
                if by_event is not None:
                    raise self.bad_value(f"{where}.start_s", item.start_s,
                                         f"conflicts with event {by_event!r}, whose {key} lists {item.name!r}",
                                         "start_s or an event, not both")
            elif by_event is not None:
                item = dataclasses.replace(item, start_on=by_event)
            else:
                item = never(item, where)
            linked.append(item)
        linked_events = tuple(dataclasses.replace(event, **{key: tuple(x.name for x in linked if x.start_on == event.name)})
                              for event in events)
        return tuple(linked), linked_events

    def listed_by_events(self, events: Iterable[Event], key: str, index: Mapping[str, int], kind: str, verb: str,
                         refuse: Callable[[str], tuple[str, str] | None] | None = None) -> dict[str, str]:
        """Name -> event for the names the events list under ``key``: each one of ``index`` (the
        names of that ``kind``), listed by one event at most; ``refuse(name)`` may give a
        (problem, expected) pair that rejects it."""
        listed: dict[str, str] = {}
        for e, event in enumerate(events):
            for i, name in enumerate(getattr(event, key)):
                where = f"events[{e}].{key}[{i}]"
                if name not in index:
                    raise self.bad_value(where, name, f"names no {kind}",
                                         f"one of the {kind} names {join_names(index) or '(none defined)'}")
                if name in listed and verb:
                    raise self.bad_value(where, name, f"is already {verb} by event {listed[name]!r}",
                                         f"each {kind} {verb} by at most one event")
                problem = refuse(name) if refuse else None
                if problem:
                    raise self.bad_value(where, name, *problem)
                listed[name] = event.name
        return listed

    def check_writers(self, inputs: tuple[InputSignal, ...], events: tuple[Event, ...],
                      controllers: tuple[Controller, ...]) -> None:
        """A controller owns its command: no other controller, input or event may write it."""
        writers: dict[str, str] = {}
        for i, controller in enumerate(controllers):
            where = f"controllers[{i}].kind"
            if controller.command in writers:
                raise self.bad_value(where, controller.kind,
                                     f"writes {controller.command!r}, as {writers[controller.command]} does",
                                     "one controller per command (altitude-hold and pitch-attitude-hold both "
                                     "drive the elevator)")
            writers[controller.command] = f"controllers[{i}] ({controller.name!r})"
        for i, signal in enumerate(inputs):
            if strip_zero_index(signal.target) in writers:
                key = "channel" if signal.channel else "property"
                raise self.bad_value(f"inputs[{i}].{key}", signal.channel or signal.target,
                                     f"targets {signal.target!r}, which {writers[strip_zero_index(signal.target)]} "
                                     "writes", "inputs on commands no controller drives")
        for e, event in enumerate(events):
            stopped = {controllers[[c.name for c in controllers].index(n)].command for n in event.stop_controllers}
            for prop in (*event.set_properties, *event.set_trimmed):
                if strip_zero_index(prop) in writers and strip_zero_index(prop) not in stopped:
                    raise self.fail(f"events[{e}].set.{quote_key(prop)}",
                                    f"property {prop!r} is written by {writers[strip_zero_index(prop)]}; "
                                    "expected events to set properties no controller drives, or to stop the "
                                    "controller that does (stop_controllers)")

    def link_stores(self, stores: list[Store], events: tuple[Event, ...]) -> tuple[Store, ...]:
        """Each store is released by exactly one event or by its target; fill in ``release_on``."""
        index = self.unique_names(stores, "stores")
        released_by = self.listed_by_events(
            events, "release_stores", index, "store", "released",
            lambda name: (f"has a target (stores[{index[name]}].target) that releases it",
                          "a release by an event or by a target, not both") if stores[index[name]].target else None)
        stations: dict[str, int] = {}
        linked = []
        for i, store in enumerate(stores):
            if store.station in stations:
                raise self.bad_value(f"stores[{i}].station", store.station,
                                     f"is also the station of stores[{stations[store.station]}]", "one store per station")
            stations[store.station] = i
            if store.target is None and store.name not in released_by:
                raise self.fail(f"stores[{i}]", f"store {store.name!r} is never released; list it in an event's "
                                                "release_stores or give it a [stores.target]")
            linked.append(dataclasses.replace(store, release_on=released_by.get(store.name)))
        return tuple(linked)

    def never_started(self, signal: InputSignal, where: str) -> InputSignal:
        raise self.fail(where, f"input {signal.name!r} never starts; give start_s, start_on, or list it in an "
                               "event's start_inputs")

    def unique_names(self, items: list[Any], key: str) -> dict[str, int]:
        index: dict[str, int] = {}
        for i, item in enumerate(items):
            if item.name in index:
                raise self.bad_value(f"{key}[{i}].name", item.name, f"is also the name of {key}[{index[item.name]}]",
                                     f"unique names among [[{key}]]")
            index[item.name] = i
        return index


