"""Sweeps: one scenario flown over many conditions, in parallel, into one table.

A sweep file (TOML, documented in ``docs/sweeps.md``) names a base scenario, the parameters to
vary -- key paths into the scenario's TOML with their values (a grid, zipped lists, or random
draws with a seed) -- and the scalar results to collect from each run. :func:`run_sweep` flies
every case on local processes or on a Dask cluster, always through the same pure function
:func:`run_case`, so both give the same table: ``<out>/<sweep name>/results.parquet``, one row per
case, with each case's run directory under ``<out>/<sweep name>/cases/``.

A case that cannot be built, flown or analysed is a row with status ``"error"`` (or the run's
``"failed"``) and its error; the sweep goes on.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import copy
import dataclasses
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import re
import signal
import threading
import time
import tomllib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from sortie.errors import OutputError, ScenarioError, SweepError
from sortie.io import child_path, jsonable, make_dir, write_json, write_parquet, write_text
from sortie.limits import MAX_SWEEP_CASES
from sortie.provenance import Provenance
from sortie.schema import FOLDER_NAME_MAX_CHARS, Reader, join_names, parse_toml, read_text, show_value
from sortie.trace import TIME_COLUMN

if TYPE_CHECKING:
    from sortie.analysis.field_performance import PowerLawFit

SWEEP_MODES = ("grid", "list", "random")
DISTRIBUTIONS = ("uniform", "normal", "choice")
STATISTICS = ("max", "min", "mean", "initial", "final")  # "max:SIGNAL" ...: over the logged trace
RUN_RESULTS = ("status", "stop_reason", "end_time_s")  # straight from the run record
RESULTS_FILE = "results.parquet"
SUMMARY_PLOT_FILE = "summary.png"
SWEEP_RECORD_FILE = "sweep.json"
CASES_DIR = "cases"
CASE_SUFFIX_CHARS = 8  # "-0042" .. "-9999999": a case's name is its sweep's and its index
CASE_SCENARIO_FILE = "scenario.toml"  # the case's scenario as flown, in its run directory
TIMING_COLUMNS = ("wall_time_s",)  # differ from run to run; everything else is reproducible

_SWEEP_KEYS = {"name": True, "scenario": False, "description": False, "mode": False, "seed": False, "cases": False}
_TOP_KEYS = {"sweep": True, "parameters": True, "collect": False, "scaling": False}
_SCALING_KEYS = {"x": True, "y": True, "expected_exponent": True, "x_label": False, "y_label": False}
SCALING_PLOT_FILE = "scaling.png"
_COLLECT_KEYS = {"results": False}
_SEGMENT_RE = re.compile(r'(?:(?P<bare>[A-Za-z0-9_\-]+)|"(?P<quoted>(?:[^"\\]|\\.)*)")(?P<index>(?:\[\d+\])*)(?P<dot>\.|$)')


# --------------------------------------------------------------------------------------------
# The sweep file


@dataclass(frozen=True)
class Parameter:
    """One swept key path: its listed values, or a distribution to draw from (random mode)."""

    key_path: str  # e.g. "inputs[0].amplitude_deg"
    values: tuple[Any, ...] = ()  # grid and list modes
    distribution: str | None = None  # random mode: one of DISTRIBUTIONS
    arguments: tuple[Any, ...] = ()  # uniform (low, high); normal (mean, std); choice (values...)
    fixed: bool = False  # written as a single value, not a list: the same in every case


@dataclass(frozen=True)
class SweepCase:
    """One case: its index, the scenario name it flies under, its parameter values and scenario text."""

    index: int
    name: str
    parameters: Mapping[str, Any]
    scenario_text: str
    results: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"index": self.index, "name": self.name, "parameters": dict(self.parameters),
                "scenario_text": self.scenario_text, "results": list(self.results)}


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file."""

    name: str
    description: str
    mode: str  # one of SWEEP_MODES
    seed: int | None  # random mode
    case_count: int  # how many cases the sweep expands to
    parameters: tuple[Parameter, ...]
    results: tuple[str, ...]  # collected result specifications, in the table's column order
    base: Mapping[str, Any]  # the base scenario's TOML data
    scenario_path: Path | None  # the base scenario's file (None: embedded in the sweep file)
    source_path: Path | None
    source_text: str
    scaling: Mapping[str, Any] | None = None  # [scaling]: a power law y ~ x^p to fit and plot

    def sweep_hash(self) -> str:
        """SHA-256 of the sweep file's text and the base scenario's data."""
        blob = self.source_text + "\n" + dump_toml(self.base)
        return hashlib.sha256(blob.encode("utf-8")).hexdigest()

    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.key_path for p in self.parameters)

    def columns(self) -> tuple[str, ...]:
        """The results table's columns, in order."""
        extra = tuple(r for r in self.results if r not in ("status", "stop_reason"))
        return ("case", "name", *self.parameter_names(), "status", "stop_reason", *extra,
                "error", "run_dir", *TIMING_COLUMNS)

    def cases(self) -> tuple[SweepCase, ...]:
        """Every case, in index order (random draws are reproducible from the seed)."""
        rows = expand_parameters(self.mode, self.parameters, self.case_count, self.seed)
        cases = []
        for index, values in enumerate(rows):
            name = f"{self.name}-{index:04d}"
            data = copy.deepcopy(dict(self.base))
            for key_path, value in values.items():
                set_key_path(data, key_path, value, self._where())
            data["scenario"]["name"] = name
            cases.append(SweepCase(index, name, values, dump_toml(data), self.results))
        return tuple(cases)

    def _where(self) -> str:
        return str(self.source_path) if self.source_path else f"<sweep {self.name!r}>"


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; its ``sweep.scenario`` is relative to the file.

    Raises
    ------
    SweepError
        The file cannot be read, is not TOML, or has an unknown, missing, ill-typed or
        inconsistent key; the message names the file, the key path, the value and the choices.
    ScenarioError
        The base scenario is invalid.
    """
    return parse_sweep(read_text(path, SweepError, "sweep file"), str(path), Path(path))


def parse_sweep(text: str, source: str = "<string>", source_path: Path | None = None) -> Sweep:
    """Validate a sweep given as TOML text; a relative ``sweep.scenario`` is taken from ``source_path``'s
    folder (the working directory without one). Raises as :func:`load_sweep`."""
    from sortie.runner.scenario.parse import load_scenario, parse_scenario

    data = parse_toml(text, source, SweepError)
    reader = Reader(source, SweepError)
    embedded = "scenario" in data  # a [sweep] inside a scenario file: the scenario's keys are its own
    reader.table(data, "", _TOP_KEYS, "the sweep file", others=embedded)
    head = reader.table(data["sweep"], "sweep", _SWEEP_KEYS, "[sweep]")
    reader.mapping(data["parameters"], "parameters", "a table of key path = values")
    name = reader.folder_name(head, "name", "sweep")
    if len(name) > FOLDER_NAME_MAX_CHARS - CASE_SUFFIX_CHARS:  # its cases are <name>-<NNNN>, folder names too
        raise reader.bad_value("sweep.name", name, f"is too long ({len(name)} characters)",
                               f"at most {FOLDER_NAME_MAX_CHARS - CASE_SUFFIX_CHARS} characters, so that the case "
                               f"names <name>-<NNNN> are folder names")
    description = reader.string(head, "description", "sweep", "", non_empty=False)
    mode = reader.choice(head, "mode", "sweep", SWEEP_MODES, "grid")
    for key in ("seed", "cases"):
        if key in head and mode != "random":
            raise reader.fail(f"sweep.{key}", f"value {show_value(head[key])}: {key!r} applies only to mode = 'random'")
        if key not in head and mode == "random":
            raise reader.fail(f"sweep.{key}", f"missing required key {key!r} (mode = 'random')")
    seed = reader.integer(head, "seed", "sweep", None, low=0)
    cases = reader.integer(head, "cases", "sweep", None, low=1)

    if embedded:
        if "scenario" in head:
            raise reader.fail("sweep.scenario", f"value {show_value(head['scenario'])}: this file is itself the "
                              "scenario (it has a [scenario] table); drop sweep.scenario")
        base_data = {k: v for k, v in data.items() if k not in _TOP_KEYS}
        base = parse_scenario(dump_toml(base_data), source)
        scenario_path = None
    else:
        if "scenario" not in head:
            raise reader.fail("sweep.scenario", "missing required key 'scenario' (the base scenario file)")
        scenario_file = reader.string(head, "scenario", "sweep", expected="the base scenario's file")
        folder = source_path.parent if source_path is not None else Path.cwd()
        scenario_path = (folder / scenario_file).resolve()
        base = load_scenario(scenario_path)
        base_data = tomllib.loads(base.source_text)

    parameters = _parameters(data["parameters"], mode, reader)
    case_count = _case_count(parameters, mode, cases, reader)
    results = _results(data.get("collect", {}), reader)
    scaling = _scaling(data["scaling"], parameters, results, reader) if "scaling" in data else None
    sweep = Sweep(name=name, description=description, mode=mode, seed=seed, case_count=case_count,
                  parameters=parameters, results=results, base=base_data, scenario_path=scenario_path,
                  source_path=source_path, source_text=text, scaling=scaling)
    _check_key_paths(sweep, reader, str(scenario_path) if scenario_path else source)
    _check_field_performance_results(results, base, reader)
    return sweep


def _parameters(table: Mapping[str, Any], mode: str, reader: Reader) -> tuple[Parameter, ...]:
    flat = dict(_flatten_parameters(table, ""))
    if not flat:
        raise reader.fail("parameters", "no parameters: give at least one key path and its values")
    parameters = []
    for key_path, spec in flat.items():
        where = f"parameters.{_quote(key_path)}"
        parse_key_path(key_path, where, reader.source)
        if key_path == "scenario.name":
            raise reader.fail(where, "the sweep names each case itself (<sweep name>-<index>); "
                              "scenario.name cannot be swept")
        if not isinstance(spec, (list, dict)):  # a fixed value: the same in every case
            parameters.append(Parameter(key_path, values=(spec,), fixed=True))
        elif mode == "random":
            reader.mapping(spec, where, "a distribution (mode = 'random'): { uniform = [low, high] }, "
                           "{ normal = [mean, std] } or { choice = [values...] }")
            if len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
                raise reader.bad_value(where, spec, "is not one distribution", f"one of {join_names(DISTRIBUTIONS)}")
            (distribution, arguments), = spec.items()
            parameters.append(Parameter(key_path, distribution=distribution,
                                        arguments=_distribution_arguments(distribution, arguments, where, reader)))
        else:
            if not isinstance(spec, list) or not spec:
                raise reader.bad_value(where, spec, "is not a non-empty list of values",
                                       f"a list (mode = {mode!r}; distributions need mode = 'random')")
            parameters.append(Parameter(key_path, values=tuple(spec)))
    return tuple(parameters)


def _flatten_parameters(table: Mapping[str, Any], prefix: str):
    """Key paths written as nested TOML tables (``initial.mach = [...]`` unquoted) joined again."""
    for key, value in table.items():
        path = f"{prefix}.{_quote(key)}" if prefix else key
        if isinstance(value, dict) and not (len(value) == 1 and next(iter(value)) in DISTRIBUTIONS):
            yield from _flatten_parameters(value, path)
        else:
            yield path, value


def _distribution_arguments(distribution: str, arguments: Any, where: str, reader: Reader) -> tuple:
    where = f"{where}.{distribution}"
    if distribution == "choice":
        values = reader.as_array(arguments, where, "a non-empty list of values")
        if not values:
            raise reader.bad_value(where, values, "is empty", "a non-empty list of values")
        return tuple(values)
    expected = "[low, high] with low < high" if distribution == "uniform" else "[mean, std] with std >= 0"
    first, second = reader.numbers(arguments, where, 2, expected)
    if not (first < second if distribution == "uniform" else second >= 0):
        raise reader.bad_value(where, arguments, "is out of range", expected)
    return first, second


def _case_count(parameters: Sequence[Parameter], mode: str, cases: int | None, reader: Reader) -> int:
    count = _uncapped_case_count(parameters, mode, cases, reader)
    where, value = ("sweep.cases", cases) if mode == "random" else ("parameters", f"{mode} of {count} cases")
    reader.within(MAX_SWEEP_CASES, count, where, value, f"at most {MAX_SWEEP_CASES.value():g} cases")
    return count


def _uncapped_case_count(parameters: Sequence[Parameter], mode: str, cases: int | None, reader: Reader) -> int:
    if mode == "random":
        return cases
    if mode == "grid":
        return math.prod(len(p.values) for p in parameters)
    lengths = {p.key_path: len(p.values) for p in parameters if not p.fixed}
    if not lengths:
        return 1
    if len(set(lengths.values())) > 1:
        raise reader.fail("parameters", "mode = 'list' zips the lists, which must have equal lengths; got "
                          + ", ".join(f"{k}: {n}" for k, n in lengths.items()))
    return next(iter(lengths.values()))


def _scaling(table: Any, parameters: tuple[Parameter, ...], results: tuple[str, ...],
             reader: Reader) -> Mapping[str, Any]:
    """``[scaling]``: two columns of the results table (parameters or collected results) and the
    exponent a formula predicts for y ~ x^p (e.g. the manual's S_LO ~ W^2)."""
    reader.table(table, "scaling", _SCALING_KEYS, "[scaling]")
    columns = [p.key_path for p in parameters] + [r for r in results if r not in ("status", "stop_reason")]
    for key in ("x", "y"):
        if table[key] not in columns:
            raise reader.bad_value(f"scaling.{key}", table[key], "is not a column of the results",
                                   f"a parameter or a collected result: {join_names(columns)}")
    return MappingProxyType({
        "x": table["x"], "y": table["y"], "expected_exponent": reader.number(table, "expected_exponent", "scaling"),
        "x_label": reader.string(table, "x_label", "scaling", table["x"], non_empty=False),
        "y_label": reader.string(table, "y_label", "scaling", table["y"], non_empty=False),
    })


def _check_field_performance_results(results: tuple[str, ...], base, reader: Reader) -> None:
    """``field_performance.*`` results need a base scenario with [field_performance] and a key its
    report has (checked now, not after every case has flown)."""
    from sortie.runner.studies.field_performance import report_key_problem

    for i, spec in enumerate(results):
        if not spec.startswith("field_performance."):
            continue
        if base.field_performance is None:
            raise reader.fail(f"collect.results[{i}]",
                              f"value {spec!r}: the base scenario has no [field_performance] table")
        problem = report_key_problem(base.field_performance.kind, spec[len("field_performance."):])
        if problem:
            raise reader.fail(f"collect.results[{i}]", f"value {spec!r}: {problem}")


def _results(table: Any, reader: Reader) -> tuple[str, ...]:
    reader.table(table, "collect", _COLLECT_KEYS, "[collect]")
    results = reader.strings(table, "results", "collect", "a result specification")
    for i, spec in enumerate(results):
        problem = result_spec_problem(spec)
        if problem:
            raise reader.fail(f"collect.results[{i}]", f"value {spec!r}: {problem}")
    if len(set(results)) != len(results):
        raise reader.bad_value("collect.results", list(results), "lists a result twice", "each result once")
    return results


def result_spec_problem(spec: str) -> str:
    """What is wrong with a result specification ("" when it is valid)."""
    from sortie.analysis.identification import LATERAL, LONGITUDINAL, ModeFit

    choices = (f"valid: {join_names(RUN_RESULTS)}, 'trim.<key>' (e.g. trim.alpha_deg, trim.commands.fcs/throttle-cmd-norm), "
               "'field_performance.<key>' (e.g. field_performance.measured.ground_roll_m), "
               "'modes.<mode>.<field>', '<statistic>:<signal>' with statistic one of "
               f"{join_names(STATISTICS)}, 'event:<event name>', 'at:<event name>:<signal>'")
    if spec in RUN_RESULTS:
        return ""
    if spec.startswith("trim."):
        return "" if spec[5:] else f"no trim key; {choices}"
    if spec.startswith("field_performance."):
        return "" if spec[18:] else f"no field-performance key; {choices}"
    if spec.startswith("modes."):
        mode_names = [name for axis in (LONGITUDINAL, LATERAL) for name, _ in axis["modes"]]
        fields = [f.name for f in dataclasses.fields(ModeFit) if f.name not in ("name", "kind", "excited", "flags", "output_set_spread")]
        mode, _, field = spec[6:].rpartition(".")
        if mode not in mode_names:
            return f"unknown mode {mode!r}; valid modes: {join_names(mode_names)}"
        if field not in fields:
            return f"unknown mode field {field!r}; valid fields: {join_names(fields)}"
        return ""
    kind, colon, rest = spec.partition(":")
    if colon and kind in STATISTICS + ("event",) and rest:
        return ""
    if colon and kind == "at" and rest.count(":") >= 1 and all(rest.rpartition(":")[::2]):
        return ""
    return f"not a result specification; {choices}"


def _check_key_paths(sweep: Sweep, reader: Reader, scenario_source: str) -> None:
    """Each key path must lead into the base scenario and end on a key the scenario file takes."""
    from sortie.runner.scenario.parse import parse_scenario

    for parameter in sweep.parameters:
        where = f"parameters.{_quote(parameter.key_path)}"
        value = parameter.values[0] if parameter.values else _first_draw(parameter)
        data = copy.deepcopy(dict(sweep.base))
        set_key_path(data, parameter.key_path, value, reader.source, where=where, scenario=scenario_source)
        try:
            parse_scenario(dump_toml(data), scenario_source)
        except ScenarioError as exc:
            if "unknown key" in str(exc):
                raise reader.fail(where, f"key path {parameter.key_path!r} is not a key of the scenario: {exc}") from None
            # any other problem belongs to the cases with that value: recorded per case


def _first_draw(parameter: Parameter) -> Any:
    if parameter.distribution == "choice":
        return parameter.arguments[0]
    return float(parameter.arguments[0])


def expand_parameters(mode: str, parameters: Sequence[Parameter], cases: int | None = None,
                      seed: int | None = None) -> list[dict[str, Any]]:
    """Each case's parameter values, in case order.

    grid: the cartesian product, the first parameter varying slowest; list: the lists zipped;
    random: ``cases`` draws of every parameter, in file order, from ``numpy.random.default_rng(seed)``.
    """
    names = [p.key_path for p in parameters]
    if mode == "grid":
        return [dict(zip(names, combo)) for combo in itertools.product(*(p.values for p in parameters))]
    if mode == "list":
        count = max((len(p.values) for p in parameters if not p.fixed), default=1)
        lists = [p.values * count if p.fixed else p.values for p in parameters]
        return [dict(zip(names, combo)) for combo in zip(*lists, strict=True)]
    if mode != "random":
        raise SweepError(f"unknown sweep mode {mode!r}; valid: {join_names(SWEEP_MODES)}")
    rng = np.random.default_rng(seed)
    columns = []
    for p in parameters:
        if p.fixed:
            columns.append([p.values[0]] * cases)
        elif p.distribution == "uniform":
            columns.append([float(v) for v in rng.uniform(p.arguments[0], p.arguments[1], cases)])
        elif p.distribution == "normal":
            columns.append([float(v) for v in rng.normal(p.arguments[0], p.arguments[1], cases)])
        else:
            columns.append([p.arguments[int(i)] for i in rng.integers(0, len(p.arguments), cases)])
    return [dict(zip(names, combo)) for combo in zip(*columns)]


# --------------------------------------------------------------------------------------------
# Key paths and TOML text


def parse_key_path(key_path: str, where: str = "", source: str = "<sweep>") -> list[str | int]:
    """``initial.cg_shift_x_in`` -> ["initial", "cg_shift_x_in"]; ``inputs[0].amplitude_deg`` ->
    ["inputs", 0, "amplitude_deg"]; quoted keys (``initial.properties."ic/gamma-deg"``) as in TOML."""
    steps: list[str | int] = []
    position = 0
    while position < len(key_path):
        match = _SEGMENT_RE.match(key_path, position)
        if not match or (match.group("dot") == "." and match.end() == len(key_path)):
            raise SweepError(f"{source}: {where or 'key path'}: {key_path!r} is not a key path "
                             "(keys joined by '.', array indexes as [N], e.g. inputs[0].amplitude_deg)")
        steps.append(match.group("bare") if match.group("bare") is not None
                     else json.loads(f'"{match.group("quoted")}"'))
        steps += [int(i) for i in re.findall(r"\[(\d+)\]", match.group("index"))]
        position = match.end()
    if not steps:
        raise SweepError(f"{source}: {where or 'key path'}: empty key path")
    return steps


def set_key_path(data: dict, key_path: str, value: Any, source: str = "<sweep>", *, where: str = "",
                 scenario: str = "the scenario") -> None:
    """Set ``value`` at ``key_path`` in TOML data; every table and array on the way must exist.

    Raises
    ------
    SweepError
        A step of the path is not in the data; the message names the step and what is there.
    """
    steps = parse_key_path(key_path, where, source)
    node: Any = data
    walked = ""
    for i, step in enumerate(steps):
        last = i == len(steps) - 1
        label = f"{source}: {where or key_path}: key path {key_path!r}"
        if isinstance(step, int):
            if not isinstance(node, list):
                raise SweepError(f"{label}: {walked or 'the top'} is not an array in {scenario}")
            if step >= len(node):
                raise SweepError(f"{label}: {walked} has {len(node)} element(s) in {scenario}; "
                                 f"valid indexes 0-{len(node) - 1}" if node else f"{label}: {walked} is empty in {scenario}")
        else:
            if not isinstance(node, dict):
                raise SweepError(f"{label}: {walked} is not a table in {scenario}")
            if step not in node and not last:
                raise SweepError(f"{label}: no {step!r} in {walked or 'the scenario'} of {scenario}; "
                                 f"keys there: {join_names(node)}")
        if last:
            node[step] = value
        else:
            node = node[step]
            walked += f"[{step}]" if isinstance(step, int) else (f".{_quote(step)}" if walked else _quote(step))


def dump_toml(data: Mapping[str, Any]) -> str:
    """TOML text for plain data (tables, arrays, strings, numbers, booleans), read back equal by tomllib.

    Top-level tables and arrays of tables get headers; anything nested deeper is inline.
    """
    lines: list[str] = []
    tables, arrays = [], []
    for key, value in data.items():
        if isinstance(value, Mapping):
            tables.append((key, value))
        elif isinstance(value, list) and value and all(isinstance(v, Mapping) for v in value):
            arrays.append((key, value))
        else:
            lines.append(f"{_toml_key(key)} = {_toml_value(value)}")
    for key, table in tables:
        lines += ["", f"[{_toml_key(key)}]"] + [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in table.items()]
    for key, items in arrays:
        for item in items:
            lines += ["", f"[[{_toml_key(key)}]]"] + [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in item.items()]
    return "\n".join(lines).lstrip("\n") + "\n"


def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_\-]+", key) else _toml_string(key)


