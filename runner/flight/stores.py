"""Stores: carried at a station as a point mass, released into a JSBSim instance of their own.

Before the trim each store's weight (its own model's ``inertia/weight-lbs``) goes onto its
station's point mass, so the carrier trims with it. At release the point mass empties and the
store starts as a second JSBSim instance at the station: the carrier's position offset by the
station's lever arm (rotated to earth axes), the carrier's velocity plus omega x r, the carrier's
attitude and body rates. It is stepped once per carrier step until its CG reaches the ground; the
impact is interpolated between the last two steps (extrapolated when a contact point of the store,
its nose, touches first: that step's state is the last one free of ground forces).

A store with ``aerodynamics = false`` flies a copy of its model with ``<aerodynamics>`` emptied,
written into ``stores/<name>/model/``. A store with a target is released when the target's
along-track lead over the carrier equals X_f - V_T T_f, with T_f and X_f from a throwaway store
flown from the trimmed carrier before the run (:func:`sortie.analysis.ballistics.release_lead_m`).

Outputs: ``stores/<name>/trace.parquet`` (written as it falls, like the carrier's trace; time is
the carrier's scenario time; positions from the carrier's start point), the run record's
``stores`` entries, and the store's entities in a Rerun sink.
"""

from __future__ import annotations

import contextlib
import math
import re
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from sortie.aircraft.table import AircraftTable, StoreStation
from sortie.analysis.ballistics import miss_distance, release_lead_m, vacuum_drop
from sortie.analysis.geodesy import LocalFrame, offset_position
from sortie.errors import ModelError, ScenarioError
from sortie.io import write_text
from sortie.runner.flight.contacts import model_contacts
from sortie.runner.flight.fdm import (
    INTEGRATOR_PROPERTIES,
    AircraftModel,
    captured_native_output,
    create_fdm,
    resolve_aircraft,
)
from sortie.runner.record.run_directory import STORES_DIR
from sortie.runner.record.run_record import EventRecord, RunRecord
from sortie.runner.scenario.model import INTEGRATOR_CODES, Scenario, Store
from sortie.trace import TIME_COLUMN
from sortie.units import FT, IN

if TYPE_CHECKING:  # loaded when a store falls (pyarrow): checking a scenario never needs it
    from sortie.runner.record.trace_writer import TraceWriter

MIN_TRACK_SPEED_FPS = 1.0  # below this ground speed the carrier's heading gives the track
# Logged from the store's instance, verbatim; the frame columns before them are the carrier's.
STORE_SIGNALS = (
    "position/h-sl-ft", "position/h-agl-ft", "attitude/phi-deg", "attitude/theta-deg", "attitude/psi-deg",
    "velocities/vt-fps", "velocities/mach", "flight-path/gamma-deg", "aero/alpha-deg",
    "velocities/v-north-fps", "velocities/v-east-fps", "velocities/v-down-fps", "velocities/q-rad_sec",
)
# The ground point under the store, from the carrier's start point [m] (sortie.analysis.geodesy.LocalFrame).
FRAME_COLUMNS = ("north_m", "east_m", "along_track_m", "cross_track_m")
STORE_COLUMNS = (TIME_COLUMN, *FRAME_COLUMNS, *STORE_SIGNALS)
_COLUMN = {name: i for i, name in enumerate(STORE_COLUMNS)}
_WRAPPED = {_COLUMN["attitude/phi-deg"]: -180.0, _COLUMN["attitude/psi-deg"]: 0.0}  # column -> range start [deg]
_WEIGHT_PROPERTY_RE = re.compile(r"inertia/pointmass-weight-lbs(\[\d+\])?")


@dataclass(frozen=True)
class StorePlan:
    """A scenario store checked against its carrier: station, model and weight known."""

    spec: Store
    station: StoreStation
    model: AircraftModel  # the store's own model (a vacuum copy is derived from it at run time)
    weight_lbs: float


@dataclass(frozen=True)
class ReleaseCondition:
    """The store's initial state at the station of the carrier (earth axes, ft, rad)."""

    lat_geod_rad: float
    lon_rad: float
    h_sl_ft: float
    phi_rad: float
    theta_rad: float
    psi_rad: float
    v_ned_fps: tuple[float, float, float]
    pqr_rad_s: tuple[float, float, float]


