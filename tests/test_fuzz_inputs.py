"""Generated inputs (hypothesis): scenario files, sweep files, reference folders, command lines,
and hostile run folders: links, locks and full disks.

Each generated input, valid or malformed, is accepted or rejected with the project's error (a
:class:`~sortie.errors.SortieError` of one line, or argparse's exit 2) -- never another
exception, never a write outside the output folder, never a file left half-written. Nothing here
flies JSBSim: the run-folder families go through what a run does before and around its flight
(make the run directory, take its lock, clear it, write ``run.json`` and the trace).

The full run (about 11 000 cases, marked ``slow``) is what the figure in docs/errors.md counts; the
fast suite runs a smoke share of each. ``SORTIE_FUZZ_SCALE`` multiplies the counts.
"""

from __future__ import annotations

import copy
import io
import json
import os
import re
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sortie.errors import SortieError
from sortie.io import child_path
from sortie.provenance import Provenance
from sortie.runner.record.references import META_NAME, TRACE_NAME, ReferenceMeta, read_reference
from sortie.runner.scenario.parse import parse_scenario
from sortie.runner.studies.sweep_file import parse_sweep

pytestmark = pytest.mark.xdist_group("fuzz_inputs")  # one worker: the counts test reads the other tests' counters

SCALE = float(os.environ.get("SORTIE_FUZZ_SCALE", "1"))
FULL = {"scenario": 4000, "sweep": 2500, "reference": 2000, "command": 2500,  # 11 000
        "links": 600, "locks": 600, "disk": 600}
SMOKE = {name: 40 for name in FULL}
MESSAGES: Counter[str] = Counter()  # distinct error messages, over every test of this module
CASES: Counter[str] = Counter()


def shape_of(message: str) -> str:
    """A message with its file and values blanked: what kind of error it is."""
    message = re.sub(r"'[^']*'|\"[^\"]*\"", "'…'", message)
    message = re.sub(r"-?\d+(\.\d+)?(e[+-]?\d+)?", "N", message)
    return message.split(": ", 1)[-1][:160]


def note(kind: str, error: BaseException | None) -> None:
    CASES[kind] += 1
    if error is not None:
        MESSAGES[str(error)] += 1


def check_error(error: BaseException) -> None:
    """The project's error, and one line."""
    assert isinstance(error, SortieError), f"{type(error).__name__}: {error}"
    assert "\n" not in str(error), repr(str(error))


def profile(kind: str, full: bool):
    count = max(1, int((FULL if full else SMOKE)[kind] * SCALE))
    return settings(max_examples=count, deadline=None, database=None, derandomize=True,  # the same cases each run: docs/errors.md counts them
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                           HealthCheck.filter_too_much, HealthCheck.data_too_large])


MODES = [pytest.param(False, id="smoke"), pytest.param(True, id="full", marks=pytest.mark.slow)]

# -- values ---------------------------------------------------------------------------------------

NAMES = st.one_of(
    st.sampled_from(["../..", ".", "..", "/abs/dir", "a/b", "a\nb", "a\0b", "x[/bold]y", "", " ", "é", "-x",
                     "x" * 101, "ok", "ok-1.2_x", "CON", "a" * 100]),
    st.text(max_size=30),
)
FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                   st.sampled_from([0.0, -1.0, 1e-300, 1e300, 1e12, 0.5, 120.0, 50.0, 2.0]))
SCALARS = st.one_of(FLOATS, st.integers(min_value=-(2**63), max_value=2**63 - 1), st.booleans(), NAMES,
                    st.sampled_from(["elevator", "pulse", "doublet", "c172p", "f18", "level", "aero/alpha-deg"]))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                        st.dictionaries(st.text(max_size=8), inner, max_size=4)),
                      max_leaves=12)

