"""The sweep file: its schema, its validation, and the cases it expands to.

A sweep file (TOML, documented in ``docs/sweeps.md``) names a base scenario, the parameters to
vary -- key paths into the scenario's TOML with their values (a grid, zipped lists, or random
draws with a seed) -- and the scalar results to collect from each run. :func:`load_sweep` reads
and checks it, :meth:`Sweep.cases` gives each case's scenario text.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
import math
import tomllib
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import tomli_w

from sortie.errors import ScenarioError, SweepError
from sortie.limits import MAX_SWEEP_CASES
from sortie.runner.studies.sweep_key_paths import parse_key_path, quote_key_path, set_key_path
from sortie.schema import (
    FOLDER_NAME,
    FOLDER_NAME_MAX_CHARS,
    Anything,
    ArrayOf,
    Choice,
    Integer,
    Key,
    MapOf,
    Number,
    Reader,
    String,
    Table,
    Variant,
    join_names,
    json_schema,
    parse_toml,
    read_text,
    show_value,
)

SWEEP_MODES = ("grid", "list", "random")
DISTRIBUTIONS = ("uniform", "normal", "choice")
STATISTICS = ("max", "min", "mean", "initial", "final")  # "max:SIGNAL" ...: over the logged trace
RUN_RESULTS = ("status", "stop_reason", "end_time_s")  # straight from the run record
CASE_SUFFIX_CHARS = 8  # "-0042" .. "-9999999": a case's name is its sweep's and its index
TIMING_COLUMNS = ("wall_time_s",)  # differ from run to run; everything else is reproducible

# The declared keys of a sweep file (sortie.schema's vocabulary): read by them, and `sortie schema sweep`.
_SWEEP_NAME = dataclasses.replace(FOLDER_NAME, max_length=FOLDER_NAME_MAX_CHARS - CASE_SUFFIX_CHARS)
_SWEEP_COMMON_KEYS = ("name", "scenario", "description", "mode")
_SWEEP_KEYS = Table("[sweep]", {
    "name": Key(_SWEEP_NAME, True, doc="the sweep's folder name; its cases are <name>-<NNNN>"),
    "scenario": Key(String(what="the base scenario's file"), doc="relative to this file (not when it is itself a scenario)"),
    "description": Key(String(non_empty=False), default=""),
    "mode": Key(Choice(SWEEP_MODES), default="grid"),
    "seed": Key(Integer(low=0), doc="mode = 'random' only"),
    "cases": Key(Integer(low=1), doc="mode = 'random' only"),
}, common=_SWEEP_COMMON_KEYS, variants=("mode", {
    "grid": Variant(()), "list": Variant(()), "random": Variant(("seed", "cases"), ("seed", "cases")),
}), extra={"if": {"not": {"required": ["mode"]}}, "then": {"propertyNames": {"enum": list(_SWEEP_COMMON_KEYS)}}})
_SCALING_KEYS = Table("[scaling]", {
    "x": Key(String(non_empty=False, what="a column of the results"), True),
    "y": Key(String(non_empty=False, what="a column of the results"), True),
    "expected_exponent": Key(Number(), True, doc="the p a formula predicts for y ~ x^p"),
    "x_label": Key(String(non_empty=False)), "y_label": Key(String(non_empty=False)),
})
_PERCENT = Number(low=0.0, high=100.0, low_open=True, high_open=True)
_LIMIT_KEYS = Table("a limit", {"above": Key(Number(), doc="exceeded when the result is above it"),
                                "below": Key(Number(), doc="exceeded when the result is below it")},
                    exactly_one=(("above", "below"),))
_STATISTICS_KEYS = Table("[statistics]", {
    "confidence": Key(Number(low=0.0, high=1.0, low_open=True, high_open=True), default=0.95,
                      doc="of every interval"),
    "percentiles": Key(ArrayOf(_PERCENT, what="a list of percentiles in (0, 100)"), default=[5.0, 50.0, 95.0]),
    "limits": Key(MapOf(_LIMIT_KEYS, what="a table of result = { above = limit } or { below = limit }"),
                  doc="mode = 'random' only: the probability of exceeding each, with its interval"),
})
_COLLECT_KEYS = Table("[collect]", {"results": Key(ArrayOf(String(non_empty=False, what="a result specification")))})
_TOP_KEYS = Table("the sweep file", {
    "sweep": Key(_SWEEP_KEYS, True),
    "parameters": Key(MapOf(Anything("a list of values, a distribution or a fixed value"),
                            what="a table of key path = values"), True),
    "collect": Key(_COLLECT_KEYS), "scaling": Key(_SCALING_KEYS), "statistics": Key(_STATISTICS_KEYS),
})


def sweep_file_schema() -> dict[str, Any]:
    """The JSON Schema of a sweep file: the sweep's tables, and a scenario's too when it is itself one."""
    from sortie.runner.scenario.parse import SCENARIO_FILE

    own = json_schema(_TOP_KEYS, "sortie sweep file")
    embedded = SCENARIO_FILE.json_schema()
    embedded["properties"] = {**embedded["properties"], **own["properties"]}
    embedded["required"] = [*embedded["required"], *own["required"]]
    return {**{k: own[k] for k in ("$schema", "title")}, "if": {"required": ["scenario"]}, "then": embedded,
            "else": {k: v for k, v in own.items() if k not in ("$schema", "title")}}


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

    def case_hash(self) -> str:
        """SHA-256 of what the case's row depends on: its scenario as flown (base scenario, parameter
        values and name) and the results collected. ``--resume`` keeps a case whose hash matches."""
        blob = json.dumps([self.scenario_text, list(self.results)], ensure_ascii=False)
        return hashlib.sha256(blob.encode("utf-8")).hexdigest()

    def to_dict(self) -> dict:
        return {"index": self.index, "name": self.name, "parameters": dict(self.parameters),
                "scenario_text": self.scenario_text, "results": list(self.results), "hash": self.case_hash()}


@dataclass(frozen=True)
class StatisticsSpec:
    """``[statistics]`` of a random sweep: the intervals' confidence, the percentiles, and the limits
    whose probability of being exceeded is estimated (result -> (limit, True for above))."""

    confidence: float = 0.95
    percentiles: tuple[float, ...] = (5.0, 50.0, 95.0)
    limits: Mapping[str, tuple[float, bool]] = dataclasses.field(default_factory=dict)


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
    statistics: StatisticsSpec | None = None  # random mode: the Monte Carlo statistics of every result

    def sweep_hash(self) -> str:
        """SHA-256 of the sweep file's text and the base scenario's data."""
        blob = self.source_text + "\n" + tomli_w.dumps(self.base)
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
        return tuple(self.iter_cases())

    def iter_cases(self) -> Iterator[SweepCase]:
        """Every case, in index order, each made when asked for (a large sweep's scenario texts are
        never all in memory at once)."""
        for index, values in enumerate(expand_parameters(self.mode, self.parameters, self.case_count, self.seed)):
            name = f"{self.name}-{index:04d}"
            data = copy.deepcopy(dict(self.base))
            for key_path, value in values.items():
                set_key_path(data, key_path, value, self._where())
            data["scenario"]["name"] = name
            yield SweepCase(index, name, values, tomli_w.dumps(data), self.results)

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
    description = reader.read(head, "description", "sweep", _SWEEP_KEYS)
    mode = reader.read(head, "mode", "sweep", _SWEEP_KEYS)
    for key in ("seed", "cases"):
        if key in head and mode != "random":
            raise reader.fail(f"sweep.{key}", f"value {show_value(head[key])}: {key!r} applies only to mode = 'random'")
        if key not in head and mode == "random":
            raise reader.fail(f"sweep.{key}", f"missing required key {key!r} (mode = 'random')")
    seed = reader.read(head, "seed", "sweep", _SWEEP_KEYS)
    cases = reader.read(head, "cases", "sweep", _SWEEP_KEYS)

    if embedded:
        if "scenario" in head:
            raise reader.fail("sweep.scenario", f"value {show_value(head['scenario'])}: this file is itself the "
                              "scenario (it has a [scenario] table); drop sweep.scenario")
        base_data = {k: v for k, v in data.items() if k not in _TOP_KEYS}
        base = parse_scenario(tomli_w.dumps(base_data), source)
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
    if "statistics" in data and mode != "random":
        raise reader.fail("statistics", "[statistics] applies only to mode = 'random' (independent draws)")
    statistics = _statistics(data.get("statistics", {}), results, reader) if mode == "random" else None
    sweep = Sweep(name=name, description=description, mode=mode, seed=seed, case_count=case_count,
                  parameters=parameters, results=results, base=base_data, scenario_path=scenario_path,
                  source_path=source_path, source_text=text, scaling=scaling, statistics=statistics)
    _check_key_paths(sweep, reader, str(scenario_path) if scenario_path else source)
    _check_field_performance_results(results, base, reader)
    return sweep


def _parameters(table: Mapping[str, Any], mode: str, reader: Reader) -> tuple[Parameter, ...]:
    flat = dict(_flatten_parameters(table, ""))
    if not flat:
        raise reader.fail("parameters", "no parameters: give at least one key path and its values")
    parameters = []
    for key_path, spec in flat.items():
        where = f"parameters.{quote_key_path(key_path)}"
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
            parameters.append(Parameter(key_path, values=_of_one_kind(spec, where, reader)))
    return tuple(parameters)


def _value_kind(value: Any) -> str:
    """What a swept value is, as its table column holds it: numbers (integers and floats alike), ..."""
    if isinstance(value, bool):
        return "booleans"
    if isinstance(value, (int, float)):
        return "numbers"
    if isinstance(value, str):
        return "strings"
    return "tables" if isinstance(value, Mapping) else "lists" if isinstance(value, list) else type(value).__name__


def _of_one_kind(values: Sequence[Any], where: str, reader: Reader) -> tuple:
    """``values`` as a tuple, refused when they mix kinds (a number and a string): each key path is one
    column of the results table, and a case whose value has the wrong kind is a mistake in the file,
    not a flight that failed."""
    kinds = list(dict.fromkeys(_value_kind(v) for v in values))
    if len(kinds) > 1:
        raise reader.bad_value(where, list(values), f"mixes {' and '.join(kinds)}",
                               "values of one kind per key path (e.g. all numbers)")
    return tuple(values)


def _flatten_parameters(table: Mapping[str, Any], prefix: str):
    """Key paths written as nested TOML tables (``initial.mach = [...]`` unquoted) joined again."""
    for key, value in table.items():
        path = f"{prefix}.{quote_key_path(key)}" if prefix else key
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
        return _of_one_kind(values, where, reader)
    expected = "[low, high] with low < high" if distribution == "uniform" else "[mean, std] with std >= 0"
    first, second = reader.numbers(arguments, where, 2, expected)
    if not (first < second if distribution == "uniform" else second >= 0):
        raise reader.bad_value(where, arguments, "is out of range", expected)
    spread = second - first if distribution == "uniform" else second
    if not (math.isfinite(first) and math.isfinite(second) and math.isfinite(spread)):  # numpy's draw overflows
        raise reader.bad_value(where, arguments, "is too wide to draw from (the spread overflows a float)",
                               f"{expected}, finite and with a finite spread")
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
        "x": table["x"], "y": table["y"], "expected_exponent": reader.read(table, "expected_exponent", "scaling", _SCALING_KEYS),
        "x_label": reader.string(table, "x_label", "scaling", table["x"], non_empty=False),
        "y_label": reader.string(table, "y_label", "scaling", table["y"], non_empty=False),
    })


def _statistics(table: Any, results: tuple[str, ...], reader: Reader) -> StatisticsSpec:
    """``[statistics]``: confidence in (0, 1), percentiles in (0, 100), and limits on collected results."""
    reader.table(table, "statistics", _STATISTICS_KEYS, "[statistics]")
    confidence = reader.read(table, "confidence", "statistics", _STATISTICS_KEYS)
    percentiles = table.get("percentiles", _STATISTICS_KEYS.keys["percentiles"].default)
    reader.as_array(percentiles, "statistics.percentiles", _STATISTICS_KEYS.keys["percentiles"].kind.what)
    percentiles = tuple(reader.as_number(p, f"statistics.percentiles[{i}]", low=_PERCENT.low, high=_PERCENT.high,
                                         low_open=True, high_open=True) for i, p in enumerate(percentiles))
    columns = [r for r in results if r not in ("status", "stop_reason")]
    limits = {}
    for result, spec in reader.mapping(table.get("limits", {}), "statistics.limits",
                                       "a table of result = { above = limit } or { below = limit }").items():
        where = f"statistics.limits.{quote_key_path(result)}"
        if result not in columns:
            raise reader.bad_value(where, result, "is not a collected result", f"one of {join_names(columns)}")
        reader.table(spec, where, _LIMIT_KEYS, "a limit")
        side = reader.exactly_one(spec, ("above", "below"), where)
        limits[result] = (reader.number(spec, side, where), side == "above")
    return StatisticsSpec(confidence, percentiles, MappingProxyType(limits))


def _check_field_performance_results(results: tuple[str, ...], base, reader: Reader) -> None:
    """``field_performance.*`` results need a base scenario with [field_performance] and a key its
    report has (checked now, not after every case has flown)."""
    from sortie.analysis.field_performance_report import report_key_problem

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
        where = f"parameters.{quote_key_path(parameter.key_path)}"
        value = parameter.values[0] if parameter.values else _first_draw(parameter)
        data = copy.deepcopy(dict(sweep.base))
        set_key_path(data, parameter.key_path, value, reader.source, where=where, scenario=scenario_source)
        try:
            parse_scenario(tomli_w.dumps(data), scenario_source)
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