def plan_stores(scenario: Scenario, carrier: AircraftModel, table: AircraftTable | None) -> tuple[StorePlan, ...]:
    """Check each store's station and model against the carrier and read the store's weight.

    ``table`` is the carrier's source table (its store stations), None for a stock JSBSim model.

    Raises
    ------
    ScenarioError
        A station the carrier does not have, or a model that cannot be found or loaded; the
        message names the file, key path, value and the valid choices.
    """
    if not scenario.stores:
        return ()
    source = scenario.source_path or f"<scenario {scenario.name!r}>"
    stations = {s.name: s for s in table.store_stations()} if table is not None else {}
    plans = []
    for i, store in enumerate(scenario.stores):
        if store.station not in stations:
            choices = ", ".join(repr(s) for s in stations) or "(it has none)"
            raise ScenarioError(f"{source}: stores[{i}].station: value {store.station!r} is not a store station of "
                                f"aircraft {carrier.name!r}; expected one of {choices}")
        try:
            model = resolve_aircraft(store.model)
            weight_lbs = _new_fdm(model, scenario.rate_hz)["inertia/weight-lbs"]
        except ModelError as exc:
            raise ScenarioError(f"{source}: stores[{i}].model: value {store.model!r} is not a model sortie can fly "
                                f"({exc})") from None
        plans.append(StorePlan(store, stations[store.station], model, weight_lbs))
    return tuple(plans)


def load_stores(carrier, plans) -> None:
    """Put each planned store's weight on its station of the ``carrier`` (JSBSim instance)."""
    for plan in plans:
        carrier[plan.station.weight_property] = plan.weight_lbs


def open_stores(plans: tuple[StorePlan, ...], carrier, scenario: Scenario, run_dir: Path, record: RunRecord,
                sink=None):
    """A context manager giving the run's :class:`StoreFlight`, or None when there are no stores."""
    if not plans:
        return contextlib.nullcontext()
    return StoreFlight(plans, carrier, scenario, run_dir, record, sink)


def write_vacuum_model(source: AircraftModel, folder: Path) -> AircraftModel:
    """Copy a model's folder into ``folder`` with the main file's ``<aerodynamics>`` emptied.

    The copy says in a comment that it was derived and from which file (with its SHA-256).
    """
    target = Path(folder).resolve() / source.name  # JSBSim takes a relative path from its own root
    shutil.copytree(source.xml_path.parent, target)
    note = (f"<!-- Derived by sortie from {source.xml_path} (SHA-256 {source.file_hash()}): "
            f"<aerodynamics> emptied, so the store flies in vacuum. -->")
    text = source.xml_path.read_text(encoding="utf-8")
    text = re.sub(r"<aerodynamics\b[^>]*?(/>|>.*?</aerodynamics>)", f"<aerodynamics>\n    {note}\n  </aerodynamics>",
                  text, count=1, flags=re.S)
    text = text.replace("<fdm_config", f"{note}\n<fdm_config", 1)
    xml_path = target / source.xml_path.name
    write_text(xml_path, text)
    return AircraftModel(name=source.name, xml_path=xml_path, origin="derived")


def release_condition(carrier, station: StoreStation) -> ReleaseCondition:
    """Where and how a store at ``station`` starts: the carrier's state moved to the station."""
    phi, theta, psi = (carrier[f"attitude/{a}-rad"] for a in ("phi", "theta", "psi"))
    body_to_ned = _body_to_ned(phi, theta, psi)
    index = _WEIGHT_PROPERTY_RE.fullmatch(station.weight_property)[1] or ""
    # structural frame (x aft, y right, z up) [in] -> body axes (x forward, y right, z down) [ft]
    arm_s = [carrier[f"inertia/pointmass-location-{a}-inches{index}"] - carrier[f"inertia/cg-{a.lower()}-in"]
             for a in "XYZ"]
    arm_b = (-arm_s[0] * IN / FT, arm_s[1] * IN / FT, -arm_s[2] * IN / FT)
    pqr = tuple(carrier[f"velocities/{a}-rad_sec"] for a in "pqr")
    arm_ned = _rotate(body_to_ned, arm_b)
    swing_ned = _rotate(body_to_ned, _cross(pqr, arm_b))  # omega x r
    v_ned = tuple(carrier[f"velocities/v-{a}-fps"] + swing_ned[i] for i, a in enumerate(("north", "east", "down")))
    lat, lon, h_m = offset_position(carrier["position/lat-geod-rad"], carrier["position/long-gc-rad"],
                                    carrier["position/h-sl-ft"] * FT, *(x * FT for x in arm_ned))
    return ReleaseCondition(lat, lon, h_m / FT, phi, theta, psi, v_ned, pqr)