BASE_SCENARIO = {
    "scenario": {"name": "fuzz", "description": "", "aircraft": "c172p", "duration_s": 2.0},
    "initial": {"altitude_ft": 5000.0, "airspeed_kts": 100.0},
    "inputs": [{"channel": "elevator", "shape": "pulse", "start_s": 0.5, "duration_s": 0.5, "amplitude_norm": 0.05}],
    "events": [{"name": "go", "at_s": 1.0, "set": {"fcs/throttle-cmd-norm": 0.5}}],
    "log": {"rate_hz": 40.0},
    "stop": {"max_altitude_ft": 60000.0},
}
KEYS = ["name", "aircraft", "duration_s", "rate_hz", "trim", "altitude_ft", "airspeed_kts", "channel", "shape",
        "start_s", "amplitude_norm", "amplitude_deg", "at_s", "set", "signals", "add", "when", "unknown", "integrators"]


def paths_of(data, prefix=()):
    """Every key path into ``data`` (tables and arrays), to six levels."""
    yield prefix
    if len(prefix) >= 6:
        return
    if isinstance(data, dict):
        for key, value in data.items():
            yield from paths_of(value, prefix + (key,))
    elif isinstance(data, list):
        for index, value in enumerate(data):
            yield from paths_of(value, prefix + (index,))


@st.composite
def mutated(draw, base):
    """``base`` with a few edits: a value replaced, a key dropped or added, a table made deep."""
    data = copy.deepcopy(base)
    for _ in range(draw(st.integers(0, 3))):
        paths = [p for p in paths_of(data) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = data
        for step in path[:-1]:
            parent = parent[step]
        action = draw(st.sampled_from(["replace", "drop", "add", "deep"]))
        if action == "replace":
            parent[path[-1]] = draw(VALUES)
        elif action == "drop" and isinstance(parent, dict):
            del parent[path[-1]]
        elif action == "add" and isinstance(parent, dict):
            parent[draw(st.sampled_from(KEYS) | st.text(max_size=8))] = draw(VALUES)
        elif action == "deep":
            node: object = 1
            for _ in range(draw(st.integers(50, 3000))):
                node = {"a": node}
            parent[path[-1]] = node
    return data


def toml_text(draw, data) -> str:
    try:
        text = tomli_w.dumps(data)
    except (RecursionError, ValueError, TypeError):
        text = "x = 1\n"
    edit = draw(st.sampled_from(["none", "none", "none", "bom", "cut", "insert"]))
    if edit == "bom":
        text = "\ufeff" + text
    elif edit == "cut":
        text = text[:draw(st.integers(0, len(text)))]
    elif edit == "insert":
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.text(max_size=10)) + text[at:]
    return text


@st.composite
def scenario_texts(draw):
    return toml_text(draw, draw(mutated(BASE_SCENARIO)))


# -- scenario files -------------------------------------------------------------------------------


@pytest.mark.parametrize("full", MODES)
def test_generated_scenario_files(full):
    @profile("scenario", full)
    @given(scenario_texts())
    def check(text):
        try:
            scenario = parse_scenario(text, "fuzz.toml")
        except Exception as error:  # noqa: BLE001 -- the property: only the project's error
            check_error(error)
            note("scenario", error)
            return
        note("scenario", None)
        assert child_path("/out", scenario.name, "scenario name").parent == Path("/out")  # a safe folder name

    check()


# -- sweep files ----------------------------------------------------------------------------------

BASE_SWEEP = {
    **BASE_SCENARIO,
    "sweep": {"name": "fuzz-sweep", "mode": "grid"},
    "parameters": {"initial.altitude_ft": [1000.0, 2000.0], "initial.airspeed_kts": [90.0, 100.0]},
    "collect": {"results": ["status", "max:aero/alpha-deg"]},
}


@st.composite
def sweep_texts(draw):
    base = copy.deepcopy(BASE_SWEEP)
    mode = draw(st.sampled_from(["grid", "list", "random"]))
    base["sweep"]["mode"] = mode
    base["sweep"]["name"] = draw(st.sampled_from(["fuzz-sweep", "s" * 92, "s" * 93, "s" * 100]))
    if mode == "random":
        base["sweep"].update(seed=draw(st.integers(-5, 10)), cases=draw(st.sampled_from([1, 3, 10**12, 0, -1])))
        base["parameters"] = {"initial.altitude_ft": {"uniform": [1000.0, 2000.0]}}
    return toml_text(draw, draw(mutated(base)))


