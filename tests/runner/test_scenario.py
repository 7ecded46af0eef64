"""Scenario files: a valid file parses to the expected values; every kind of mistake is a ScenarioError."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sortie.errors import ScenarioError, SortieError
from sortie.runner.scenario.link import validate_properties
from sortie.runner.scenario.model import (
    INTEGRATOR_CODES,
    Condition,
    InitialCondition,
    LogSpec,
    Scenario,
    StopConditions,
)
from sortie.runner.scenario.parse import load_scenario, parse_scenario

DOCS = Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"

VALID = """\
[scenario]
name = "f18-elevator-pulse"
description = "Short period"
aircraft = "f18"
duration_s = 200.0
rate_hz = 120.0
integrators = { rotational = "buss1" }
trim = "longitudinal"

[initial]
altitude_ft = 5000
airspeed_kts = 250.0
heading_deg = 90.0
gamma_deg = 1.5
latitude_deg = 45.0
longitude_deg = -1.0
cg_shift_x_in = 2.0
mass_scale = 1.1
thrust_scale = 0.9
properties = { "ic/phi-deg" = 0.0, "fcs/pitch-trim-cmd-norm" = 0.1 }

[log]
rate_hz = 60.0
add = ["aero/alpha-deg", "fcs/throttle-cmd-norm[0]"]

[[inputs]]
channel = "elevator"
shape = "pulse"
start_s = 1.0
duration_s = 2.0
amplitude_deg = 2.0

[[inputs]]
name = "thr"
property = "fcs/throttle-cmd-norm[0]"
shape = "step"
start_on = "go"
amplitude_norm = -0.1

[[inputs]]
name = "ail"
channel = "aileron"
shape = "chirp"
duration_s = 20.0
start_frequency_hz = 0.1
end_frequency_hz = 2
amplitude_norm = 0.05

[[inputs]]
name = "rud"
channel = "rudder"
shape = "piecewise"
start_s = 0
times_s = [0.0, 1.0, 3.0]
values_deg = [0.0, 2.0, -1]

[[events]]
name = "go"
at_s = 10.0
set = { "fcs/flap-cmd-norm" = 1.0 }
start_inputs = ["ail"]

[[events]]
name = "low"
when = "position/h-agl-ft<=50"
end_run = true

[stop]
ground_contact = false
alpha_range_deg = [-5, 40.0]
divergence = false
max_rate_rad_s = 5.0
"""


def edit(text: str, old: str, new: str) -> str:
    """``text`` with ``old`` (which must occur exactly once) replaced by ``new``."""
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


def test_valid_scenario_values() -> None:
    scenario = parse_scenario(VALID, "valid.toml")
    assert (scenario.name, scenario.description, scenario.aircraft) == ("f18-elevator-pulse", "Short period", "f18")
    assert scenario.duration_s == 200.0 and scenario.rate_hz == 120.0
    assert dict(scenario.integrators) == {"rotational": "buss1", "translational": "adams-bashforth-2"}
    assert scenario.trim == "longitudinal"
    assert scenario.initial == InitialCondition(
        altitude_ft=5000.0, mach=None, vt_fps=pytest.approx(250.0 * 1.6878098571), heading_deg=90.0,
        gamma_deg=1.5, latitude_deg=45.0, longitude_deg=-1.0, cg_shift_x_in=2.0, mass_scale=1.1,
        thrust_scale=0.9, properties={"ic/phi-deg": 0.0, "fcs/pitch-trim-cmd-norm": 0.1},
    )
    assert isinstance(scenario.initial.altitude_ft, float)
    assert scenario.log == LogSpec(rate_hz=60.0, signals=(), extra_signals=("aero/alpha-deg", "fcs/throttle-cmd-norm[0]"))
    assert scenario.stop == StopConditions(ground_contact=False, alpha_range_deg=(-5.0, 40.0), divergence=False,
                                           max_rate_rad_s=5.0)

    pulse, thr, ail, rud = scenario.inputs
    assert (pulse.name, pulse.target, pulse.channel, pulse.shape) == (
        "elevator-pulse-0", "fcs/elevator-cmd-norm", "elevator", "pulse")
    assert (pulse.amplitude, pulse.unit, pulse.start_s, pulse.start_on, pulse.duration_s) == (2.0, "deg", 1.0, None, 2.0)
    assert (thr.target, thr.channel, thr.unit, thr.amplitude) == ("fcs/throttle-cmd-norm[0]", None, "norm", -0.1)
    assert thr.duration_s == math.inf and thr.start_on == "go" and thr.start_s is None
    assert (ail.start_on, ail.start_frequency_hz, ail.end_frequency_hz) == ("go", 0.1, 2.0)  # from events' start_inputs
    assert (rud.times_s, rud.values, rud.unit, rud.duration_s) == ((0.0, 1.0, 3.0), (0.0, 2.0, -1.0), "deg", 3.0)

    go, low = scenario.events
    assert (go.name, go.at_s, go.when, dict(go.set_properties), go.end_run) == (
        "go", 10.0, None, {"fcs/flap-cmd-norm": 1.0}, False)
    assert go.start_inputs == ("thr", "ail")  # both sides of the link agree after loading
    assert low.at_s is None and low.end_run is True and low.start_inputs == ()
    assert low.when == Condition(property="position/h-agl-ft", operator="<=", value=50.0, text="position/h-agl-ft<=50")
    assert low.when.evaluate(49.0) and not low.when.evaluate(51.0)
    assert scenario.source_path is None and scenario.source_text == VALID


def test_defaults() -> None:
    text = """