def start_store(model: AircraftModel, condition: ReleaseCondition, scenario: Scenario):
    """A JSBSim instance of the store at ``condition`` (the scenario's rate and integrators)."""
    fdm = _new_fdm(model, scenario.rate_hz)
    for key, name in scenario.integrators.items():
        fdm[INTEGRATOR_PROPERTIES[key]] = INTEGRATOR_CODES[name]
    # position, then attitude, then the earth-axis velocity (setting the attitude keeps body velocities)
    fdm["ic/lat-geod-rad"] = condition.lat_geod_rad
    fdm["ic/long-gc-rad"] = condition.lon_rad
    fdm["ic/h-sl-ft"] = condition.h_sl_ft
    fdm["ic/phi-rad"] = condition.phi_rad
    fdm["ic/theta-rad"] = condition.theta_rad
    fdm["ic/psi-true-rad"] = condition.psi_rad
    for axis, value in zip(("vn", "ve", "vd"), condition.v_ned_fps):
        fdm[f"ic/{axis}-fps"] = value
    for axis, value in zip("pqr", condition.pqr_rad_s):
        fdm[f"ic/{axis}-rad_sec"] = value
    with captured_native_output():
        fdm.run_ic()
    return fdm


class FallingStore:
    """A released store's instance, stepped to the ground; rows are :data:`STORE_COLUMNS`."""

    def __init__(self, fdm, model: AircraftModel, frame: LocalFrame, step: int, dt: float) -> None:
        manager = fdm.get_property_manager()
        self.fdm, self.frame, self.step, self.dt = fdm, frame, step, dt
        self.reads = [manager.get_node(name).get_double_value for name in STORE_SIGNALS]
        self.lat = manager.get_node("position/lat-geod-rad").get_double_value
        self.lon = manager.get_node("position/long-gc-rad").get_double_value
        self.touching = [manager.get_node(c.wow_property).get_double_value for c in model_contacts(model)]
        self.row = self.read_row()
        self.impact: list[float] | None = None

    def read_row(self) -> list[float]:
        north, east = self.frame.north_east_m(self.lat(), self.lon())
        return [self.step * self.dt, north, east, *self.frame.along_cross_m(north, east), *(r() for r in self.reads)]

    def advance(self) -> bool:
        """One step; True when it reached the ground (``impact`` then holds the impact row)."""
        self.fdm.run()
        self.step += 1
        previous, self.row = self.row, self.read_row()
        h_ft = self.row[_COLUMN["position/h-agl-ft"]]
        if h_ft > 0.0 and not any(touching() for touching in self.touching):
            return False
        h0_ft = previous[_COLUMN["position/h-agl-ft"]]
        fraction = h0_ft / (h0_ft - h_ft) if h0_ft > h_ft else 1.0
        self.impact = interpolate_row(previous, self.row, fraction)
        return True


def interpolate_row(a: list[float], b: list[float], fraction: float) -> list[float]:
    """``a + fraction (b - a)`` per column, bank and heading the short way round (fraction > 1 extrapolates)."""
    row = []
    for i, (x, y) in enumerate(zip(a, b)):
        if i in _WRAPPED:  # bank in [-180, 180), heading in [0, 360)
            low = _WRAPPED[i]
            row.append((x + fraction * ((y - x + 180.0) % 360.0 - 180.0) - low) % 360.0 + low)
        else:
            row.append(x + fraction * (y - x))
    return row


def fly_out(fdm, model: AircraftModel, frame: LocalFrame, max_steps: int, dt: float) -> list[float] | None:
    """Step a store to the ground; its impact row (time from 0), or None if it is still falling after ``max_steps``."""
    falling = FallingStore(fdm, model, frame, 0, dt)
    for _ in range(max_steps):
        if falling.advance():
            return falling.impact
    return None