def _toml_string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + " }" if value else "{}"
    raise SweepError(f"cannot write {type(value).__name__} value {show_value(value)} as TOML")


# --------------------------------------------------------------------------------------------
# One case


def run_case(case: Mapping[str, Any], out_dir: str) -> dict[str, Any]:
    """Build, fly and measure one case; never raises: a failure is the row's status and error.

    Pure and picklable, the same function on local processes and on Dask workers. ``case`` is
    :meth:`SweepCase.to_dict`; the run directory is ``out_dir/cases/<case name>``.

    Returns
    -------
    dict
        The row: case, name, parameters, status, stop_reason, results, error, run_dir (relative
        to ``out_dir``), wall_time_s.
    """
    started = time.perf_counter()
    row: dict[str, Any] = {"case": int(case["index"]), "name": case["name"], **case["parameters"],
                           "status": "error", "stop_reason": None}
    results = [r for r in case["results"] if r not in ("status", "stop_reason")]
    row.update({r: math.nan for r in results})
    row["error"] = None
    run_dir = child_path(Path(out_dir) / CASES_DIR, case["name"], "case name")
    row["run_dir"] = str(Path(CASES_DIR) / case["name"])
    errors = []
    try:
        from sortie.runner.run import fly_baseline, run_scenario
        from sortie.runner.scenario.parse import parse_scenario
        from sortie.runner.studies.field_performance import add_field_performance

        run_dir.mkdir(parents=True, exist_ok=True)
        write_text(run_dir / CASE_SCENARIO_FILE, case["scenario_text"], durable=False)  # as the run's own files
        scenario = parse_scenario(case["scenario_text"], f"sweep case {case['name']}")
        result = run_scenario(scenario, run_dir.parent, after=(add_field_performance, fly_baseline))
        record = result.record
        row["status"], row["stop_reason"] = str(record.status), record.stop_reason
        if record.status == "failed":
            errors.append(record.stop_reason.removeprefix("error: "))
        else:
            context = _CaseContext(record, result.trace, result.baseline.trace if result.baseline else None)
            for spec in results:
                try:
                    row[spec] = _collect(spec, context)
                except _ModesFailed as exc:
                    errors += [] if str(exc) in errors else [str(exc)]
                except Exception as exc:  # noqa: BLE001 -- one result's failure is recorded, the rest go on
                    errors.append(f"{spec}: {type(exc).__name__}: {exc}")
            if errors:
                row["status"] = "error"
    except Exception as exc:  # noqa: BLE001 -- the case fails, not the sweep
        errors.append(f"{type(exc).__name__}: {exc}")
        row["status"] = "error"
    row["error"] = "; ".join(errors) if errors else None
    row["wall_time_s"] = time.perf_counter() - started
    return row