[scenario]
name = "n"
description = ""
aircraft = "pss"
duration_s = 5
[initial]
altitude_ft = 100.0
mach = 0.5
"""
    scenario = parse_scenario(text)
    assert scenario.rate_hz == 120.0 and scenario.trim == "level"
    assert dict(scenario.integrators) == {"rotational": "adams-bashforth-2", "translational": "adams-bashforth-2"}
    assert scenario.initial.mach == 0.5 and scenario.initial.vt_fps is None
    assert scenario.initial.properties == {}
    assert scenario.log == LogSpec(rate_hz=40.0)  # 50 Hz does not divide 120 Hz: the next lower rate that does
    assert scenario.stop == StopConditions()
    assert scenario.inputs == () and scenario.events == ()
    assert parse_scenario(text.replace("duration_s = 5", "duration_s = 5\nrate_hz = 200")).log.rate_hz == 50.0


def test_hash_to_dict_and_load(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text(VALID, encoding="utf-8")
    scenario = load_scenario(path)
    assert scenario.source_path == path
    import hashlib

    assert scenario.scenario_hash() == hashlib.sha256(VALID.encode()).hexdigest()
    plain = json.loads(json.dumps(scenario.to_dict(), allow_nan=False))
    assert plain["inputs"][1]["duration_s"] is None  # sortie.io: non-finite numbers are null
    assert plain["events"][1]["when"]["operator"] == "<="
    assert plain["initial"]["properties"] == {"ic/phi-deg": 0.0, "fcs/pitch-trim-cmd-norm": 0.1}
    assert plain["scenario_hash"] == scenario.scenario_hash()
    assert plain["source_path"] == str(path)


def test_integrator_codes_match_jsbsim() -> None:
    assert INTEGRATOR_CODES == {
        "rectangular": 1, "trapezoidal": 2, "adams-bashforth-2": 3, "adams-bashforth-3": 4,
        "adams-bashforth-4": 5, "buss1": 6, "buss2": 7, "local-linearization": 8,
    }


# Each case: (id, edit to VALID, substrings the message must contain: key path and value).
ERROR_CASES = [
    ("unknown top-level key", ("[stop]", "[stpo]"), ["stpo", "valid keys", "stop"]),
    ("unknown nested key", ("heading_deg = 90.0", "heading = 90.0"), ["initial.heading", "90.0", "heading_deg"]),
    ("unknown key in input", ("amplitude_deg = 2.0", "amplitude_deg = 2.0\namplitud = 1"),
     ["inputs[0].amplitud", "valid keys"]),
    ("unknown integrator key", ('{ rotational = "buss1" }', '{ rotation = "buss1" }'),
     ["scenario.integrators.rotation", "rotational"]),
    ("bad integrator", ('{ rotational = "buss1" }', '{ rotational = "euler" }'),
     ["scenario.integrators.rotational", "'euler'", "rectangular"]),
    ("string as number", ("amplitude_deg = 2.0", 'amplitude_deg = "abc"'),
     ["valid.toml: inputs[0].amplitude_deg", "'abc'", "is not a number", "finite number"]),
    ("bool as number", ("duration_s = 200.0", "duration_s = true"), ["scenario.duration_s", "True", "boolean"]),
    ("nan", ("altitude_ft = 5000", "altitude_ft = nan"), ["initial.altitude_ft", "nan", "finite"]),
    ("inf", ("mass_scale = 1.1", "mass_scale = inf"), ["initial.mass_scale", "inf", "finite"]),
    ("negative duration", ("duration_s = 200.0", "duration_s = -1.0"), ["scenario.duration_s", "-1.0", "> 0"]),
    ("number as string", ('aircraft = "f18"', "aircraft = 18"), ["scenario.aircraft", "18", "string"]),
    ("number as bool", ("divergence = false", "divergence = 0"), ["stop.divergence", "0", "true or false"]),
    ("missing required key", ('aircraft = "f18"\n', ""), ["scenario.aircraft", "missing"]),
    ("missing section", ("[initial]", "[initial_]"), ["initial_", "unknown key"]),
    ("missing speed", ("airspeed_kts = 250.0\n", ""), ["initial", "mach, airspeed_kts, vt_fps"]),
    ("both mach and airspeed", ("airspeed_kts = 250.0", "airspeed_kts = 250.0\nmach = 0.4"),
     ["initial", "exactly one of", "airspeed_kts = 250.0", "mach = 0.4"]),
    ("bad condition operator", ('"position/h-agl-ft<=50"', '"position/h-agl-ft =< 50"'),
     ["events[1].when", "'position/h-agl-ft =< 50'", "PROPERTY OP NUMBER"]),
    ("bad condition number", ('"position/h-agl-ft<=50"', '"position/h-agl-ft < fifty"'),
     ["events[1].when", "fifty"]),
    ("condition without property", ('"position/h-agl-ft<=50"', '"< 50"'), ["events[1].when", "'< 50'"]),
    ("start_on missing event", ('start_on = "go"', 'start_on = "gone"'),
     ["inputs[1].start_on", "'gone'", "names no event", "'go', 'low'"]),
    ("start_inputs missing input", ('start_inputs = ["ail"]', 'start_inputs = ["aile"]'),
     ["events[0].start_inputs[0]", "'aile'", "'ail'"]),
    ("input never starts", ('start_inputs = ["ail"]', "start_inputs = []"), ["inputs[2]", "'ail'", "never starts"]),
    ("input started twice", ('start_s = 0\n', 'start_s = 0\nstart_on = "go"\n'),
     ["inputs[3]", "start_s = 0", "start_on = 'go'"]),
    ("start_s and start_inputs", ('start_inputs = ["ail"]', 'start_inputs = ["ail", "rud"]'),
     ["inputs[3].start_s", "'go'"]),
    ("start_s beyond run", ("start_s = 1.0", "start_s = 201.0"), ["inputs[0].start_s", "201.0", "[0, 200]"]),
    ("log rate not dividing", ("rate_hz = 60.0", "rate_hz = 50.0"),
     ["log.rate_hz", "50.0", "scenario.rate_hz = 120", "40"]),
    ("log signals and add", ('add = ["aero/alpha-deg"', 'signals = ["x"]\nadd = ["aero/alpha-deg"'),
     ["log", "not both"]),
    ("duplicate input names", ('name = "thr"', 'name = "ail"'), ["inputs[2].name", "'ail'", "inputs[1]"]),
    ("duplicate event names", ('name = "low"', 'name = "go"'), ["events[1].name", "'go'", "events[0]"]),
    ("deg on throttle", ("amplitude_norm = -0.1", "amplitude_deg = -0.1"),
     ["inputs[1].amplitude_deg", "amplitude_norm"]),
    ("both amplitudes", ("amplitude_deg = 2.0", "amplitude_deg = 2.0\namplitude_norm = 0.1"),
     ["inputs[0]", "amplitude_deg = 2.0", "amplitude_norm = 0.1"]),
    ("key of another shape", ("amplitude_deg = 2.0", "amplitude_deg = 2.0\nfrequency_hz = 1.0"),
     ["inputs[0].frequency_hz", "1.0", "pulse"]),
    ("bad shape", ('shape = "pulse"', 'shape = "puls"'), ["inputs[0].shape", "'puls'", "'pulse'"]),
    ("bad channel", ('channel = "elevator"', 'channel = "canard"'), ["inputs[0].channel", "'canard'", "'rudder'"]),
    ("piecewise not increasing", ("times_s = [0.0, 1.0, 3.0]", "times_s = [0.0, 1.0, 1.0]"),
     ["inputs[3].times_s[2]", "1.0", "increasing"]),
    ("piecewise lengths differ", ("times_s = [0.0, 1.0, 3.0]", "times_s = [0.0, 1.0]"),
     ["inputs[3]", "times_s has 2", "values_deg has 3"]),
    ("chirp frequency not positive", ("start_frequency_hz = 0.1", "start_frequency_hz = 0.0"),
     ["inputs[2].start_frequency_hz", "0.0", "> 0"]),
    ("chirp above nyquist", ("end_frequency_hz = 2", "end_frequency_hz = 60"),
     ["inputs[2].end_frequency_hz", "60", "< 60"]),
    ("pulse zero duration", ("duration_s = 2.0", "duration_s = 0.0"), ["inputs[0].duration_s", "0.0", "> 0"]),
    ("bad trim", ('trim = "longitudinal"', 'trim = "lateral"'), ["scenario.trim", "'lateral'", "'level'"]),
    ("alpha range not a pair", ("[-5, 40.0]", "[-5]"), ["stop.alpha_range_deg", "[-5]"]),
    ("alpha range decreasing", ("[-5, 40.0]", "[40.0, -5]"), ["stop.alpha_range_deg", "[40.0, -5]"]),
    ("bad property name", ('"fcs/flap-cmd-norm" = 1.0', '"fcs//flap cmd" = 1.0'),
     ['events[0].set."fcs//flap cmd"', "'fcs//flap cmd'"]),
    ("property value not a number", ('"ic/phi-deg" = 0.0', '"ic/phi-deg" = "level"'),
     ['initial.properties."ic/phi-deg"', "'level'"]),
    ("unknown key at the very top", ("[scenario]\n", "extra = 1\n[scenario]\n"), ["extra", "1", "valid keys"]),
    ("bad toml", ("[stop]", "[stop"), ["valid.toml", "not valid TOML"]),
]


@pytest.mark.parametrize(("change", "expected"), [c[1:] for c in ERROR_CASES], ids=[c[0] for c in ERROR_CASES])
def test_errors_name_key_and_value(change: tuple[str, str], expected: list[str]) -> None:
    text = edit(VALID, *change)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "valid.toml")
    message = str(info.value)
    assert message.startswith("valid.toml: ")
    for part in expected:
        assert part in message, f"{part!r} not in {message!r}"
    assert isinstance(info.value, ValueError) and isinstance(info.value, SortieError)


MINIMAL = VALID[: VALID.index("[log]")]


@pytest.mark.parametrize(
    ("top", "pattern"),
    [
        ("stop = 5", r"stop: value 5 is not a table; expected a table with keys"),
        ("log = []", r"log: value \[\] is not a table"),
        ("inputs = 3", r"inputs: value 3 is not an array"),
        ("events = [1]", r"events\[0\]: value 1 is not a table"),
        ("inputs = [{ shape = 'pulse' }]", r"inputs\[0\]: missing key: give exactly one of channel, property"),
    ],
)
def test_wrong_section_types(top: str, pattern: str) -> None:
    with pytest.raises(ScenarioError, match="^s\\.toml: " + pattern):
        parse_scenario(f"{top}\n{MINIMAL}", "s.toml")


def test_unknown_key_suggests_nearest() -> None:
    with pytest.raises(ScenarioError, match=r"scenario\.durration_s: .*did you mean 'duration_s'"):
        parse_scenario(edit(VALID, "duration_s = 200.0", "durration_s = 200.0"), "f.toml")


def test_start_on_and_matching_start_inputs_agree() -> None:
    scenario = parse_scenario(edit(VALID, 'start_inputs = ["ail"]', 'start_inputs = ["ail", "thr"]'))
    assert scenario.events[0].start_inputs == ("thr", "ail")


def test_step_with_explicit_duration_and_inf() -> None:
    finite = parse_scenario(edit(VALID, "amplitude_norm = -0.1", "amplitude_norm = -0.1\nduration_s = 3"))
    assert finite.inputs[1].duration_s == 3.0
    infinite = parse_scenario(edit(VALID, "amplitude_norm = -0.1", "amplitude_norm = -0.1\nduration_s = inf"))
    assert infinite.inputs[1].duration_s == math.inf
    with pytest.raises(ScenarioError, match=r"inputs\[0\]\.duration_s: value inf"):
        parse_scenario(edit(VALID, "duration_s = 2.0", "duration_s = inf"))


@pytest.mark.parametrize(
    ("text", "prop", "op", "value"),
    [
        ("a/b < 5", "a/b", "<", 5.0),
        ("  velocities/mach>=0.9 ", "velocities/mach", ">=", 0.9),
        ("aero/alpha-deg > -2.5", "aero/alpha-deg", ">", -2.5),
        ("gear/unit[1]/WOW == 1", "gear/unit[1]/WOW", "==", 1.0),
        ("x!=1e3", "x", "!=", 1000.0),
        ("x<-1", "x", "<", -1.0),
    ],
)
def test_condition_parsing(text: str, prop: str, op: str, value: float) -> None:
    scenario = parse_scenario(edit(VALID, '"position/h-agl-ft<=50"', json.dumps(text)))
    assert scenario.events[1].when == Condition(property=prop, operator=op, value=value, text=text)


def test_load_errors(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"[scenario]\nname = '\xff'\n")
    with pytest.raises(ScenarioError, match=r"bad\.toml: not UTF-8"):
        load_scenario(bad)
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path)


KNOWN = [
    "fcs/elevator-cmd-norm", "fcs/aileron-cmd-norm", "fcs/rudder-cmd-norm", "fcs/throttle-cmd-norm",
    "fcs/throttle-cmd-norm[1]", "fcs/flap-cmd-norm", "fcs/pitch-trim-cmd-norm", "position/h-agl-ft",
    "aero/alpha-deg", "velocities/q-rad_sec",
]


def test_validate_properties_accepts_known() -> None:
    scenario = parse_scenario(VALID)
    validate_properties(scenario, KNOWN)
    # query_property_catalog's access suffixes are tolerated
    validate_properties(scenario, [f"{name} (RW)" for name in KNOWN])


def test_validate_properties_suggests_near_names() -> None:
    text = edit(VALID, '"fcs/flap-cmd-norm" = 1.0', '"fcs/flaps-cmd-norm" = 1.0')
    text = edit(text, '"aero/alpha-deg"', '"aero/alpha-degs"')
    text = edit(text, '"position/h-agl-ft<=50"', '"position/h-agl-fts<=50"')
    scenario = parse_scenario(text)
    with pytest.raises(ScenarioError) as info:
        validate_properties(scenario, KNOWN)
    message = str(info.value)
    assert "<scenario 'f18-elevator-pulse'>: events[0].set.\"fcs/flaps-cmd-norm\": value 'fcs/flaps-cmd-norm'" in message
    assert "nearest: fcs/flap-cmd-norm" in message
    assert "log.add[0]: value 'aero/alpha-degs'" in message and "nearest: aero/alpha-deg" in message
    assert "events[1].when: value 'position/h-agl-fts'" in message and "nearest: position/h-agl-ft" in message
    assert message.count("\n") == 2  # one line per unknown property


def test_validate_properties_targets_and_initial() -> None:
    scenario = parse_scenario(VALID)
    with pytest.raises(ScenarioError, match=r"inputs\[1\]\.property: value 'fcs/throttle-cmd-norm\[0\]'"):
        validate_properties(scenario, [k for k in KNOWN if k != "fcs/throttle-cmd-norm"])
    with pytest.raises(ScenarioError, match=r"initial\.properties\.\"fcs/pitch-trim-cmd-norm\"") as info:
        validate_properties(scenario, [k for k in KNOWN if k != "fcs/pitch-trim-cmd-norm"])
    assert "ic/phi-deg" not in str(info.value)  # ic/ is always allowed
    # an index other than [0] is kept
    indexed = parse_scenario(edit(VALID, '"fcs/throttle-cmd-norm[0]"]', '"fcs/throttle-cmd-norm[2]"]'))
    with pytest.raises(ScenarioError, match=r"log\.add\[1\]: value 'fcs/throttle-cmd-norm\[2\]'"):
        validate_properties(indexed, KNOWN)


def toml_blocks(markdown: str) -> list[str]:
    return re.findall(r"^```toml\n(.*?)^```", markdown, flags=re.S | re.M)


def test_docs_examples_parse() -> None:
    blocks = toml_blocks(DOCS.read_text(encoding="utf-8"))
    assert len(blocks) >= 3
    shapes = set()
    for i, block in enumerate(blocks):
        scenario = parse_scenario(block, f"{DOCS.name} block {i}")
        assert isinstance(scenario, Scenario)
        shapes.update(signal.shape for signal in scenario.inputs)
    assert shapes == {"pulse", "step", "doublet", "3211", "ramp", "sine", "chirp", "piecewise"}


# ----------------------------------------------------------------------------------------------
# Property-based: whatever the document, parse_scenario returns a Scenario or raises ScenarioError.

REAL_KEYS = [
    "scenario", "initial", "log", "inputs", "events", "stop", "name", "description", "aircraft",
    "duration_s", "rate_hz", "integrators", "trim", "rotational", "translational", "altitude_ft",
    "mach", "airspeed_kts", "vt_fps", "heading_deg", "gamma_deg", "cg_shift_x_in", "mass_scale",
    "thrust_scale", "properties", "signals", "add", "channel", "property", "shape", "start_s",
    "start_on", "amplitude_deg", "amplitude_norm", "frequency_hz", "start_frequency_hz",
    "end_frequency_hz", "times_s", "values_deg", "values_norm", "at_s", "when", "set",
    "start_inputs", "end_run", "ground_contact", "alpha_range_deg", "divergence", "max_rate_rad_s",
    "ic/phi-deg", "fcs/elevator-cmd-norm", "velocity_ned_fps", "pitch_deg", "roll_deg", "body_rates_deg_s",
    "body_rates_frame", "planet", "atmosphere", "shape", "rotating", "gravity", "model", "wind_ned_fps",
    "wind_profile", "east_fps", "refine_with",
]
REAL_STRINGS = ["elevator", "throttle", "pulse", "step", "3211", "chirp", "piecewise", "sine", "level",
                "buss1", "go", "a < 1", "wgs84", "sphere", "j2", "inertial", "us1976", "level-over-earth", "position/h-agl-ft <= 50", "fcs/flap-cmd-norm", "f18", ""]

keys = st.one_of(st.sampled_from(REAL_KEYS), st.text(max_size=8))
scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1.0, 2.0, 10.0, 50.0, 60.0, 120.0, 0.3]),
    st.sampled_from(REAL_STRINGS),
    st.text(max_size=10),
    st.dates(),
    st.datetimes(),
)
values = st.recursive(
    scalars,
    lambda children: st.one_of(
        st.lists(children, max_size=4),
        st.dictionaries(keys, children, max_size=5),
    ),
    max_leaves=20,
)


def near_valid_documents() -> st.SearchStrategy[dict]:
    """The valid scenario with random sub-trees replaced or added."""
    import tomllib

    base = tomllib.loads(VALID)

    def mutate(draw_data: tuple[list, list]) -> dict:
        doc = json.loads(json.dumps(base))
        paths, replacements = draw_data
        for path, replacement in zip(paths, replacements):
            node = doc
            for step in path[:-1]:
                if isinstance(node, dict) and node:
                    node = node[sorted(node)[step % len(node)]]
                elif isinstance(node, list) and node:
                    node = node[step % len(node)]
            if isinstance(node, dict):
                key = sorted(node)[path[-1] % len(node)] if node and path[-1] % 2 else REAL_KEYS[path[-1] % len(REAL_KEYS)]
                node[key] = replacement
            elif isinstance(node, list) and node:
                node[path[-1] % len(node)] = replacement
        return doc

    return st.tuples(
        st.lists(st.lists(st.integers(0, 50), min_size=1, max_size=4), min_size=1, max_size=3),
        st.lists(values, min_size=3, max_size=3),
    ).map(mutate)


documents = st.one_of(
    st.dictionaries(keys, values, max_size=6).map(tomli_w.dumps),
    near_valid_documents().map(tomli_w.dumps),
    st.text(max_size=200),
    st.binary(max_size=200).map(lambda b: b.decode("utf-8", "replace")),
    st.lists(st.sampled_from(VALID.splitlines()), max_size=40).map("\n".join),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(documents)
def test_parse_never_raises_anything_else(text: str) -> None:
    try:
        result = parse_scenario(text, "fuzz.toml")
    except ScenarioError as exc:
        assert str(exc).startswith("fuzz.toml")
    else:
        assert isinstance(result, Scenario)
        json.dumps(result.to_dict(), allow_nan=False)
