"""JSBSim instances for sortie and stock aircraft: the one place that knows where models live."""

from __future__ import annotations

import contextlib
import ctypes
import io
import os
import sys
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import jsbsim

from sortie.aircraft import AIRCRAFT_DIR
from sortie.errors import ModelError, SettingError
from sortie.provenance import file_hash
from sortie.runner.scenario.model import GRAVITY_MODELS, SCENARIO_PLANET, Planet

JSBSIM_ROOT = Path(jsbsim.get_default_root_dir())
DEFAULT_RATE_HZ = 120.0
_LIBC = ctypes.CDLL(None)


def _debug_level() -> int:
    """JSBSim's debug level: ``$JSBSIM_DEBUG`` when set, else 0 (silent)."""
    text = os.environ.get("JSBSIM_DEBUG", "0")
    try:
        return int(text)
    except ValueError:
        raise SettingError(f"environment variable JSBSIM_DEBUG: value {text!r} is not an integer; expected "
                           f"JSBSim's debug level (0 silent, the default; 1 normal; 2 and up more), or unset it") from None


# Quieten JSBSim's start-up banner and model echo for every instance this process creates.
jsbsim.FGJSBBase().debug_lvl = _debug_level()


@dataclass(frozen=True)
class AircraftModel:
    """Where an aircraft's JSBSim file is and whose it is."""

    name: str
    xml_path: Path
    origin: str  # "sortie" (built from source tables), "jsbsim" (shipped with the jsbsim package) or "derived" (a run's copy)

    @property
    def aircraft_path(self) -> Path:
        """The folder holding the model's folder (JSBSim's aircraft path)."""
        return self.xml_path.parent.parent

    def file_hash(self) -> str:
        """SHA-256 of the model's main XML file."""
        return file_hash(self.xml_path)


def stock_aircraft_names() -> list[str]:
    """Aircraft shipped with the jsbsim package."""
    folder = JSBSIM_ROOT / "aircraft"
    return sorted(p.name for p in folder.iterdir() if (p / f"{p.name}.xml").is_file())


def sortie_aircraft_names() -> list[str]:
    """Aircraft built by sortie from source tables."""
    return sorted(p.name for p in AIRCRAFT_DIR.iterdir() if (p / f"{p.name}.xml").is_file())


def resolve_aircraft(name: str) -> AircraftModel:
    """Find an aircraft by name: the project's ``aircraft/`` first, then the jsbsim package's.

    Raises
    ------
    ModelError
        No such aircraft; the message lists the nearest names.
    """
    for folder, origin in ((AIRCRAFT_DIR, "sortie"), (JSBSIM_ROOT / "aircraft", "jsbsim")):
        xml_path = folder / name / f"{name}.xml"
        if name and "/" not in name and "\0" not in name and len(name.encode()) <= 255 and xml_path.is_file():
            return AircraftModel(name=name, xml_path=xml_path, origin=origin)
    from difflib import get_close_matches

    known = sortie_aircraft_names() + stock_aircraft_names()
    near = get_close_matches(name, known, n=5, cutoff=0.4)
    hint = f"; nearest: {', '.join(near)}" if near else ""
    raise ModelError(
        f"aircraft {name!r} not found in {AIRCRAFT_DIR} nor in the jsbsim package{hint}. "
        f"Sortie aircraft: {', '.join(sortie_aircraft_names())}; "
        f"stock aircraft: {', '.join(stock_aircraft_names())}"
    )


def scenario_aircraft(scenario) -> AircraftModel:
    """The aircraft a scenario names; the error names the scenario's file and key ``scenario.aircraft``."""
    try:
        return resolve_aircraft(scenario.aircraft)
    except ModelError as exc:
        source = str(scenario.source_path) if scenario.source_path else "<string>"
        raise ModelError(f"{source}: scenario.aircraft: {exc}") from None


def create_fdm(aircraft: str | AircraftModel, rate_hz: float = DEFAULT_RATE_HZ, load: bool = True,
               network_input: bool = False) -> jsbsim.FGFDMExec:
    """A JSBSim instance for the aircraft, output files off, stepping at ``rate_hz`` [Hz].

    A model's ``<input port=...>`` sockets (the stock 737 has two) are not opened unless
    ``network_input``: :func:`close_network_input` before the initial conditions run.
    With ``load=False`` the paths are set but the model is not loaded (a script loads it).
    """
    model = resolve_aircraft(aircraft) if isinstance(aircraft, str) else aircraft
    fdm = jsbsim.FGFDMExec(str(JSBSIM_ROOT))
    fdm.set_debug_level(0)
    fdm.set_aircraft_path(str(model.aircraft_path))
    fdm.set_engine_path(str(JSBSIM_ROOT / "engine"))
    fdm.set_systems_path(str(JSBSIM_ROOT / "systems"))
    if not load:
        return fdm
    fdm.set_dt(1.0 / rate_hz)  # before loading: each FCS component (actuator, filter, integrator) keeps the dt it loads with
    load_said_apart(lambda: fdm.load_model(model.name), model.xml_path, ModelError, "this model")
    fdm.disable_output()
    if not network_input:
        close_network_input(fdm)
    return fdm