@pytest.mark.parametrize("full", MODES)
def test_generated_sweep_files(full, tmp_path):
    @profile("sweep", full)
    @given(sweep_texts())
    def check(text):
        try:
            sweep = parse_sweep(text, "fuzz-sweep.toml", tmp_path / "fuzz-sweep.toml")
            cases = sweep.cases() if sweep.case_count <= 20 else []
        except Exception as error:  # noqa: BLE001
            check_error(error)
            note("sweep", error)
            return
        note("sweep", None)
        for case in cases:  # an accepted sweep's cases have folder names
            assert child_path("/out", case.name, "case name").parent == Path("/out")

    check()
    assert list(tmp_path.iterdir()) == []  # reading a sweep writes nothing


# -- reference folders ----------------------------------------------------------------------------

GOOD_TRACE = pd.DataFrame({"time_s": np.arange(0.0, 1.0, 0.1), "aero/alpha-deg": np.linspace(0, 1, 10)})
GOOD_META = ReferenceMeta(scenario="r", origin="sortie", provenance=Provenance.capture(with_jsbsim=False),
                          signals=("aero/alpha-deg",), samples=10, start_s=0.0, end_s=0.9).to_dict()


def _parquet(frame: pd.DataFrame) -> bytes:
    buffer = io.BytesIO()
    frame.to_parquet(buffer, index=False)
    return buffer.getvalue()


GOOD_BYTES = _parquet(GOOD_TRACE)


@st.composite
def trace_bytes(draw):
    kind = draw(st.sampled_from(["good", "empty", "garbage", "cut", "strings", "zero-rows", "no-time", "inf"]))
    if kind == "good":
        return GOOD_BYTES
    if kind == "empty":
        return b""
    if kind == "garbage":
        return draw(st.binary(max_size=64))
    if kind == "cut":
        return GOOD_BYTES[:draw(st.integers(0, len(GOOD_BYTES) - 1))]
    if kind == "strings":
        return _parquet(GOOD_TRACE.assign(**{"aero/alpha-deg": "x"}))
    if kind == "zero-rows":
        return _parquet(GOOD_TRACE.iloc[:0])
    if kind == "no-time":
        return _parquet(GOOD_TRACE[["aero/alpha-deg"]])
    return _parquet(GOOD_TRACE.assign(**{"aero/alpha-deg": np.inf}))


@st.composite
def meta_texts(draw):
    data = draw(mutated(GOOD_META))
    try:
        text = json.dumps(data)
    except RecursionError:
        text = "[" * 5000 + "]" * 5000
    if draw(st.booleans()):
        return text
    return draw(st.sampled_from(["", "{", "[]", "null", "\xff", "[" * 5000 + "]" * 5000, text[:10]]))


@pytest.mark.parametrize("full", MODES)
def test_generated_reference_folders(full, tmp_path_factory):
    @profile("reference", full)
    @given(name=st.one_of(st.just("r"), NAMES), trace=trace_bytes(), meta=meta_texts())
    def check(name, trace, meta):
        store = tmp_path_factory.mktemp("refs")
        folder = store / "r"
        folder.mkdir()
        (folder / TRACE_NAME).write_bytes(trace)
        (folder / META_NAME).write_text(meta, encoding="utf-8", errors="surrogateescape")
        try:
            reference = read_reference(store, name)
        except Exception as error:  # noqa: BLE001
            check_error(error)
            note("reference", error)
            return
        note("reference", None)
        assert reference.trace.columns[0] == "time_s"

    check()


# -- command lines --------------------------------------------------------------------------------