class _ModesFailed(Exception):
    """The case's mode identification failed (one error for every modes.* result)."""


class _CaseContext:
    """A flown case as its results are collected: the run record, the trace, the baseline run's
    trace (None without one), all in memory; the modes identified once, on first use."""

    def __init__(self, record, trace: pd.DataFrame, baseline: pd.DataFrame | None) -> None:
        self.record, self.trace, self.baseline = record, trace, baseline
        self._modes = None

    def modes(self) -> dict[str, dict]:
        if self._modes is None:
            # imported here, not with the module: a Dask worker that imports jsbsim while it
            # unpickles a task loses what JSBSim's trimmer prints (measured: the stop reason of
            # a failed trim then lacks the trimmer's words)
            from sortie.runner.studies.mode_analysis import analyse_modes

            try:
                analysis = analyse_modes(self.trace, baseline=self.baseline, linearize=False).to_dict()
                self._modes = {m["name"]: m for e in analysis["estimates"] for m in e["modes"]}
            except Exception as exc:  # noqa: BLE001 -- recorded once for all of the case's mode results
                self._modes = _ModesFailed(f"modes: {type(exc).__name__}: {exc}")
        if isinstance(self._modes, _ModesFailed):
            raise self._modes
        return self._modes

    def signal(self, name: str) -> pd.Series:
        if name not in self.trace.columns:
            raise KeyError(f"signal {name!r} is not in the trace; log it (scenario log.add)")
        return self.trace[name]

    def event_time_s(self, name: str) -> float:
        times = [e.time_s for e in self.record.events if e.name == name]
        return float(times[0]) if times else math.nan


