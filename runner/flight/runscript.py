"""Run JSBSim ``<runscript>`` files through sortie: the same run directory as a scenario's.

The script is executed by JSBSim itself (its events, conditions and trim commands, and the trim
its initialization file requests, run after the initial conditions as JSBSim's own runner does); sortie
logs the default signals at the log rate, writes the trace and run record as it goes, and
keeps them on any exit, as for a scenario.
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import jsbsim

from sortie.errors import ScenarioError, TrimError
from sortie.limits import MAX_LOG_SAMPLES, MAX_STEPS
from sortie.runner.flight.fdm import (
    AircraftModel,
    captured_native_output,
    close_network_input,
    create_fdm,
    load_said_apart,
    resolve_aircraft,
)
from sortie.runner.flight.plan import catalogue_of, default_signals
from sortie.runner.record.interrupts import check_interrupt
from sortie.runner.record.run_directory import new_run_record
from sortie.runner.record.run_record import EventRecord, RunRecord
from sortie.schema import read_text

if TYPE_CHECKING:
    from sortie.runner.record.trace_writer import TraceWriter

DEFAULT_LOG_RATE_HZ = 40.0


@dataclass(frozen=True)
class ScriptInfo:
    """What sortie reads from a script before handing it to JSBSim."""

    path: Path
    name: str
    description: str
    aircraft: str
    end_s: float
    dt_s: float
    text: str


def is_jsbsim_script(path: str | Path) -> bool:
    """Whether ``path`` names an XML file (sortie treats those as JSBSim scripts)."""
    return Path(path).suffix.lower() == ".xml"


def load_script_info(path: str | Path) -> ScriptInfo:
    """Read a ``<runscript>`` file's aircraft, end time and time step.

    Raises
    ------
    ScenarioError
        Not a readable JSBSim script: the message names the file and what is missing.
    """
    path = Path(path)
    text = read_text(path, ScenarioError, "JSBSim script")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ScenarioError(f"{path}: not well-formed XML ({exc})") from None
    if root.tag != "runscript":
        raise ScenarioError(f"{path}: root element is <{root.tag}>; a JSBSim script has <runscript>")
    use, run = root.find("use"), root.find("run")
    if use is None or not use.get("aircraft"):
        raise ScenarioError(f"{path}: <use aircraft=...> is missing")
    if run is None:
        raise ScenarioError(f"{path}: <run start=... end=... dt=...> is missing")
    try:
        end_s, dt_s = float(run.get("end", "nan")), float(run.get("dt", "nan"))
    except ValueError:
        raise ScenarioError(f"{path}: <run> end={run.get('end')!r} dt={run.get('dt')!r}: expected numbers") from None
    if not (end_s > 0 and dt_s > 0):
        raise ScenarioError(f"{path}: <run> end={run.get('end')!r} dt={run.get('dt')!r}: expected positive numbers")
    for limit, amount in ((MAX_STEPS, end_s / dt_s), (MAX_LOG_SAMPLES, end_s * DEFAULT_LOG_RATE_HZ)):
        problem = limit.problem(amount)
        if problem:
            raise ScenarioError(f"{path}: <run> end: value {run.get('end')!r} (dt = {run.get('dt')}) {problem}; "
                                f"expected a shorter run")
    description = root.findtext("description", default=root.get("name", "")).strip()
    return ScriptInfo(path=path, name=path.stem, description=description, aircraft=use.get("aircraft"),
                      end_s=end_s, dt_s=dt_s, text=text)


def check_script(path: str | Path) -> ScriptInfo:
    """Check that JSBSim loads the script and its aircraft, without running it."""
    info = load_script_info(path)
    _load(info)
    return info


@dataclass(frozen=True)
class ScriptFlight:
    """A loaded script, ready to fly into a run directory (:func:`sortie.runner.run.run_script`)."""

    info: ScriptInfo
    model: AircraftModel
    record: RunRecord
    signals: tuple[str, ...]
    fly: Callable[[TraceWriter, Path], None]  # logs into the writer, sets the record's status
    sim_time_s: Callable[[], float]


def prepare_script(
    path: str | Path,
    log_rate_hz: float = DEFAULT_LOG_RATE_HZ,
    on_progress: Callable[[float, float], None] | None = None,
) -> ScriptFlight:
    """Load a JSBSim script and its aircraft; the returned ``fly`` lets JSBSim execute it.

    Parameters
    ----------
    path
        The ``<runscript>`` XML file.
    log_rate_hz
        Logging rate [Hz]; rounded to a whole number of the script's time steps.
    on_progress
        Called about ten times per simulated second with (simulated time [s], end time [s]).
    """
    info = load_script_info(path)
    fdm, model = _load(info)
    signals = default_signals(catalogue_of(fdm))
    log_every = max(1, round(1.0 / (log_rate_hz * info.dt_s)))
    progress_every = max(1, round(0.1 / info.dt_s))
    record = new_run_record(info.name, info.path, info.text,
                            {"runscript": str(info.path), "description": info.description,
                             "log_every_steps": log_every}, model.name, model.xml_path)

    def fly(writer: TraceWriter, run_dir: Path) -> None:
        read = [fdm.get_property_manager().get_node(name).get_double_value for name in signals]
        jsbsim_words: list[str] = []
        try:
            with captured_native_output() as jsbsim_words:  # event notifications go to run.json
                fdm.run_ic()
                trim_as_requested(fdm, record)
                frame = 0
                while True:
                    if frame % log_every == 0:
                        row = [fdm.get_sim_time()]
                        row += [r() for r in read]
                        writer.append(row)
                        check_interrupt()
                    if not fdm.run():
                        # JSBSim's outputs run in the last frame too (the script ended or was terminated)
                        if (frame + 1) % log_every == 0:
                            writer.append([fdm.get_sim_time(), *(r() for r in read)])
                        break
                    frame += 1
                    if on_progress is not None and frame % progress_every == 0:
                        on_progress(fdm.get_sim_time(), info.end_s)
        finally:  # the capture has its text once its block is left, however it was left
            if jsbsim_words and jsbsim_words[0].strip():
                record.notes.append("JSBSim: " + jsbsim_words[0].strip())
        record.status, record.stop_reason = "completed", "end of script"

    return ScriptFlight(info, model, record, signals, fly, fdm.get_sim_time)




def trim_as_requested(fdm: jsbsim.FGFDMExec, record: RunRecord) -> None:
    """Trim as the initialization file asks (``<trim>``), as JSBSim's own script runner does after ``run_ic``.

    Raises
    ------
    TrimError
        JSBSim's trimmer did not converge; the run fails with it, as JSBSim's runner stops.
    """
    mode = fdm.get_ic().trim_requested()
    if mode == jsbsim.TrimMode.NONE:
        return
    try:
        jsbsim.FGTrim(fdm, mode).do_trim()
    except jsbsim.TrimFailureError as exc:
        raise TrimError(f"the initialization file's {mode.name.lower()} trim failed: {exc}") from None
    record.events.append(EventRecord("trim", fdm.get_sim_time(), f"{mode.name.lower()} (initialization file)"))


def _load(info: ScriptInfo) -> tuple[jsbsim.FGFDMExec, AircraftModel]:
    model = resolve_aircraft(info.aircraft)
    fdm = create_fdm(model, 1.0 / info.dt_s, load=False)
    # Loading a script runs its initial conditions, which open the model's own output files and
    # write their headers: into a folder thrown away here, not JSBSim's root (the package folder).
    with tempfile.TemporaryDirectory(prefix="sortie-jsbsim-output-") as discarded:
        fdm.set_output_path(discarded)
        try:
            load_said_apart(lambda: fdm.load_script(str(info.path.resolve())), info.path, ScenarioError, "the script")
        except jsbsim.BaseError as exc:
            raise ScenarioError(f"{info.path}: JSBSim could not load the script: {exc}") from None
        fdm.disable_output()  # the script's own output files are not sortie's run directory
    close_network_input(fdm)  # nor do its model's input sockets open (nothing is asked to listen)
    properties = fdm.get_property_manager()
    for element in ET.fromstring(info.text).iter("set"):  # JSBSim would fail on these only when they fire
        name = element.get("name", "")
        if not properties.hasNode(name):
            raise ScenarioError(f"{info.path}: <set name={name!r}>: no such property on {model.name}; expected a "
                                f"property of the aircraft or one the script declares with <property>")
    return fdm, model