class StoreFlight:
    """The stores of one run, from loading before the trim to their impacts.

    The run loop calls :meth:`load` before the trim, :meth:`start` after it, :meth:`release`
    from events, and :meth:`update` at every step it flies while :meth:`update` says it is busy;
    ``stop_reason`` is set once every store has hit the ground and ``after_stores_impact_s``
    has passed. Used as a context manager: leaving it (normally or by an exception) closes every
    store trace and records how each store stands.
    """

    def __init__(self, plans: tuple[StorePlan, ...], carrier, scenario: Scenario, run_dir: Path,
                 record: RunRecord, sink=None) -> None:
        self.plans = {p.spec.name: p for p in plans}
        self.carrier, self.scenario, self.run_dir, self.record, self.sink = carrier, scenario, run_dir, record, sink
        self.dt = 1.0 / scenario.rate_hz
        self.log_every = round(scenario.rate_hz / scenario.log.rate_hz)
        self.models: dict[str, AircraftModel] = {}
        self.entries: dict[str, dict] = {}
        for name, plan in self.plans.items():
            model = plan.model
            if not plan.spec.aerodynamics:
                model = write_vacuum_model(plan.model, run_dir / STORES_DIR / name / "model")
            self.models[name] = model
            self.entries[name] = {
                "name": name, "model": plan.model.name, "station": plan.station.name,
                "aerodynamics": plan.spec.aerodynamics, "weight_lbs": plan.weight_lbs,
                "model_file": str(model.xml_path), "model_hash": model.file_hash(),
                "source_model_file": str(plan.model.xml_path), "source_model_hash": plan.model.file_hash(),
                "status": "carried", "release": None, "impact": None, "vacuum": None, "target": None,
            }
            record.stores.append(self.entries[name])
        self.falling: dict[str, FallingStore] = {}
        self.writers: dict[str, TraceWriter] = {}
        self.waiting: dict[str, float] = {}  # stores released for a target: name -> release lead [m]
        self.last_gap_m: dict[str, float] = {}  # the target's lead over the carrier at the last step [m]
        self.last_impact_s = -math.inf
        self.stop_reason = ""

    def __enter__(self) -> StoreFlight:
        return self

    def __exit__(self, exc_type, exc, traceback) -> None:
        for name in list(self.writers):
            if name in self.falling:
                self.entries[name]["note"] = "the run ended before the store reached the ground"
            self.writers.pop(name).close()

    def load(self) -> None:
        """Put each store's weight on its station (before the trim: the carrier trims with them)."""
        load_stores(self.carrier, self.plans.values())

    def start(self) -> None:
        """At scenario time 0 (trimmed): fix the carrier's start frame; find each target's release lead."""
        v_north, v_east = self.carrier["velocities/v-north-fps"], self.carrier["velocities/v-east-fps"]
        # the ground track; standing still (a runway), the heading
        track = (math.atan2(v_east, v_north) if math.hypot(v_north, v_east) > MIN_TRACK_SPEED_FPS
                 else self.carrier["attitude/psi-rad"])
        self.frame = LocalFrame(self.carrier["position/lat-geod-rad"], self.carrier["position/long-gc-rad"], track)
        manager = self.carrier.get_property_manager()
        self.carrier_lat = manager.get_node("position/lat-geod-rad").get_double_value
        self.carrier_lon = manager.get_node("position/long-gc-rad").get_double_value
        for name, plan in self.plans.items():
            if plan.spec.target is not None:
                self.waiting[name] = self._release_lead_m(name, plan)

    def release(self, names, t: float, cause: str) -> None:
        """Release the named stores at scenario time ``t`` [s]; ``cause`` says why (the event's name)."""
        for name in names:
            if self.entries[name]["status"] != "carried":
                continue
            plan = self.plans[name]
            fdm = start_store(self.models[name], release_condition(self.carrier, plan.station), self.scenario)
            self.carrier[plan.station.weight_property] = 0.0
            falling = self.falling[name] = FallingStore(fdm, self.models[name], self.frame, round(t / self.dt), self.dt)
            from sortie.runner.record.trace_writer import TraceWriter

            self.writers[name] = TraceWriter(self.run_dir / STORES_DIR / name, STORE_COLUMNS)
            self._log(name, falling.row)
            entry = self.entries[name]
            entry["status"] = "falling"
            entry["release"] = {"time_s": falling.row[0], "cause": cause, **_state(fdm, falling.row)}
            self.record.events.append(EventRecord(f"release: {name}", falling.row[0], cause))
            self.record.write(self.run_dir)

    def update(self, t: float) -> bool:
        """Step the falling stores to ``t`` [s] and release those whose target is in reach; whether busy."""
        step = round(t / self.dt)
        for name, falling in list(self.falling.items()):
            while falling.step < step:
                if falling.advance():
                    self._impact(name, falling)
                    break
                if falling.step % self.log_every == 0:
                    self._log(name, falling.row)
        if self.waiting:
            along_m, _ = self.frame.along_cross_m(*self.frame.north_east_m(self.carrier_lat(), self.carrier_lon()))
            for name, lead_m in list(self.waiting.items()):
                target = self.plans[name].spec.target
                gap_m = target.distance_m + target.speed_m_s * t - along_m
                closing_m = self.last_gap_m.get(name, gap_m) - gap_m  # in the last step
                self.last_gap_m[name] = gap_m
                if gap_m - lead_m <= 0.5 * closing_m:  # the step nearest to gap = lead
                    del self.waiting[name]
                    self.entries[name]["target"]["release_gap_m"] = gap_m
                    self.release([name], t, f"target {gap_m:.1f} m ahead, lead {lead_m:.1f} m")
        if self.falling or self.waiting:
            return True
        after_s = self.scenario.stop.after_stores_impact_s
        if after_s is None or any(e["status"] != "impacted" for e in self.entries.values()):
            return False
        if t >= self.last_impact_s + after_s - 1e-9:
            self.stop_reason = f"stores impacted (last at t = {self.last_impact_s:.3f} s)"
        return True  # every step counts until the stop

    def _log(self, name: str, row: list[float]) -> None:
        self.writers[name].append(row)
        if self.sink is not None:
            self.sink.append_body(name, row, STORE_COLUMNS[1:])

    def _impact(self, name: str, falling: FallingStore) -> None:
        del self.falling[name]
        row = falling.impact
        self._log(name, row)
        self.writers.pop(name).close()  # the store's trace is complete
        entry = self.entries[name]
        release = entry["release"]
        v_north, v_east, v_down = (row[_COLUMN[f"velocities/v-{a}-fps"]] * FT for a in ("north", "east", "down"))
        ground_m_s = math.hypot(v_north, v_east)
        entry["status"] = "impacted"
        entry["impact"] = {
            "time_s": row[0], "fall_time_s": row[0] - release["time_s"],
            "north_m": row[1], "east_m": row[2], "along_track_m": row[3], "cross_track_m": row[4],
            "range_m": row[3] - release["along_track_m"],  # along the track from the release point
            "speed_m_s": math.hypot(ground_m_s, v_down),  # relative to the ground
            "angle_deg": math.degrees(math.atan2(v_down, ground_m_s)),  # below the horizon
            "theta_deg": row[_COLUMN["attitude/theta-deg"]],
        }
        vacuum = vacuum_drop(release["h_agl_m"], release["speed_m_s"], math.radians(release["path_angle_deg"]),
                             release["gravity_m_s2"])
        entry["vacuum"] = {**vacuum.to_dict(), "shortfall_m": vacuum.range_m - entry["impact"]["range_m"],
                           "fall_time_excess_s": entry["impact"]["fall_time_s"] - vacuum.fall_time_s}
        target = self.plans[name].spec.target
        if target is not None:
            target_along_m = target.distance_m + target.speed_m_s * row[0]
            miss = miss_distance(row[3], row[4], target_along_m)
            entry["target"].update({"along_track_m": target_along_m, "miss_along_track_m": miss.along_track_m,
                                    "miss_cross_track_m": miss.cross_track_m, "miss_m": miss.distance_m})
        self.last_impact_s = max(self.last_impact_s, row[0])
        self.record.events.append(EventRecord(f"impact: {name}", row[0], f"{entry['impact']['range_m']:.1f} m"))
        self.record.write(self.run_dir)

    def _release_lead_m(self, name: str, plan: StorePlan) -> float:
        """Fly a throwaway store from the carrier as it is now; the lead X_f - V_T T_f [m] it gives."""
        target = plan.spec.target
        fdm = start_store(self.models[name], release_condition(self.carrier, plan.station), self.scenario)
        carrier_along_m, _ = self.frame.along_cross_m(*self.frame.north_east_m(self.carrier_lat(), self.carrier_lon()))
        horizon_steps = round(self.scenario.duration_s * self.scenario.rate_hz)
        impact = fly_out(fdm, self.models[name], self.frame, horizon_steps, self.dt)
        if impact is None:
            index = [s.name for s in self.scenario.stores].index(name)
            raise ScenarioError(f"{self.scenario.source_path or self.scenario.name}: stores[{index}].target: the store "
                                f"released at t = 0 s does not reach the ground within the run "
                                f"(scenario.duration_s = {self.scenario.duration_s:g} s); expected a longer run")
        fall_s, travel_m = impact[0], impact[3] - carrier_along_m
        lead_m = release_lead_m(travel_m, fall_s, target.speed_m_s)
        self.entries[name]["target"] = {
            "distance_m": target.distance_m, "speed_m_s": target.speed_m_s,
            "predicted_fall_time_s": fall_s, "predicted_travel_m": travel_m, "lead_m": lead_m,
        }
        carrier_speed_m_s = self.carrier["velocities/vg-fps"] * FT
        if target.distance_m <= lead_m:
            self.record.notes.append(f"store {name}: the target starts {target.distance_m:g} m ahead, inside the "
                                     f"release lead of {lead_m:.1f} m: released at once, it will miss")
        elif target.speed_m_s >= carrier_speed_m_s:
            self.record.notes.append(f"store {name}: the target drives at {target.speed_m_s:g} m/s, no slower than "
                                     f"the carrier's {carrier_speed_m_s:.1f} m/s: the carrier never closes to the "
                                     f"release lead of {lead_m:.1f} m, and the store is not released")
        return lead_m