OPTION_VALUES = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1", "0.5", "5", "70000", "65535", "1e400", "x", "", "-",
                     "--", "1,2", "{tmp}/afile", "{tmp}/afile/x", "{tmp}/out", "{tmp}/d", "/proc/none/x", "a\0b"]),
    st.text(max_size=6),
)
COMMAND_OPTIONS = {
    "run": ["--out", "--rrd", "--port", "--quiet", "--live"],
    "sweep": ["--out", "--workers", "--dask", "--json"],
    "check": ["--out", "--junit", "--references", "--update", "--against"],
    "view": ["--rrd", "--port", "--reference"],
    "static-margin": ["--out", "--margins", "--pulse-deg", "--workers"],
    "steady-roll": ["--p-max", "--alphas", "--altitude-ft", "--out", "--axis"],
    "roll-continuation": ["--mach", "--altitude-ft", "--aileron-max-deg", "--out"],
    "bifurcation-example": ["--c1", "--out"],
    "trim": ["--mach", "--altitude-ft", "--gamma-deg", "--heading-deg"],
    "quartic": ["--lateral", "--out", "--help"],
    "smd": ["--mass", "--stiffness", "--damping", "--x0", "--duration", "--out"],
    "servo": ["--amplifier-gain", "--k1", "--tm", "--duration", "--out"],
    "tf-response": ["--num", "--den", "--duration", "--out"],
    "modes": ["--class", "--category", "--no-linearize", "--bare-airframe", "--mapping", "--map", "--max-gap",
              "--out", "--time-offset", "--max-offset", "--error-bars"],
    "freq": ["--class", "--category", "--no-linearize", "--no-plots", "--mapping", "--max-gap", "--out"],
    "compare": ["--mapping", "--map", "--scenario", "--references", "--out", "--junit", "--json"],
    "validate": [],
}


@st.composite
def command_lines(draw):
    command = draw(st.sampled_from(sorted(COMMAND_OPTIONS)))
    argv = [command]
    for _ in range(draw(st.integers(0, 4))):
        argv.append(draw(OPTION_VALUES))
    for _ in range(draw(st.integers(0, 4))):
        option = draw(st.sampled_from(COMMAND_OPTIONS[command] + ["--debug-not", "-x"])) \
            if COMMAND_OPTIONS[command] else "-x"
        argv.append(option)
        if draw(st.booleans()):
            argv.append(draw(OPTION_VALUES))
    return argv


@pytest.mark.parametrize("full", MODES)
def test_generated_command_lines(full, tmp_path, monkeypatch, capsys):
    """The parser and every option type: a valid line reaches the (stubbed) command, any other is exit 2."""
    from sortie.runner import cli

    reached = []
    parser_of = cli._parser

    def stubbed_parser():
        parser = parser_of()
        for action in parser._subparsers._group_actions:
            for sub in action.choices.values():
                sub.set_defaults(handler=lambda args: reached.append(args) or 0)
        return parser

    monkeypatch.setattr(cli, "_parser", stubbed_parser)
    (tmp_path / "afile").write_text("")
    (tmp_path / "d").mkdir()
    before = sorted(p.name for p in tmp_path.iterdir())

    @profile("command", full)
    @given(command_lines())
    def check(argv):
        argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
        try:
            status = cli.main(argv)
        except SystemExit as exit_:
            status = exit_.code
        assert status in (0, 2), (argv, status)
        err = capsys.readouterr().err
        assert "Traceback" not in err
        if status == 2:
            last = err.strip().split("\n")[-1] if err.strip() else ""
            assert ": error: " in last, (argv, err)
            MESSAGES[last] += 1
        CASES["command"] += 1

    check()
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # parsing writes nothing
    assert reached or not full


# -- run folders: links, locks, full disks ------------------------------------------------------------

RUN_PATHS = ["", "trace.parquet", "run.json", "plot.png", "stores.png", "modes.json", "trace.parts", "baseline",
             "stores", "run.lock"]
PATH_KINDS = ["absent", "absent", "file", "folder", "link to a folder outside", "link to a file outside",
              "dangling link"]