def _collect(spec: str, context: _CaseContext) -> float:
    record = context.record
    if spec == "end_time_s":
        return _number(record.end_time_s, spec)
    if spec.startswith("trim."):
        node: Any = record.trim or {}
        steps = spec[5:].split(".")
        if len(steps) == 1 and steps[0] not in node:
            node = node.get("state", {})
        for step in steps:
            if not isinstance(node, Mapping) or step not in node:
                raise KeyError(f"no {step!r} in the trim result")
            node = node[step]
        return _number(node, spec)
    if spec.startswith("field_performance."):
        report = record.field_performance.to_dict() if record.field_performance is not None else {}
        if "error" in report:
            raise KeyError(f"no field-performance figures: {report['error']}")
        return _number(_walk(report, spec[18:].split("."), "the field-performance report"), spec)
    if spec.startswith("modes."):
        mode, _, field = spec[6:].rpartition(".")
        found = context.modes().get(mode)
        return math.nan if found is None or not found.get("excited", True) else _number(found.get(field), spec)
    kind, _, rest = spec.partition(":")
    if kind == "event":
        return context.event_time_s(rest)
    if kind == "at":
        event, _, name = rest.rpartition(":")
        t = context.event_time_s(event)
        series = context.signal(name)
        return math.nan if math.isnan(t) else float(np.interp(t, context.trace[TIME_COLUMN], series))
    values = context.signal(rest).to_numpy(dtype=float)
    if values.size == 0:
        return math.nan
    return float({"max": np.max, "min": np.min, "mean": np.mean,
                  "initial": lambda v: v[0], "final": lambda v: v[-1]}[kind](values))


