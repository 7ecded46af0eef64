"""The F-18/HARV model: JSBSim's coefficients equal the Table 2.3 data, at and between breakpoints.

The reference interpolates the table columns of ``aircraft/f18-harv/model.toml`` (read here with
tomllib, not through the builder) with numpy's ``interp``: linear between breakpoints, the end
values held beyond them, which is what the model states for its JSBSim ``<table>`` lookups. The
assembly below (static + rate + control terms, rates nondimensional in degrees) is typed in from
the model's description, so an error in the TOML formulas shows up here. A few values are typed
in from the source file itself to check the transcription without it; when the source repository
is mirrored on this machine every column is compared with it.
"""

from __future__ import annotations

import math
import re
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sortie.aircraft.table import load_aircraft_table
from sortie.runner.flight.fdm import freeze_state

MODEL = Path(__file__).resolve().parents[2] / "aircraft" / "f18-harv" / "model.toml"
SOURCE_MIRROR = Path("/work/.mirror/willcmc+f18-env/repo")
RAD_TO_DEG = 180.0 / math.pi
SETTLE_STEPS = 150  # 1.25 s at 120 Hz: each stabilator (35 deg at 40 deg/s) settles
# the same arithmetic in double precision on both sides: room only for operation-order rounding
RTOL, ATOL = 1e-9, 1e-12


def _tables():
    data = tomllib.loads(MODEL.read_text())["alpha_tables"]
    return np.array(data["alpha_deg"]), {k: np.array(v) for k, v in data["columns"].items()}


def harv_reference(a, b, de_l, de_r, da, dr, phat, qhat, rhat):
    """Table 2.3 assembled; angles [deg], rates nondimensional [deg]."""
    alpha, columns = _tables()
    t = {name: float(np.interp(a, alpha, values)) for name, values in columns.items()}
    controls = {"del": de_l, "der": de_r, "da": da, "dr": dr}

    def lateral(prefix):
        return (t[f"{prefix}_b"] * b + t[f"{prefix}_p"] * phat + t[f"{prefix}_r"] * rhat
                + sum(t[f"{prefix}_{c}"] * value for c, value in controls.items()))

    def longitudinal(static, prefix):
        return t[static] + t[f"{prefix}_q"] * qhat + t[f"{prefix}_del"] * de_l + t[f"{prefix}_der"] * de_r

    return {"CD": longitudinal("cd0", "cd"), "CL": longitudinal("clift", "clift"), "Cm": longitudinal("cm", "cm"),
            "CY": lateral("cy"), "Cl": lateral("croll"), "Cn": lateral("cn")}


def test_table_columns_match_the_source_file_where_typed_in():
    alpha, columns = _tables()
    assert alpha[0] == -14.0 and alpha[-1] == 90.0 and np.all(np.diff(alpha) == 4.0) and len(alpha) == 27
    assert len(columns) == 33
    # typed in from F18HARVdata.m (commit aa618f6...): alpha 2, 18, 42, 90 deg
    assert columns["clift"][4] == 0.154461 and columns["clift"][26] == 9.10933e-02
    assert columns["cm"][8] == -5.86329e-02 and columns["cm_q"][14] == -0.132732
    assert columns["croll_da"][0] == 1.16543e-03 and columns["cn_dr"][26] == -4.16915e-04
    assert columns["cn_del"][14] == -4.30339e-04 and columns["cn_der"][14] == 4.62771e-04  # asymmetric from 42 deg
    assert columns["croll_p"][15] == 3.49064e-05  # the one positive roll damping, at 46 deg


@pytest.mark.skipif(not SOURCE_MIRROR.is_dir(), reason="the source repository is not mirrored here")
def test_every_column_equals_the_source_file():
    table = load_aircraft_table(MODEL)
    entry = table.data["alpha_tables"]
    text = subprocess.run(["git", "-C", str(SOURCE_MIRROR), "show", f"{entry['commit']}:{entry['path']}"],
                          capture_output=True, text=True, check=True).stdout
    arrays = {m.group(1): [float(v) for v in m.group(2).replace("...", " ").split()]
              for m in re.finditer(r"^\s*(\w+)\s*=\s*\[(.*?)\]'", text, re.S | re.M)}
    assert list(table.alpha_tables.alpha_deg) == arrays.pop("ALPHA_BREAK")
    assert {k: list(v) for k, v in table.alpha_tables.columns.items()} == arrays


