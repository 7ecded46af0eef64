"""run.json: written atomically, read back as written, never holding NaN."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from sortie.analysis.field_performance import LandingEstimate, LandingPerformance, TakeoffEstimate, TakeoffPerformance
from sortie.analysis.field_performance_report import AtSimulatedSpeed, FieldPerformanceFailure, FieldPerformanceReport
from sortie.provenance import Provenance
from sortie.runner.record.run_record import EventRecord, RunRecord, RunStatus, read_run_record


def make_record(**changes) -> RunRecord:
    fields = dict(
        scenario_name="elevator-doublet",
        scenario_path="scenarios/elevator_doublet.toml",
        scenario={"aircraft": "f18-low-alpha", "initial": {"mach": 0.6, "altitude_ft": 20000.0}},
        scenario_text="[scenario]\n",
        aircraft="f18-low-alpha",
        aircraft_file="aircraft/f18_low_alpha/f18-low-alpha.xml",
        provenance=Provenance(scenario_hash="0f1e", model_hash="a1b2", jsbsim_version="1.3.0",
                              sortie_version="0.1.0", created_utc="2025-01-02T03:04:05+00:00"),
    )
    fields.update(changes)
    return RunRecord(**fields)


def test_round_trip_keeps_every_field_in_order(tmp_path):
    record = make_record(trim={"mode": "full", "state": {"alpha_deg": 4.25}})
    record.events.append(EventRecord("doublet start", 1.0, "elevator +2 deg"))
    record.events.append(EventRecord("ground contact", 12.34))
    record.notes.append("pitch trim saturated")
    record.status, record.stop_reason = "stopped", "ground contact"
    record.end_time_s, record.wall_time_s = 12.34, 0.8125

    path = record.write(tmp_path)

    assert path == tmp_path / "run.json"
    assert read_run_record(tmp_path) == record
    data = json.loads(path.read_text())
    assert data == record.to_dict()
    assert list(data) == [
        "format_version", "scenario_name", "scenario_path", "scenario", "scenario_text", "aircraft", "aircraft_file",
        "provenance", "status", "stop_reason",
        "end_time_s", "wall_time_s", "trim", "events", "notes", "field_performance", "stores",
    ]
    assert data["events"] == [
        {"name": "doublet start", "time_s": 1.0, "detail": "elevator +2 deg"},
        {"name": "ground contact", "time_s": 12.34, "detail": ""},
    ]
    assert data["scenario"]["initial"] == {"mach": 0.6, "altitude_ft": 20000.0}
    assert data["provenance"] == {"scenario_hash": "0f1e", "model_hash": "a1b2", "jsbsim_version": "1.3.0",
                                  "sortie_version": "0.1.0", "created_utc": "2025-01-02T03:04:05+00:00"}
    assert data["status"] == "stopped" and data["end_time_s"] == 12.34
    assert path.read_text().startswith('{\n  "format_version": 1,\n  "scenario_name": "elevator-doublet",')


def test_write_is_atomic_and_leaves_no_temporary_file(tmp_path, monkeypatch):
    replaced = []
    real_replace = os.replace
    monkeypatch.setattr(os, "replace", lambda src, dst: (replaced.append((src, dst)), real_replace(src, dst))[1])
    record = make_record()
    record.write(tmp_path)
    record.status = RunStatus.COMPLETED
    record.write(tmp_path)  # the second write replaces the first

    assert [dst for _, dst in replaced] == [tmp_path / "run.json"] * 2
    for src, _ in replaced:
        assert os.path.dirname(src) == str(tmp_path)
        assert os.path.basename(src).startswith(".run.json.") and src.endswith(".tmp")
    assert [p.name for p in tmp_path.iterdir()] == ["run.json"]
    assert read_run_record(tmp_path).status == "completed"


def test_a_failed_write_keeps_the_previous_record(tmp_path):
    make_record().write(tmp_path)
    broken = make_record(trim={"residual": object()})
    with pytest.raises(TypeError, match=r"run record\.trim\.residual"):
        broken.write(tmp_path)
    assert read_run_record(tmp_path).trim is None
    assert [p.name for p in tmp_path.iterdir()] == ["run.json"]


def test_non_finite_numbers_become_null(tmp_path):
    record = make_record(
        end_time_s=math.nan,
        wall_time_s=math.inf,
        trim={"residuals": {"udot_ft_s2": np.float64(np.nan), "qdot_rad_s2": -math.inf}, "list": [1.0, math.nan]},
    )
    record.events.append(EventRecord("divergence", math.nan))
    record.write(tmp_path)

    text = (tmp_path / "run.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    data = json.loads(text, parse_constant=lambda name: pytest.fail(f"non-standard JSON constant {name}"))
    assert data["end_time_s"] is None and data["wall_time_s"] is None
    assert data["trim"] == {"residuals": {"udot_ft_s2": None, "qdot_rad_s2": None}, "list": [1.0, None]}
    assert data["events"][0]["time_s"] is None


def test_numpy_values_are_stored_as_plain_numbers(tmp_path):
    record = make_record(trim={"iterations": np.int64(12), "converged": np.bool_(True), "state": np.array([1.5, 2.0])})
    record.write(tmp_path)
    assert read_run_record(tmp_path).trim == {"iterations": 12, "converged": True, "state": [1.5, 2.0]}


@pytest.mark.parametrize("status", ["running", "completed", "stopped", "interrupted", "failed"])
def test_every_status_is_accepted(status):
    assert make_record(status=status).to_dict()["status"] == status


def test_an_unknown_status_is_refused_naming_the_choices():
    with pytest.raises(ValueError, match=r"'finished' is not one of 'running', 'completed'"):
        make_record(status="finished")
    record = make_record()
    record.status = "done"
    with pytest.raises(ValueError, match="'done'"):
        record.to_dict()


def test_reading_a_missing_or_broken_record_says_which_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="no run.json"):
        read_run_record(tmp_path)
    (tmp_path / "run.json").write_text('{"status": ')
    with pytest.raises(ValueError, match="run.json: not valid JSON"):
        read_run_record(tmp_path)


def numbered(cls, **given):
    """A results dataclass whose number fields not ``given`` are 1.5, 2.5, ..."""
    fields = [name for name in cls.__dataclass_fields__ if name not in given]
    return cls(**given, **{name: 1.5 + i for i, name in enumerate(fields)})


TAKEOFF = FieldPerformanceReport(
    kind="takeoff", cl_max=1.2, cl_max_source="the scenario's field_performance.cl_max",
    measured=TakeoffPerformance(brake_release_s=1.0, ground_roll_m=420.0, liftoff_speed_mps=71.5, liftoff_time_s=12.5,
                                distance_to_clear_m={35.0: 610.0, 50.0: math.nan},
                                time_to_clear_s={35.0: 15.0, 50.0: math.nan},
                                heights_not_cleared_ft=(50.0,), bounce_count=1),
    estimate=numbered(TakeoffEstimate),
    estimate_at_simulated_speed=AtSimulatedSpeed(speed_mps=71.5, average_speed_mps=50.05, thrust_n=1e5,
                                                 drag_n=5e3, lift_n=3e4, rolling_friction=0.02, net_force_n=9e4,
                                                 ground_roll_m=410.0),
    ratios={"ground_roll": 1.02, "liftoff_speed": 0.98, "ground_roll_at_simulated_liftoff_speed": math.nan})
LANDING = FieldPerformanceReport(
    kind="landing", cl_max=1.3, cl_max_source="the model's C_L",
    measured=numbered(LandingPerformance, stopped=True, bounce_count=0), estimate=numbered(LandingEstimate),
    estimate_at_simulated_speed=AtSimulatedSpeed(speed_mps=60.0, average_speed_mps=42.0, reverse_thrust_n=-2e3,
                                                 drag_n=4e3, lift_n=2e4, braking_friction=0.3,
                                                 decelerating_force_n=3e4, ground_roll_m=800.0),
    ratios={"ground_roll": 1.1, "touchdown_speed": 1.0, "ground_roll_at_simulated_touchdown_speed": 0.9})


def same(a, b) -> bool:
    """Equal, NaN where NaN was (a NaN is stored as null and read back as a new NaN)."""
    return json.dumps(a.to_dict(), sort_keys=True) == json.dumps(b.to_dict(), sort_keys=True) and type(a) is type(b)


@pytest.mark.parametrize("field_performance", [TAKEOFF, LANDING, FieldPerformanceFailure("landing", "no stop")],
                         ids=["takeoff", "landing", "failure"])
def test_a_record_with_every_optional_part_reads_back_typed(tmp_path, field_performance):
    record = make_record(
        scenario_path=None, status="stopped", stop_reason="stores impacted", end_time_s=30.0, wall_time_s=1.25,
        trim={"mode": "full", "state": {"alpha_deg": 4.25}, "commands": {"fcs/throttle-cmd-norm": 0.6}},
        events=[EventRecord("release: mk82", 5.0, "event: drop"), EventRecord("end", 30.0)], notes=["a note"],
        field_performance=field_performance,
        stores=[{"name": "mk82", "status": "impacted", "release": {"time_s": 5.0}, "impact": None, "target": None}])
    assert same(RunRecord.from_dict(record.to_dict()), record)
    record.write(tmp_path)
    read = read_run_record(tmp_path)
    assert same(read, record)
    assert type(read.field_performance) is type(field_performance) and isinstance(read.events[0], EventRecord)
    assert isinstance(read.provenance, Provenance) and read.provenance == record.provenance
    if isinstance(field_performance, FieldPerformanceReport):
        assert type(read.field_performance.measured) is type(field_performance.measured)
        assert read.field_performance.measured.bounce_count == field_performance.measured.bounce_count
    if field_performance is TAKEOFF:  # NaN is stored as null and read back as NaN; height keys are floats again
        measured = read.field_performance.measured
        assert measured.distance_to_clear_m[35.0] == 610.0 and math.isnan(measured.distance_to_clear_m[50.0])
        assert measured.heights_not_cleared_ft == (50.0,)
        assert math.isnan(read.field_performance.ratios["ground_roll_at_simulated_liftoff_speed"])
        assert read.field_performance.estimate_at_simulated_speed.reverse_thrust_n is None


@pytest.mark.parametrize("field_performance", [None, LANDING, FieldPerformanceFailure("takeoff", "no lift-off")],
                         ids=["none", "landing", "failure"])
def test_a_record_without_nan_round_trips_exactly(field_performance):
    record = make_record(events=[EventRecord("e", 1.0, "x")], notes=["n"], field_performance=field_performance,
                         end_time_s=2.0, wall_time_s=0.5, trim={"a": 1.0}, stores=[{"name": "s", "impact": {"x": 1.0}}])
    assert RunRecord.from_dict(record.to_dict()) == record


@pytest.mark.parametrize(("change", "message"), [
    ({"extra": 1}, r"run\.json: extra: unknown key 'extra'"),
    ({"status": "done"}, r"run\.json: status: value 'done' is not a valid choice"),
    ({"events": [{"name": "e"}]}, r"run\.json: events\[0\]\.time_s: missing required key 'time_s'"),
    ({"end_time_s": "soon"}, r"run\.json: end_time_s: value 'soon' is not a number"),
    ({"field_performance": {"kind": "takeoff", "error": 3}},
     r"run\.json: field_performance\.error: value 3 is not a string"),
    ({"field_performance": TAKEOFF.to_dict() | {"ratios": {}}},
     r"field_performance\.ratios\.ground_roll: missing required key"),
    ({"provenance": {}}, r"run\.json: provenance\.\w+: missing required key"),
], ids=["unknown-key", "status", "event", "end-time", "failure", "ratios", "provenance"])
def test_an_invalid_record_is_one_line_naming_the_key(tmp_path, change, message):
    (tmp_path / "run.json").write_text(json.dumps(make_record().to_dict() | change))
    with pytest.raises(ValueError, match=message) as caught:
        read_run_record(tmp_path)
    assert "\n" not in str(caught.value)