def _walk(node: Any, steps: list[str], what: str) -> Any:
    """Follow dotted ``steps`` into nested mappings; a key may itself hold dots
    (``distance_to_clear_m.50.0``): the shortest run of steps that names a key is taken."""
    i = 0
    while i < len(steps):
        for j in range(i + 1, len(steps) + 1):
            key = ".".join(steps[i:j])
            if isinstance(node, Mapping) and key in node:
                node, i = node[key], j
                break
        else:
            raise KeyError(f"no {steps[i]!r} in {what}")
    return node


def _number(value: Any, spec: str) -> float:
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise TypeError(f"{spec} is {show_value(value)}, not a number")
    return float(value)


# --------------------------------------------------------------------------------------------
# The sweep


@dataclass(frozen=True)
class SweepScaling:
    """The ``[scaling]`` power law y ~ x^p fitted to the cases that gave both values."""

    x: str  # a column of the results
    y: str
    expected_exponent: float  # what the formula predicts
    fit: PowerLawFit | None  # None: not fitted (``error`` says why)
    error: str | None = None
    plot_path: Path | None = None

    def to_dict(self) -> dict:
        """As in ``sweep.json``: x, y, expected_exponent, then the fit's fields (or the error) and the plot."""
        entry = {"x": self.x, "y": self.y, "expected_exponent": self.expected_exponent}
        entry.update({"error": self.error} if self.fit is None else self.fit.to_dict())
        if self.plot_path is not None:
            entry["plot"] = self.plot_path
        return jsonable(entry)