def load_said_apart(load: Callable[[], bool], path: Path, error: type[Exception], what: str) -> None:
    """Call one of JSBSim's loaders (``load``, of ``path``) with what it prints kept out of standard output,
    where a command's own output goes (a stock Camel's system file warns on every load): in ``error``'s
    one line where it fails, folded onto one line of standard error where it loads and still says something."""
    with captured_native_output() as jsbsim_words:
        loaded = load()
    said = " ".join(jsbsim_words[0].split())
    if not loaded:
        raise error(f"{path}: JSBSim could not load {what}" + (f": {said}" if said else ""))
    if said:
        print(f"JSBSim, loading {path}: {said}", file=sys.stderr)


def close_network_input(fdm: jsbsim.FGFDMExec) -> None:
    """Keep a loaded model's input sockets closed: JSBSim opens them when the initial conditions first run."""
    fdm.disable_input()


INTEGRATOR_PROPERTIES = {
    "rotational": "simulation/integrator/rate/rotational",
    "translational": "simulation/integrator/rate/translational",
    "rotational_position": "simulation/integrator/position/rotational",
    "translational_position": "simulation/integrator/position/translational",
}


GRAVITY_MODEL_PROPERTY = "simulation/gravity-model"


def planet_xml(planet: Planet) -> str:
    """A JSBSim ``<planet>`` file of ``planet``'s values (each element ``FGInertial::Load`` reads)."""
    return (f'<?xml version="1.0"?>\n<planet name="sortie">\n'
            f'  <semimajor_axis unit="FT">{planet.semimajor_axis_ft!r}</semimajor_axis>\n'
            f'  <semiminor_axis unit="FT">{planet.semiminor_axis_ft!r}</semiminor_axis>\n'
            f'  <rotation_rate unit="RAD/SEC">{planet.rotation_rate_rad_s!r}</rotation_rate>\n'
            f'  <GM unit="FT3/SEC2">{planet.gm_ft3_s2!r}</GM>\n'
            f'  <J2>{planet.j2!r}</J2>\n</planet>\n')


def load_planet(fdm: jsbsim.FGFDMExec, planet: Planet) -> None:
    """Give a loaded model ``planet``: its planet file as it is, or one written of its values; and its
    gravity model (``simulation/gravity-model``). JSBSim's own planet (``planet.loaded`` false) is left."""
    if not planet.loaded:
        return
    with tempfile.TemporaryDirectory(prefix="sortie-planet-") as folder:
        path = Path(planet.source) if planet.source != SCENARIO_PLANET else Path(folder) / "planet.xml"
        if planet.source == SCENARIO_PLANET:
            path.write_text(planet_xml(planet), encoding="utf-8")
        try:
            loaded = fdm.load_planet(str(path), False)
        except jsbsim.BaseError as exc:  # JSBSim's unit and number errors
            raise ModelError(f"{path}: JSBSim could not load the planet: {str(exc).strip()}") from None
        if not loaded:
            raise ModelError(f"{path}: JSBSim could not load the planet")
    fdm[GRAVITY_MODEL_PROPERTY] = GRAVITY_MODELS[planet.gravity]


def freeze_state(fdm: jsbsim.FGFDMExec) -> None:
    """Switch every integrator off: the state holds while time, and the actuators, move on.

    For evaluating the model at chosen states (coefficient curves, steady rolls).
    """
    for prop in INTEGRATOR_PROPERTIES.values():
        fdm[prop] = 0  # JSBSim's eNone


@contextlib.contextmanager
def captured_native_output() -> Iterator[list[str]]:
    """Capture what JSBSim's C++ code prints to standard output (the trimmer talks there).

    The jsbsim module sends its C++ standard output through Python's ``sys.stdout``, which is file
    descriptor 1 only where nothing replaced it (pytest's capture and Jupyter do), so both are captured.
    Yields a list that holds the captured text once the block ends.
    """
    captured: list[str] = []
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+b") as sink, contextlib.redirect_stdout(io.StringIO()) as through_python:
        os.dup2(sink.fileno(), 1)
        try:
            yield captured
        finally:
            _LIBC.fflush(None)  # C++ streams write through C stdio: flush before restoring
            os.dup2(saved, 1)
            os.close(saved)
            sink.seek(0)
            captured.append(through_python.getvalue() + sink.read().decode("utf-8", "replace"))