def _breakpoint_and_midpoint_alphas():
    alpha, _ = _tables()
    mids = (alpha[1:] + alpha[:-1]) / 2
    return np.concatenate([alpha, mids, alpha[:-1] + 1.3, [-17.0, 93.0]])  # and beyond both ends (held)


@pytest.mark.jsbsim
def test_harv_coefficients_equal_table_2_3(make_fdm):
    rng = np.random.default_rng(20261221)
    fdm = make_fdm("f18-harv")
    freeze_state(fdm)
    got, want, alphas = [], [], []
    for alpha_deg in _breakpoint_and_midpoint_alphas():
        fdm["ic/h-sl-ft"] = rng.uniform(0, 20000)
        fdm["ic/vt-fps"] = rng.uniform(150, 700)
        fdm["ic/alpha-deg"] = alpha_deg
        fdm["ic/beta-deg"] = rng.uniform(-10, 10)
        for axis in "pqr":
            fdm[f"ic/{axis}-rad_sec"] = rng.uniform(-1.0, 1.0)
        fdm.run_ic()
        for command in ("elevator", "aileron", "rudder", "differential-elevator"):
            fdm[f"fcs/{command}-cmd-norm"] = rng.uniform(-1, 1)
        for _ in range(SETTLE_STEPS):
            fdm.run()
        v = fdm["velocities/vt-fps"]
        b_ft, c_ft = fdm["metrics/bw-ft"], fdm["metrics/cbarw-ft"]
        rates = [fdm["velocities/p-aero-rad_sec"] * b_ft / (2 * v) * RAD_TO_DEG,
                 fdm["velocities/q-aero-rad_sec"] * c_ft / (2 * v) * RAD_TO_DEG,
                 fdm["velocities/r-aero-rad_sec"] * b_ft / (2 * v) * RAD_TO_DEG]
        inputs = [fdm[p] for p in ("aero/alpha-deg", "aero/beta-deg", "fcs/left-stabilator-pos-deg",
                                   "fcs/right-stabilator-pos-deg", "fcs/aileron-pos-deg", "fcs/rudder-pos-deg")]
        reference = harv_reference(*inputs, *rates)
        want.append([reference[k] for k in sorted(reference)])
        got.append([fdm[f"aero/coefficient/{k}"] for k in sorted(reference)])
        alphas.append(inputs[0])
    assert_allclose(np.array(got), np.array(want), rtol=RTOL, atol=ATOL)
    assert_allclose(alphas, _breakpoint_and_midpoint_alphas(), atol=1e-9)  # JSBSim flew the alphas asked for


@pytest.mark.jsbsim
def test_stabilators_split_symmetric_and_differential_commands(make_fdm):
    fdm = make_fdm("f18-harv")
    freeze_state(fdm)
    fdm["ic/h-sl-ft"], fdm["ic/vt-fps"] = 5000, 400
    fdm.run_ic()
    fdm["fcs/elevator-cmd-norm"] = -0.4  # stick aft: -10 deg symmetric
    fdm["fcs/differential-elevator-cmd-norm"] = 0.5  # +5 deg: left trailing edge down
    for _ in range(SETTLE_STEPS):
        fdm.run()
    assert_allclose([fdm["fcs/left-stabilator-pos-deg"], fdm["fcs/right-stabilator-pos-deg"],
                     fdm["fcs/elevator-pos-deg"]], [-5.0, -15.0, -10.0], atol=1e-9)
    assert fdm["aero/coefficient/Cl"] > 0  # left down, right up: rolls right (croll_del > 0)
    fdm["fcs/differential-elevator-cmd-norm"] = 1.0
    fdm["fcs/elevator-cmd-norm"] = 1.0  # +10 sym + 10 diff: the left side stops at its +10 deg limit
    for _ in range(SETTLE_STEPS):
        fdm.run()
    assert_allclose([fdm["fcs/left-stabilator-pos-deg"], fdm["fcs/right-stabilator-pos-deg"]], [10.0, 0.0], atol=1e-9)