@dataclass(frozen=True)
class SweepRecord:
    """What produced a sweep's table (``sweep.json``)."""

    sweep_name: str
    sweep_path: Path | None  # the sweep file (None: given as text)
    sweep_hash: str
    scenario_path: Path | None  # the base scenario's file (None: embedded in the sweep file)
    mode: str
    seed: int | None
    cases: int
    parameters: tuple[str, ...]  # the swept key paths
    results: tuple[str, ...]  # the collected result specifications
    status_counts: Mapping[str, int]  # cases per status
    executor: str  # "local processes (N)" or "dask <address>"
    provenance: Provenance
    wall_time_s: float  # flying and tabulating the cases
    summary_plot: Path | None = None
    scaling: SweepScaling | None = None  # only with a [scaling] table

    def to_dict(self) -> dict:
        data = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        if self.scaling is None:
            del data["scaling"]
        return jsonable(data)


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: its table (one row per case, in case order) and where it was written."""

    table: pd.DataFrame
    out_dir: Path  # <out>/<sweep name>
    results_path: Path
    record: SweepRecord

    @property
    def failed(self) -> pd.DataFrame:
        """The cases that did not complete: status "error", "failed" or "interrupted"."""
        return self.table[self.table["status"].isin(("error", "failed", "interrupted"))]

    def to_dict(self) -> dict:
        return jsonable({"out_dir": self.out_dir, "results": self.results_path, "record": self.record,
                         "table": self.table.to_dict(orient="records")})

    def to_pandas(self) -> pd.DataFrame:
        return self.table


ProgressCallback = Callable[[int, int, Mapping[str, Any]], None]


def run_sweep(sweep: Sweep, out_dir: str | Path = "runs", workers: int | None = None,
              dask_address: Any = None, progress: ProgressCallback | None = None,
              plot: bool = True) -> SweepResult:
    """Fly every case of ``sweep`` and write ``out_dir/<sweep name>/results.parquet``.

    Parameters
    ----------
    sweep
        A validated sweep (:func:`load_sweep`).
    out_dir
        Parent of the sweep's folder; on a Dask cluster it must be visible to every worker at
        the same path (a shared file system).
    workers
        Local worker processes (default: the CPU count); ignored with ``dask_address``.
    dask_address
        A Dask scheduler's address (``tcp://127.0.0.1:8786``) or a ``distributed.Client``: run
        the cases there instead of on local processes.
    progress
        Called as each case ends with (cases done, cases in all, the case's row).
    plot
        Draw ``summary.png`` for a one- or two-parameter sweep.

    Raises
    ------
    SweepError
        ``workers`` is not a positive integer.
    """
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SweepError(f"workers: value {workers!r} is not a positive integer")
    sweep_dir = child_path(Path(out_dir).absolute(), sweep.name, "sweep name")
    executor = f"dask {dask_address if isinstance(dask_address, str) else type(dask_address).__name__}"
    if isinstance(dask_address, str):  # fail fast, before anything is written, when no scheduler answers
        dask_address = connect_dask(dask_address)
    try:
        make_dir(sweep_dir, "sweep folder")
    except OutputError:
        if getattr(dask_address, "_sortie_owned", False):
            dask_address.close()
        raise
    cases = [case.to_dict() for case in sweep.cases()]
    from sortie.runner.flight.fdm import resolve_aircraft

    provenance = Provenance.capture(sweep.sweep_hash(), resolve_aircraft(sweep.base["scenario"]["aircraft"]).file_hash())
    started = time.perf_counter()
    rows: list[dict[str, Any]] = []  # filled as cases end, so an interrupted sweep keeps them
    interrupted = False
    try:
        with _sigterm_as_interrupt():
            if dask_address is not None:
                _run_on_dask(cases, sweep_dir, dask_address, progress, rows)
            else:
                workers = workers or os.cpu_count() or 1
                executor = f"local processes ({workers})"
                _run_on_processes(cases, sweep_dir, workers, progress, rows)
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM: write what was flown, the rest as interrupted
        interrupted = True
        done = {row["case"] for row in rows}
        rows += [_interrupted_row(case, sweep_dir) for case in cases if case["index"] not in done]
    table = sweep_table(rows, sweep.columns(), sweep)
    results_path = sweep_dir / RESULTS_FILE
    import pyarrow as pa

    arrow_table = pa.Table.from_pandas(table, preserve_index=False)
    write_parquet(arrow_table, results_path)
    table = arrow_table.to_pandas()  # the table as any reader of the file sees it (dtypes included)
    wall_time_s = time.perf_counter() - started
    summary_plot = _plot_summary(sweep, table, sweep_dir / SUMMARY_PLOT_FILE) if plot else None
    scaling = None
    if sweep.scaling is not None:
        scaling = _fit_scaling(sweep, table, sweep_dir / SCALING_PLOT_FILE if plot else None)
    record = _sweep_record(sweep, table, executor, provenance, wall_time_s, summary_plot, scaling)
    write_json(sweep_dir / SWEEP_RECORD_FILE, record)
    if interrupted:
        finished = int((table["status"] != "interrupted").sum())
        raise KeyboardInterrupt(f"sweep {sweep.name} interrupted after {finished} of {len(cases)} cases; "
                                f"{results_path} holds every case (the rest as 'interrupted')")
    return SweepResult(table=table, out_dir=sweep_dir, results_path=results_path, record=record)


def sweep_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str], sweep: Sweep) -> pd.DataFrame:
    """The rows as one table: sorted by case, columns in order, results as floats."""
    table = pd.DataFrame(sorted(rows, key=lambda r: r["case"]), columns=list(columns))
    table = table.reset_index(drop=True)
    table["case"] = table["case"].astype("int64")
    for spec in sweep.results:
        if spec not in ("status", "stop_reason"):
            table[spec] = table[spec].astype("float64")
    for column in TIMING_COLUMNS:
        table[column] = table[column].astype("float64")
    for column in ("name", "status", "stop_reason", "error", "run_dir"):
        table[column] = table[column].astype(object).where(table[column].notna(), None)
    return table


def _interrupted_row(case: Mapping[str, Any], sweep_dir: Path) -> dict[str, Any]:
    """The row of a case the sweep's interruption left unfinished (its run, if it started, keeps its trace)."""
    row = _error_row(case, KeyboardInterrupt("the sweep was interrupted"), sweep_dir)
    if row["status"] == "error":
        row["status"], row["stop_reason"] = "interrupted", "sweep interrupted"
    return row


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM ends the sweep as Ctrl-C does (main thread only; elsewhere the default stays)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt(signal.Signals(signum).name)

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _error_row(case: Mapping[str, Any], exc: BaseException, sweep_dir: Path | None = None) -> dict[str, Any]:
    """The row of a case whose worker died; a case killed mid-flight says so (its run.json was left running)."""
    status, stop_reason = "error", None
    if sweep_dir is not None:
        from sortie.runner.record.run_record import read_run_record

        with contextlib.suppress(OSError, ValueError):
            record = read_run_record(Path(sweep_dir) / CASES_DIR / case["name"])
            if record.get("status") == "killed":
                status, stop_reason = "killed", record.get("stop_reason")
    row = {"case": case["index"], "name": case["name"], **case["parameters"], "status": status,
           "stop_reason": stop_reason, "error": f"{type(exc).__name__}: {exc}",
           "run_dir": str(Path(CASES_DIR) / case["name"]), "wall_time_s": math.nan}
    row.update({r: math.nan for r in case["results"] if r not in ("status", "stop_reason")})
    return row


def _pool_context():
    # JSBSim is a C++ extension: a child forked from a parent that has imported it may inherit
    # its state; forkserver children fork from a clean server process, spawn ones start afresh.
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _run_on_processes(cases, sweep_dir: Path, workers: int, progress, rows: list[dict]) -> None:
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=_pool_context()) as pool:
        futures = {pool.submit(run_case, case, str(sweep_dir)): case for case in cases}
        try:
            for future in concurrent.futures.as_completed(futures):
                try:
                    row = future.result()
                except Exception as exc:  # noqa: BLE001 -- a worker died (e.g. a crash in JSBSim)
                    row = _error_row(futures[future], exc, sweep_dir)
                rows.append(row)
                if progress:
                    progress(len(rows), len(cases), row)
        except BaseException:
            for future in futures:
                future.cancel()
            raise


