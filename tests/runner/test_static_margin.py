"""The static-margin study: curves, neutral point, and modes at each CG against the linearization."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sortie.analysis.static_margin import find_neutral_point, trim_alpha_deg
from sortie.errors import SweepError
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_OK
from sortie.runner.studies.static_margin import (
    CASE_RESULTS,
    CG_SHIFT_KEY,
    PULSE_KEY,
    STATIC_MARGIN_SWEEP,
    run_static_margin_study,
)
from sortie.runner.studies.sweep_file import load_sweep


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return run_static_margin_study(tmp_path_factory.mktemp("static-margin"))


@pytest.mark.jsbsim
def test_neutral_point_of_the_f18(study):
    neutral = study.neutral_point
    # lift alone puts it at -Cm_alpha/CL_alpha = 0.00437/0.0751 = 5.82 % c-bar aft of the reference
    # CG; JSBSim's moment about the CG also carries the drag arm: measured 5.67 % (7.84 in)
    assert neutral.static_margin(0.0) == pytest.approx(0.0582, rel=0.05)
    assert neutral.cl_alpha_per_deg == pytest.approx(0.0751, rel=1e-6)
    assert neutral.cm_alpha_per_deg[0.0] == pytest.approx(-0.00437, rel=1e-6)  # Table 2.2 at the table's CG


@pytest.mark.jsbsim
def test_table_agrees_with_the_linearization_at_each_cg(study):
    table = study.table
    np.testing.assert_allclose(table["static_margin"], [0.10, 0.0582, 0.03, 0.01], atol=1e-12)
    for mode in ("short_period", "phugoid"):
        # measured: within 0.5 % except the short-period frequency at 1 % margin (-3.8 %)
        np.testing.assert_allclose(table[f"{mode}_omega_n_fitted"], table[f"{mode}_omega_n_linearized"], rtol=0.05)
        np.testing.assert_allclose(table[f"{mode}_zeta_fitted"], table[f"{mode}_zeta_linearized"], rtol=0.02)
    # less static margin: slower, better-damped short period; the Cm = 0 crossing moves to higher alpha
    assert np.all(np.diff(table["short_period_omega_n_linearized"]) < 0)
    assert np.all(np.diff(table["short_period_zeta_linearized"]) > 0)
    assert np.all(np.diff(table["cm_zero_alpha_deg"]) > 0)
    assert study.plot_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.jsbsim
def test_the_pulses_are_the_shipped_sweeps_cases_at_the_studys_cg_shifts(study):
    flown = study.sweep
    assert flown.record.sweep_path == STATIC_MARGIN_SWEEP and flown.out_dir.name == "f18-static-margin"
    assert list(flown.table["status"]) == ["completed"] * 4
    np.testing.assert_array_equal(flown.table[CG_SHIFT_KEY], study.table["cg_shift_in"])
    assert set(flown.table[PULSE_KEY]) == {0.25}
    # the table's fitted modes are the sweep's collected ones, number for number
    np.testing.assert_array_equal(study.table["short_period_omega_n_fitted"],
                                  flown.table["modes.short period.omega_n_rad_s"])
    for run_dir in study.table["run_dir"]:
        assert (Path(run_dir) / "trace.parquet").is_file() and Path(run_dir).parent == flown.out_dir / "cases"
    assert study.to_pandas() is study.table
    stored = json.loads((study.plot_path.parent / "static-margin.json").read_text())
    assert stored == study.to_dict() and stored["sweep"] == str(flown.out_dir)


def test_the_shipped_sweep_collects_what_the_study_needs():
    assert set(CASE_RESULTS) <= set(load_sweep(STATIC_MARGIN_SWEEP).results)


def test_a_sweep_file_without_the_cg_shift_is_refused(tmp_path):
    text = STATIC_MARGIN_SWEEP.read_text().replace('"initial.cg_shift_x_in"', '"initial.mach"').replace(
        "[-6.0, -2.0, 0.0, 2.0, 4.0, 6.0]", "[0.3]").replace("../scenarios/", f"{STATIC_MARGIN_SWEEP.parents[1] / 'scenarios'}/")
    path = tmp_path / "no-cg.toml"
    path.write_text(text)
    with pytest.raises(SweepError, match=r"no-cg\.toml: parameters: the static-margin study sets 'initial\.cg_shift_x_in'"):
        run_static_margin_study(tmp_path / "out", sweep_path=path)


@pytest.mark.jsbsim
def test_cm_zero_crossing_at_the_reference_cg_is_the_trim(study):
    reference = study.table.iloc[1]  # 5.82 % margin: the table's CG
    assert reference["cm_zero_alpha_deg"] == pytest.approx(reference["trim_alpha_deg"], abs=0.3)


def test_neutral_point_from_synthetic_curves():
    alpha = np.linspace(-2, 8, 21)
    rows = [{"cg_shift_in": s, "alpha_deg": a, "CL": 0.1 * a, "Cm": (-0.004 + 0.0005 * s) * a}
            for s in (0.0, 2.0, 4.0) for a in alpha]
    neutral = find_neutral_point(pd.DataFrame(rows), chord_in=100.0)
    assert neutral.x_in == pytest.approx(8.0)
    assert neutral.static_margin(3.0) == pytest.approx(0.05)
    assert trim_alpha_deg(pd.DataFrame(rows).assign(Cm=lambda d: d["Cm"] + 0.004))[0.0] == pytest.approx(1.0)


@pytest.mark.jsbsim
def test_cli(tmp_path, capsys):
    assert main(["static-margin", "--out", str(tmp_path), "--margins", "0.06", "0.02", "--json"]) == EXIT_OK
    result = json.loads(capsys.readouterr().out)
    assert [round(r["static_margin"], 6) for r in result["table"]] == [0.06, 0.02]
    assert (tmp_path / "static-margin.png").is_file() and (tmp_path / "coefficient-curves.csv").is_file()
    assert result["sweep"] == str(tmp_path / "f18-static-margin")
    assert sorted(p.name for p in (tmp_path / "f18-static-margin" / "cases").iterdir()) == [
        "f18-static-margin-0000", "f18-static-margin-0001"]
