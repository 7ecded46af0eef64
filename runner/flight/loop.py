"""The step loop: initial condition, trim, inputs, events, controllers and stop conditions, step by step."""

from __future__ import annotations

import math
import operator

from sortie.aircraft import BALLAST_WEIGHT_PROPERTY
from sortie.runner.flight.contacts import Contact, model_contacts
from sortie.runner.flight.controllers import ActiveController
from sortie.runner.flight.fdm import INTEGRATOR_PROPERTIES, AircraftModel, load_planet
from sortie.runner.flight.inputs import input_offset
from sortie.runner.flight.trim import (
    THRUST_SCALE_PROPERTY,
    initialize_with_engines,
    trim_fdm,
)
from sortie.runner.record.interrupts import check_interrupt
from sortie.runner.record.run_record import EventRecord
from sortie.runner.scenario.model import (
    INTEGRATOR_CODES,
    TRIM_COMMANDS,
    InputSignal,
    Scenario,
    WindProfile,
)
from sortie.units import FT, LBF


class ScenarioClock:
    """Scenario time: JSBSim's time since the trim (``run_ic`` does not reset JSBSim's clock)."""

    def __init__(self, fdm) -> None:
        self.fdm = fdm
        self.t0 = fdm.get_sim_time()

    def start(self) -> None:
        self.t0 = self.fdm.get_sim_time()

    def time_s(self) -> float:
        return self.fdm.get_sim_time() - self.t0