DASK_CONNECT_TIMEOUT_S = 10.0  # how long a Dask scheduler has to answer before the sweep gives up


def connect_dask(address: str, timeout_s: float = DASK_CONNECT_TIMEOUT_S):
    """A Dask client of the scheduler at ``address``, with :func:`_run_on_dask` closing it afterwards.

    Raises
    ------
    SweepError
        No scheduler answered at ``address`` within ``timeout_s``.
    """
    import socket
    from urllib.parse import urlsplit

    from distributed import Client

    try:
        parts = urlsplit(address if "://" in address else f"tcp://{address}")
        if parts.scheme == "tcp" and parts.hostname and parts.port:  # a refused port answers at once
            socket.create_connection((parts.hostname, parts.port), timeout=timeout_s).close()
        client = Client(address, set_as_default=False, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise SweepError(f"--dask: value {address!r}: no Dask scheduler answered within {timeout_s:g} s "
                         f"({type(exc).__name__}: {' '.join(str(exc).split())[:200]}); expected the address of a running "
                         f"scheduler, e.g. tcp://127.0.0.1:8786") from None
    client._sortie_owned = True
    return client


def _run_on_dask(cases, sweep_dir: Path, address, progress, rows: list[dict]) -> None:
    from distributed import Client, as_completed

    own_client = not isinstance(address, Client) or getattr(address, "_sortie_owned", False)
    client = Client(address, set_as_default=False) if not isinstance(address, Client) else address
    try:
        token = hashlib.sha256(f"{sweep_dir}{time.time_ns()}".encode()).hexdigest()[:8]
        futures = {client.submit(run_case, case, str(sweep_dir), pure=False,
                                 key=f"sortie-sweep-{case['name']}-{token}"): case for case in cases}
        for future in as_completed(list(futures), loop=client.loop):
            try:
                row = future.result()
            except Exception as exc:  # noqa: BLE001 -- the worker died or the task was lost
                row = _error_row(futures[future], exc, sweep_dir)
            rows.append(row)
            if progress:
                progress(len(rows), len(cases), row)
            future.release()
    finally:
        if own_client:
            client.close()


def _sweep_record(sweep: Sweep, table: pd.DataFrame, executor: str, provenance: Provenance, wall_time_s: float,
                  summary_plot: Path | None, scaling: SweepScaling | None) -> SweepRecord:
    counts = table["status"].value_counts().to_dict()
    return SweepRecord(
        sweep_name=sweep.name, sweep_path=sweep.source_path, sweep_hash=sweep.sweep_hash(),
        scenario_path=sweep.scenario_path, mode=sweep.mode, seed=sweep.seed, cases=len(table),
        parameters=sweep.parameter_names(), results=sweep.results,
        status_counts=MappingProxyType({str(k): int(v) for k, v in counts.items()}), executor=executor,
        provenance=provenance, wall_time_s=wall_time_s, summary_plot=summary_plot, scaling=scaling)


def _fit_scaling(sweep: Sweep, table: pd.DataFrame, path: Path | None) -> SweepScaling:
    """The power law of ``[scaling]`` fitted to the cases that gave both values (and its plot)."""
    from sortie.analysis.field_performance import fit_power_law, plot_scaling
    from sortie.errors import AnalysisError

    spec = sweep.scaling
    x, y = table[spec["x"]].to_numpy(dtype=float), table[spec["y"]].to_numpy(dtype=float)
    head = {"x": spec["x"], "y": spec["y"], "expected_exponent": spec["expected_exponent"]}
    try:
        fit = fit_power_law(x, y)
    except AnalysisError as exc:
        return SweepScaling(**head, fit=None, error=str(exc))
    plot_path = None
    if path is not None:
        plot_path = plot_scaling(x, y, spec["expected_exponent"], spec["x_label"], spec["y_label"],
                                 f"sweep {sweep.name}", path)
    return SweepScaling(**head, fit=fit, plot_path=plot_path)


def _plot_summary(sweep: Sweep, table: pd.DataFrame, path: Path) -> Path | None:
    from sortie.analysis.sweep_plots import plot_sweep_summary

    results = [r for r in ("end_time_s", *sweep.results) if r not in ("status", "stop_reason")]
    results = list(dict.fromkeys(r for r in results if r in table.columns))
    varied = [p.key_path for p in sweep.parameters if not p.fixed]
    return plot_sweep_summary(table, varied, results, f"sweep {sweep.name}", path)


# --------------------------------------------------------------------------------------------


def _quote(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_\-\[\].]+", key) else json.dumps(key)
