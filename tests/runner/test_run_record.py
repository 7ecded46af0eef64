"""run.json: written atomically, read back as written, never holding NaN."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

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
    data = read_run_record(tmp_path)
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
    assert read_run_record(tmp_path)["status"] == "completed"


def test_a_failed_write_keeps_the_previous_record(tmp_path):
    make_record().write(tmp_path)
    broken = make_record(trim={"residual": object()})
    with pytest.raises(TypeError, match=r"run record\.trim\.residual"):
        broken.write(tmp_path)
    assert read_run_record(tmp_path)["trim"] is None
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
    assert read_run_record(tmp_path)["trim"] == {"iterations": 12, "converged": True, "state": [1.5, 2.0]}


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