def _tree(folder: Path) -> list[tuple[str, bytes]]:
    return sorted((p.relative_to(folder).as_posix(), p.read_bytes() if p.is_file() else b"")
                  for p in folder.rglob("*"))


def _start_a_run(out: Path) -> Path:
    """What a run does before and after its flight, without JSBSim: run directory, lock, clear, record, trace."""
    from sortie.runner.record.run_directory import clear_run_directory, make_run_dir
    from sortie.runner.record.run_lock import own_run_directory
    from sortie.runner.record.run_record import RunRecord
    from sortie.runner.record.trace_writer import TraceWriter

    run_dir = make_run_dir(child_path(out, "r", "scenario name"))
    with own_run_directory(run_dir):
        clear_run_directory(run_dir)
        record = RunRecord("r", None, {}, "", "c172p", "c172p.xml", Provenance.capture(with_jsbsim=False))
        record.write(run_dir)
        with TraceWriter(run_dir, ("time_s", "x"), rows_per_chunk=3) as writer:
            for i in range(7):
                writer.append((0.1 * i, float(i)))
        record.status = "completed"
        record.write(run_dir)
    return run_dir


@pytest.mark.parametrize("full", MODES)
def test_generated_links_in_run_folders(full, tmp_path_factory):
    """Whatever is a link where a run writes: refused with one line, and nothing outside --out is touched."""
    @profile("links", full)
    @given(layout=st.dictionaries(st.sampled_from(RUN_PATHS), st.sampled_from(PATH_KINDS), max_size=4))
    def check(layout):
        root = tmp_path_factory.mktemp("links")
        outside, out = root / "outside", root / "out"
        (outside / "folder").mkdir(parents=True)
        (outside / "folder" / "keep").write_text("keep")
        (outside / "file").write_text("file")
        run_dir = out / "r"
        for name, kind in sorted(layout.items(), key=lambda item: item[0] != ""):  # the run directory first
            path = run_dir / name if name else run_dir
            if kind == "absent" or (name and (run_dir.is_symlink() or run_dir.is_file())):
                continue
            path.parent.mkdir(parents=True, exist_ok=True)
            if kind == "file":
                path.write_text("old")
            elif kind == "folder":
                path.mkdir()
            else:
                os.symlink({"link to a folder outside": outside / "folder", "link to a file outside": outside / "file",
                            "dangling link": outside / "missing"}[kind], path)
        before = _tree(outside)
        links = [p for p in [run_dir, *(run_dir / n for n in RUN_PATHS if n)] if p.is_symlink()]
        try:
            _start_a_run(out)
        except Exception as error:  # noqa: BLE001 -- the property: only the project's error
            check_error(error)
            assert links or "is a symbolic link" not in str(error), error  # a link is refused, not followed
            note("links", error)
        else:
            assert not links, links
            note("links", None)
        assert _tree(outside) == before

    check()


LOCK_TEXTS = st.one_of(
    st.sampled_from(["", "{", "[]", "null", "garbage", "\xff\xfe"]),
    st.builds(lambda pid, host, started: json.dumps({"pid": pid, "host": host, "started_utc": started}),
              st.one_of(st.sampled_from(["own", "dead", 0, -1, "x", None, True, 2**40]), st.integers()),
              st.sampled_from(["here", "elsewhere.invalid", None, 7]),
              st.sampled_from(["2026-01-01T00:00:00+00:00", None, "x"])),
)


def _dead_pid() -> int:
    import subprocess
    import sys

    process = subprocess.Popen([sys.executable, "-c", "pass"])
    process.wait()
    return process.pid