def summary_line(entry: dict) -> str:
    """One line for the run summary: a store's fall, impact and the comparison that applies."""
    name = entry["name"]
    if entry["status"] != "impacted":
        return f"{name}: {entry['status']}" + (" (never released)" if entry["status"] == "carried" else
                                               " (the run ended before its impact)")
    impact, vacuum = entry["impact"], entry["vacuum"]
    line = (f"{name}: fall {impact['fall_time_s']:.2f} s, range {impact['range_m']:.1f} m, impact "
            f"{impact['speed_m_s']:.1f} m/s at {impact['angle_deg']:.1f} deg; vacuum formula "
            f"{vacuum['fall_time_s']:.2f} s, {vacuum['range_m']:.1f} m (shortfall {vacuum['shortfall_m']:.1f} m)")
    if entry.get("target"):
        line += f"; miss {entry['target']['miss_m']:.2f} m ({entry['target']['miss_along_track_m']:+.2f} m along the track)"
    return line


def _state(fdm, row: list[float]) -> dict:
    """The release state of a store (SI units, angles in degrees) and where it is."""
    v_north, v_east, v_down = (row[_COLUMN[f"velocities/v-{a}-fps"]] * FT for a in ("north", "east", "down"))
    ground_m_s = math.hypot(v_north, v_east)
    return {
        "h_agl_m": row[_COLUMN["position/h-agl-ft"]] * FT,
        "true_airspeed_m_s": row[_COLUMN["velocities/vt-fps"]] * FT,
        "speed_m_s": math.hypot(ground_m_s, v_down),  # relative to the ground
        "path_angle_deg": math.degrees(math.atan2(-v_down, ground_m_s)),  # of the ground-relative velocity
        "gamma_deg": row[_COLUMN["flight-path/gamma-deg"]],
        "theta_deg": row[_COLUMN["attitude/theta-deg"]],
        "gravity_m_s2": fdm["accelerations/gravity-ft_sec2"] * FT,  # JSBSim's local gravity
        "north_m": row[1], "east_m": row[2], "along_track_m": row[3], "cross_track_m": row[4],
    }


def _new_fdm(model: AircraftModel, rate_hz: float):
    with captured_native_output():  # a model without aerodynamics tells stdout its default axes
        return create_fdm(model, rate_hz)


def _body_to_ned(phi: float, theta: float, psi: float) -> tuple[tuple[float, float, float], ...]:
    """The body-to-NED rotation matrix of 3-2-1 Euler angles [rad]."""
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return ((ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp),
            (ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp),
            (-st, sf * ct, cf * ct))


def _rotate(matrix, vector) -> tuple[float, float, float]:
    return tuple(sum(m * v for m, v in zip(row, vector)) for row in matrix)


def _cross(a, b) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