def fly_scenario(fdm, scenario: Scenario, model: AircraftModel, signals, surface_maps, writer, record, run_dir, clock,
         on_progress, stores=None) -> None:
    apply_initial_condition(fdm, scenario, model)
    if stores is not None:
        stores.load()  # the carrier trims with its stores
    condition = f"the initial condition of {scenario.source_path or scenario.name}"
    record.trim = trim_fdm(fdm, scenario.trim, model.name, condition, scenario.initial.refine_with).to_dict()
    clock.start()  # scenario time counts from the trim
    record.events.append(EventRecord("trim", 0.0, scenario.trim))
    record.write(run_dir)
    if stores is not None:
        stores.start()

    manager = fdm.get_property_manager()
    read_signals = [manager.get_node(name).get_double_value for name in signals]
    monitor = _StopMonitor(scenario, fdm, _model_alpha_range_deg(fdm), model_contacts(model), signals)
    inputs = [_ActiveInput(s, fdm, surface_maps) for s in scenario.inputs]
    by_name = {i.signal.name: i for i in inputs}
    controllers = [ActiveController(c, fdm) for c in scenario.controllers]
    controller_by_name = {c.spec.name: c for c in controllers}
    profile = scenario.atmosphere.wind_profile if scenario.atmosphere is not None else None
    wind = WindByAltitude(profile, fdm) if profile is not None else None
    # the trimmed values events set (set_trimmed), read at scenario time 0
    trimmed = {v.property: fdm[v.property] for e in scenario.events for v in e.set_trimmed.values()}
    timed = sorted((e for e in scenario.events if e.at_s is not None), key=lambda e: e.at_s)
    conditional = [e for e in scenario.events if e.when is not None]

    dt = 1.0 / scenario.rate_hz
    steps = round(scenario.duration_s * scenario.rate_hz)
    log_every = round(scenario.rate_hz / scenario.log.rate_hz)
    progress_every = round(scenario.rate_hz)  # a progress report per simulated second
    next_log, next_progress = 0, progress_every
    run, append = fdm.run, writer.append
    watch_input = getattr(writer, "watch_input", None)  # input markers for a listening sink
    step, stop = 0, ""
    while True:
        t = step * dt
        while timed and t >= timed[0].at_s - 1e-9:
            stop = _fire(timed.pop(0), t, fdm, by_name, record, controller_by_name, trimmed, stores) or stop
        if conditional:
            for event in [e for e in conditional if e.when.evaluate(fdm[e.when.property])]:
                conditional.remove(event)
                stop = _fire(event, t, fdm, by_name, record, controller_by_name, trimmed, stores) or stop
        busy = False
        if stores is not None:  # a falling store is stepped with the carrier: every step is busy
            busy = stores.update(t)
            stop = stop or stores.stop_reason
        for active in inputs:
            if active.live:
                busy = active.apply(t) or busy
                if watch_input is not None:
                    watch_input(active, t)
        for controller in controllers:  # after the inputs: a running controller makes every step busy
            busy = controller.update(t, dt) or busy
        if wind is not None:  # a wind profile follows the altitude at every step
            wind.update()
            busy = True
        if step == next_log:
            row = [t]
            row += [read() for read in read_signals]
            append(row)
            check_interrupt()
            stop = stop or monitor.check(row)
            next_log += log_every
        if stop or step == steps:
            stop = stop or "end time"
            break
        # Stretches with no input changing and no condition to watch, up to the next timed
        # event, input start, progress report or the end, are the hot path: whole log
        # intervals of fdm.run() calls, each followed by its sample and the stop checks.
        quiet_steps = 1
        if not (busy or conditional):
            boundary = min(next_progress, steps)
            if timed:
                boundary = min(boundary, _first_step_at(timed[0].at_s, dt))
            for waiting in (*inputs, *controllers):
                if waiting.start_s is not None and waiting.start_s > t:
                    boundary = min(boundary, _first_step_at(waiting.start_s, dt))
            if step + log_every == next_log:  # just logged: fly and sample whole intervals
                for _ in range((boundary - 1 - step) // log_every):
                    for _ in range(log_every):
                        run()
                    step += log_every
                    row = [step * dt]
                    row += [read() for read in read_signals]
                    append(row)
                    check_interrupt()
                    stop = monitor.check(row)
                    if stop:
                        break
                next_log = step + log_every
                if stop:
                    break
            quiet_steps = max(1, min(boundary, next_log) - step)
        for _ in range(quiet_steps):
            run()
        step += quiet_steps
        if step >= next_progress:
            next_progress += progress_every
            if on_progress is not None:
                on_progress(clock.time_s(), scenario.duration_s)
    record.status = "completed" if stop == "end time" else "stopped"
    record.stop_reason = stop


def _fire(event, t: float, fdm, by_name, record, controller_by_name, trimmed, stores=None) -> str:
    """Carry out an event; return the stop reason it gives ("" if none). ``trimmed``: property ->
    its value at scenario time 0, for ``set_trimmed`` (each value set is noted in the record)."""
    for name in event.stop_controllers:  # first: the event may then set the commands they held
        controller_by_name[name].stop()
    for prop, value in event.set_properties.items():
        fdm[prop] = value
    for prop, source in event.set_trimmed.items():
        fdm[prop] = trimmed[source.property] + source.add
        record.notes.append(f"event {event.name!r} at {t:.6g} s: {prop} = {fdm[prop]!r} (trimmed {source.property} "
                            f"{trimmed[source.property]!r}" + (f" + {source.add!r})" if source.add else ")"))
    for name in event.start_inputs:
        by_name[name].start_s = t
    for name in event.start_controllers:
        controller_by_name[name].start_s = t
    record.events.append(EventRecord(event.name, t, event.when.text if event.when else ""))
    if event.release_stores:
        stores.release(event.release_stores, t, f"event: {event.name}")
    return f"event: {event.name}" if event.end_run else ""


def _first_step_at(time_s: float, dt: float) -> int:
    """The first step whose time reaches ``time_s`` (with the same tolerance as the event check)."""
    return max(0, math.ceil((time_s - 1e-9) / dt - 1e-9))


class _StopMonitor:
    """The scenario's stop conditions, checked at every logged sample.

    The state it needs (alpha, p, q, r, height above ground, airspeed) is taken from the sample
    just logged when the trace has those signals (one C call), else read from JSBSim. Contact
    points are looked at only when the CG is within their reach of the ground.
    """

    _STATE = ("aero/alpha-deg", "velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec",
              "position/h-agl-ft", "velocities/vt-fps")
    MIN_ALPHA_SPEED_FPS = 10.0  # below this airspeed alpha means nothing (a standing aircraft)
    TOUCHDOWN_MARGIN_FT = 20.0  # the wheels are watched from this far above their reach

    def __init__(self, scenario: Scenario, fdm, model_alpha_range_deg, contacts: tuple[Contact, ...] = (),
                 signals: tuple[str, ...] = ()) -> None:
        manager = fdm.get_property_manager()
        stop = self.stop = scenario.stop
        column = {name: i + 1 for i, name in enumerate(signals)}  # row[0] is the time
        if all(name in column for name in self._STATE):
            self.state = operator.itemgetter(*(column[name] for name in self._STATE))
        else:
            reads = [manager.get_node(name).get_double_value for name in self._STATE]
            self.state = lambda row: tuple(read() for read in reads)
        self.alpha_range = stop.alpha_range_deg or model_alpha_range_deg
        self.limit = stop.max_rate_rad_s if stop.divergence else math.inf
        self.watch_cg = stop.ground_contact and scenario.trim != "ground"
        self.theta = manager.get_node("attitude/theta-deg").get_double_value
        self.hdot = manager.get_node("velocities/h-dot-fps").get_double_value
        structure = [c for c in contacts if c.kind == "STRUCTURE"] if stop.structure_contact else []
        wheels = [c for c in contacts if c.kind == "BOGEY"] if stop.ground_contact else []
        self.structure = [(c, manager.get_node(c.wow_property).get_double_value) for c in structure]
        self.wheels = [manager.get_node(c.wow_property).get_double_value for c in wheels]
        self.structure_reach_ft = max((c.reach_ft for c in structure), default=-math.inf) + 1.0
        self.wheel_reach_ft = max((c.reach_ft for c in wheels), default=-math.inf) + self.TOUCHDOWN_MARGIN_FT
        self.ground_reach_ft = max(self.structure_reach_ft, self.wheel_reach_ft, 0.0 if self.watch_cg else -math.inf)
        self.airborne = False  # known airborne at the last sample near the ground (wheels up)
        self.sink_fps = 0.0  # sink rate at the last sample near the ground

    def check(self, row) -> str:
        """The stop reason at the state of ``row`` (the sample just logged), or "" (comparisons
        written so that NaN fails them)."""
        alpha_deg, p, q, r, agl_ft, vt_fps = self.state(row)
        limit = self.limit
        if not (abs(p) <= limit and abs(q) <= limit and abs(r) <= limit and alpha_deg == alpha_deg):
            if self.stop.divergence:
                if math.isnan(alpha_deg) or math.isnan(p + q + r):
                    return "divergence: NaN in the state"
                fastest = max(abs(p), abs(q), abs(r))
                return f"divergence: body rate {fastest:.2f} rad/s > {limit:g} rad/s"
        low_high = self.alpha_range
        if low_high is not None and not low_high[0] <= alpha_deg <= low_high[1] and not (
                vt_fps < self.MIN_ALPHA_SPEED_FPS):
            return f"alpha out of range: {alpha_deg:.2f} deg outside {low_high[0]:g}..{low_high[1]:g} deg"
        if agl_ft <= self.ground_reach_ft:
            return self._near_ground(agl_ft)
        return ""

    def _near_ground(self, agl_ft: float) -> str:
        if self.watch_cg and agl_ft <= 0.0:
            return "ground contact"
        if self.wheels and agl_ft <= self.wheel_reach_ft:
            down = any(wow() for wow in self.wheels)
            sink_fps = max(self.sink_fps, -self.hdot())
            if down and self.airborne and sink_fps > self.stop.max_touchdown_sink_fps:
                return (f"ground contact: touched down at a sink rate of {sink_fps:.1f} ft/s "
                        f"(limit {self.stop.max_touchdown_sink_fps:g} ft/s)")
            self.airborne, self.sink_fps = not down, -self.hdot()
        if self.structure and agl_ft <= self.structure_reach_ft:
            for contact, wow in self.structure:
                if wow():
                    what = "tail strike" if "TAIL" in contact.name.upper() else "structure contact"
                    return f"{what}: contact {contact.name} touched the ground (pitch {self.theta():.1f} deg)"
        return ""


class _ActiveInput:
    """One input signal, added on top of the trimmed value of its target property."""

    def __init__(self, signal_: InputSignal, fdm, surface_maps) -> None:
        self.signal = signal_
        self.start_s = signal_.start_s
        self.done = False
        # after this time since its start the input holds its value (a step of no end: at once)
        step_forever = signal_.shape == "step" and math.isinf(signal_.duration_s)
        self.changes_until_s = 0.0 if step_forever else signal_.duration_s
        self.node = fdm.get_property_manager().get_node(signal_.target)
        self.base = self.node.get_double_value()
        self.to_command = None
        if signal_.unit == "deg":
            deflection_map = surface_maps[signal_.channel]
            trimmed_total = self.base + fdm[TRIM_COMMANDS[signal_.channel]]
            trimmed_deg = deflection_map.to_deg(trimmed_total)
            self.to_command = lambda offset_deg: deflection_map.to_command(trimmed_deg + offset_deg) - trimmed_total

    @property
    def live(self) -> bool:
        """Whether the input may still change its target (started or not yet)."""
        return not self.done

    def apply(self, t: float) -> bool:
        """Set the target for time ``t``; return whether the input will change again later."""
        if self.start_s is None or t < self.start_s:
            return False
        offset = input_offset(self.signal, t - self.start_s)
        if self.to_command is not None:
            offset = self.to_command(offset)
        self.node.set_double_value(self.base + offset)
        self.done = t - self.start_s >= self.changes_until_s
        return not self.done


US1976_SEA_LEVEL_PRESSURE_PSF = 101325.0 / (LBF / FT**2)  # 2116.2166 psf; JSBSim's own is 2116.228 psf
WIND_PROPERTIES = ("atmosphere/wind-north-fps", "atmosphere/wind-east-fps", "atmosphere/wind-down-fps")
_RATE_PROPERTIES = ("ic/p-rad_sec", "ic/q-rad_sec", "ic/r-rad_sec")
_INERTIAL_RATES = ("velocities/pi-rad_sec", "velocities/qi-rad_sec", "velocities/ri-rad_sec")
_EARTH_RATES = ("velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec")


def apply_initial_condition(fdm, scenario: Scenario, model: AircraftModel) -> None:
    """Set planet, integrators, atmosphere, initial condition and overrides of ``scenario`` and run JSBSim's IC."""
    ic = scenario.initial
    load_planet(fdm, scenario.planet)
    for key, name in scenario.integrators.items():
        fdm[INTEGRATOR_PROPERTIES[key]] = INTEGRATOR_CODES[name]
    if scenario.atmosphere is not None and scenario.atmosphere.model == "us1976":
        fdm["atmosphere/P-sl-psf"] = US1976_SEA_LEVEL_PRESSURE_PSF  # JSBSim recomputes its layers from it
    # position first: changing latitude after the speed re-derives the speed from the new altitude
    fdm["ic/lat-geod-deg"] = ic.latitude_deg
    fdm["ic/long-gc-deg"] = ic.longitude_deg
    fdm["ic/h-sl-ft"] = ic.altitude_ft
    fdm["ic/psi-true-deg"] = ic.heading_deg
    if ic.velocity_ned_fps is not None:
        fdm["ic/theta-deg"] = ic.pitch_deg or 0.0
        fdm["ic/phi-deg"] = ic.roll_deg or 0.0
        for prop, value in zip(("ic/vn-fps", "ic/ve-fps", "ic/vd-fps"), ic.velocity_ned_fps):
            fdm[prop] = value
    elif ic.mach is not None:
        fdm["ic/mach"] = ic.mach
    else:
        fdm["ic/vt-fps"] = ic.vt_fps
    if ic.velocity_ned_fps is None:
        fdm["ic/gamma-deg"] = ic.gamma_deg  # after the speed: setting the speed keeps theta, not gamma
    if ic.cg_shift_x_in:
        # CG aft by dx is, for the aerodynamic moments, the reference point forward by dx
        fdm["metrics/aero-rp-x-in"] = fdm["metrics/aero-rp-x-in"] - ic.cg_shift_x_in
    if ic.thrust_scale != 1.0:
        fdm[THRUST_SCALE_PROPERTY] = ic.thrust_scale
    if ic.mass_scale != 1.0:
        fdm[BALLAST_WEIGHT_PROPERTY] = (ic.mass_scale - 1.0) * fdm["inertia/empty-weight-lbs"]
    rates_rad_s = tuple(math.radians(v) for v in ic.body_rates_deg_s) if ic.body_rates_deg_s else None
    if rates_rad_s is not None:
        for prop, value in zip(_RATE_PROPERTIES, rates_rad_s):
            fdm[prop] = value  # JSBSim's initial body rates are relative to the Earth
    for prop, value in ic.properties.items():
        fdm[prop] = value
    initialize_with_engines(fdm)
    if rates_rad_s is not None and ic.body_rates_frame == "inertial":
        # the Earth's rotation in body axes, as JSBSim has it at this state: inertial minus Earth-relative
        earth_b = [fdm[i] - fdm[e] for i, e in zip(_INERTIAL_RATES, _EARTH_RATES)]
        for prop, value, earth in zip(_RATE_PROPERTIES, rates_rad_s, earth_b):
            fdm[prop] = value - earth
        initialize_with_engines(fdm)
    apply_wind(fdm, scenario)


def initial_wind_ned_fps(scenario: Scenario) -> tuple[float, float, float]:
    """The wind at the start [ft/s towards north, east, down]: the constant one, or the profile's at the initial altitude."""
    atmosphere = scenario.atmosphere
    if atmosphere is None:
        return (0.0, 0.0, 0.0)
    profile = atmosphere.wind_profile
    return profile.at(scenario.initial.altitude_ft) if profile else atmosphere.wind_ned_fps


def apply_wind(fdm, scenario: Scenario) -> None:
    """Set the scenario's wind at the start on JSBSim's atmosphere (after the IC, which resets it to the IC's own).

    The parser allows a wind only with ``velocity_ned_fps`` and ``trim = "none"``: JSBSim's trim
    re-runs the IC (dropping this wind) and its IC's own wind changes what an airspeed means.
    """
    if scenario.atmosphere is not None:
        for prop, value in zip(WIND_PROPERTIES, initial_wind_ned_fps(scenario)):
            fdm[prop] = value


class WindByAltitude:
    """Sets JSBSim's wind from a profile at the current altitude (``position/h-sl-ft``), every step."""

    def __init__(self, profile: WindProfile, fdm) -> None:
        manager = fdm.get_property_manager()
        self.profile = profile
        self.altitude = manager.get_node("position/h-sl-ft").get_double_value
        self.setters = [manager.get_node(prop).set_double_value for prop in WIND_PROPERTIES]

    def update(self) -> None:
        for setter, value in zip(self.setters, self.profile.at(self.altitude())):
            setter(value)


def _model_alpha_range_deg(fdm) -> tuple[float, float] | None:
    """The model's declared angle-of-attack range (JSBSim's ``<alphalimits>``), if it has one."""
    low, high = (math.degrees(fdm[f"aero/alpha-{end}-rad"]) for end in ("min", "max"))
    return (low, high) if high > low else None