@pytest.mark.parametrize("full", MODES)
def test_generated_run_locks(full, tmp_path_factory):
    """Any run.lock: a live owner is refused (with the command that clears the lock), anything else is
    taken over; the lock never outlives the run and never wedges the folder."""
    import socket

    from sortie.runner.record.run_lock import UNREADABLE_LOCK_STALE_S, own_run_directory, owner_alive

    dead = _dead_pid()

    @profile("locks", full)
    @given(text=LOCK_TEXTS, age_s=st.sampled_from([0.0, UNREADABLE_LOCK_STALE_S + 1, 1e6]))
    def check(text, age_s):
        text = text.replace('"own"', str(os.getpid())).replace('"dead"', str(dead)).replace(
            '"here"', json.dumps(socket.gethostname()))
        run_dir = tmp_path_factory.mktemp("lock")
        lock = run_dir / "run.lock"
        lock.write_text(text, encoding="utf-8", errors="surrogateescape")
        then = lock.stat().st_mtime - age_s
        os.utime(lock, (then, then))
        try:
            owner = json.loads(text)
        except ValueError:
            owner = None
        live = isinstance(owner, dict) and owner_alive(owner)
        unreadable_and_fresh = not isinstance(owner, dict) and age_s < UNREADABLE_LOCK_STALE_S
        try:
            with own_run_directory(run_dir):
                assert json.loads(lock.read_text())["pid"] == os.getpid()
        except Exception as error:  # noqa: BLE001
            check_error(error)
            assert live or unreadable_and_fresh, (text, age_s, error)
            assert f"remove the lock: rm {lock}" in str(error)
            assert lock.read_text(encoding="utf-8", errors="surrogateescape") == text  # refused: left as it was
            note("locks", error)
            return
        assert not (live or unreadable_and_fresh), (text, age_s)
        assert not lock.exists()
        note("locks", None)

    check()


@pytest.mark.parametrize("full", MODES)
def test_generated_disks_that_fill_up(full, tmp_path_factory):
    """The disk fills up after any number of bytes: the error names the file, says "no space left on
    device", and every file under its final name is whole (the old one or the new one)."""
    import contextlib

    import sortie.io as sortie_io
    from sortie.errors import OutputError
    from sortie.runner.record.trace_writer import read_trace

    class Disk:
        """A disk with ``budget`` bytes free, for the files sortie opens (``atomic_write``, the lock)."""

        def __init__(self, budget: int):
            self.budget = budget

        def fdopen(self, fd, mode="r", *args, **kwargs):
            disk = self

            class Limited(io.BufferedWriter):
                def write(self, data):
                    disk.budget -= len(data)
                    if disk.budget < 0:
                        raise OSError(28, "No space left on device")
                    return super().write(data)

            binary = Limited(io.FileIO(fd, "wb", closefd=True))
            return binary if "b" in mode else io.TextIOWrapper(binary, encoding=kwargs.get("encoding", "utf-8"))

    @profile("disk", full)
    @given(budget=st.integers(0, 40_000))
    def check(budget):
        out = tmp_path_factory.mktemp("disk")
        disk = Disk(budget)
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(sortie_io.os, "fdopen", disk.fdopen)
            try:
                run_dir = _start_a_run(out)
            except Exception as error:  # noqa: BLE001
                check_error(error)
                assert isinstance(error, OutputError) and ": no space left on device; expected room" in str(error)
                assert str(out) in str(error)
                note("disk", error)
            else:
                note("disk", None)
                assert len(read_trace(run_dir)) == 7
        run_dir = out / "r"
        assert not list(out.rglob(".*.tmp"))  # no half-written file
        with contextlib.suppress(FileNotFoundError):
            json.loads((run_dir / "run.json").read_text())  # whole
        with contextlib.suppress(FileNotFoundError):
            trace = read_trace(run_dir)  # whole chunks: a prefix of the rows
            assert list(trace["x"]) == [float(i) for i in range(len(trace))]

    check()


def test_zz_report_the_counts(capsys):
    """Print how many cases ran and how many distinct error messages they produced (run with -s)."""
    with capsys.disabled():
        shapes = {shape_of(m) for m in MESSAGES}
        print(f"\nfuzz: {sum(CASES.values())} generated cases ({dict(CASES)}); "
              f"{len(MESSAGES)} distinct error messages, {len(shapes)} distinct shapes")
    assert sum(CASES.values()) >= len(CASES)
