"""Naming modes of linear models by participation: synthetic models with known modes."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sortie.analysis.linear_model import LinearModel
from sortie.analysis.linear_modes import TABLE_COLUMNS, classify_modes, mode_numbers
from sortie.analysis.mode_names import ModeName
from sortie.errors import AnalysisError

U, ALPHA, Q, THETA = "velocities/u-fps", "aero/alpha-rad", "velocities/q-rad_sec", "attitude/theta-rad"
BETA, P, R, PHI, PSI = "aero/beta-rad", "velocities/p-rad_sec", "velocities/r-rad_sec", "attitude/phi-rad", "attitude/psi-rad"
STATES = (U, ALPHA, Q, THETA, BETA, P, R, PHI)
GROUPS_OF_STATES = ((ALPHA, Q), (U, THETA), (BETA, R), (P,), (PHI,))  # the classifier's state groups
RTOL = 1e-9  # eigenvalues of a well-conditioned 8x8 matrix come out to ~1e-13; 1e-9 is the brief's bar


def pair_block(omega_n: float, zeta: float) -> np.ndarray:
    """A real 2x2 block with eigenvalues -zeta wn +- j wn sqrt(1 - zeta^2)."""
    sigma, omega = -zeta * omega_n, omega_n * math.sqrt(1.0 - zeta**2)
    return np.array([[sigma, omega], [-omega, sigma]])


def real_block(*roots: float) -> np.ndarray:
    return np.diag(roots)


def synthetic_model(blocks: dict[tuple[str, ...], np.ndarray], seed: int, coupling: float = 0.2,
                    heading: bool = True) -> LinearModel:
    """A model whose modes live, up to ``coupling``, in the given state groups.

    ``blocks`` maps the states of a group to a block whose eigenvalues are that group's modes.
    A = S M S^-1 with M the block-diagonal modal matrix and S = I + coupling * random (mixing
    across groups a little); then x -> T x with T random and invertible *within* each group
    (units, sign, mixing of alpha with q, ...). The eigenvalues stay exactly those of the blocks.
    """
    rng = np.random.default_rng(seed)
    order = [s for states in blocks for s in states]
    n = len(order)
    M = np.zeros((n, n))
    start = 0
    for states, block in blocks.items():
        k = len(states)
        M[start:start + k, start:start + k] = block
        start += k
    S = np.eye(n) + coupling * rng.uniform(-1.0, 1.0, (n, n))
    A = S @ M @ np.linalg.inv(S)
    T = np.zeros((n, n))
    start = 0
    for states in blocks:
        k = len(states)
        G = rng.uniform(-1.0, 1.0, (k, k)) + np.diag(rng.uniform(1.5, 3.0, k) * rng.choice([-1, 1], k))
        T[start:start + k, start:start + k] = G * rng.uniform(0.1, 60.0)  # e.g. degrees vs radians
        start += k
    A = T @ A @ np.linalg.inv(T)
    names = tuple(order)
    if heading and R in names:  # psi' = r: a kinematic integrator that feeds nothing back
        row = np.zeros((1, n))
        row[0, names.index(R)] = 1.0
        A = np.block([[A, np.zeros((n, 1))], [row, np.zeros((1, 1))]])
        names += (PSI,)
        n += 1
    return LinearModel(A=A, B=np.ones((n, 1)), C=np.eye(n), D=np.zeros((n, 1)), state_names=names,
                       input_names=("fcs/elevator-cmd-norm",), output_names=names, condition={"case": "synthetic"})


def airplane_blocks(sp=(3.0, 0.4), ph=(0.07, 0.05), dr=(1.2, 0.15), roll=-2.5, spiral=-0.01) -> dict:
    return {
        (ALPHA, Q): pair_block(*sp),
        (U, THETA): pair_block(*ph),
        (BETA, R): pair_block(*dr),
        (P,): real_block(roll),
        (PHI,): real_block(spiral),
    }


@pytest.mark.parametrize("coupling", [0.2, 0.3], ids=["coupling0.2", "coupling0.3"])  # random cross-axis mixing; 0.5 mixes the axes so much that the participations no longer single out a phugoid (it is then named "other")
@pytest.mark.parametrize("seed", range(6), ids=lambda s: f"seed{s}")
def test_recovers_names_and_numbers_of_a_mixed_airplane(seed, coupling):
    modes = classify_modes(synthetic_model(airplane_blocks(), seed, coupling))
    # complex pairs counted once
    assert modes.names() == (ModeName.SHORT_PERIOD, ModeName.PHUGOID, ModeName.DUTCH_ROLL, ModeName.ROLL, ModeName.SPIRAL)
    assert modes.dropped_states == (PSI,)
    sp, ph, dr = (modes.by_name(n) for n in (ModeName.SHORT_PERIOD, ModeName.PHUGOID, ModeName.DUTCH_ROLL))
    assert_allclose([sp.omega_n_rad_s, sp.zeta], [3.0, 0.4], rtol=RTOL)
    assert_allclose([ph.omega_n_rad_s, ph.zeta], [0.07, 0.05], rtol=RTOL)
    assert_allclose([dr.omega_n_rad_s, dr.zeta], [1.2, 0.15], rtol=RTOL)
    assert_allclose(sp.period_s, 2 * math.pi / (3.0 * math.sqrt(1 - 0.4**2)), rtol=RTOL)
    assert_allclose(modes.by_name(ModeName.ROLL).time_constant_s, 1 / 2.5, rtol=RTOL)
    assert_allclose(modes.by_name(ModeName.SPIRAL).time_constant_s, 1 / 0.01, rtol=RTOL)
    assert modes.by_name(ModeName.ROLL).period_s is None and modes.by_name(ModeName.ROLL).zeta is None
    assert sp.eigenvalue.imag > 0 and sp.eigenvalues[1] == sp.eigenvalue.conjugate()
    # the mode's own group carries most of its participation, and the shares sum to one
    assert sp.participation["alpha_q"] > 0.5 and ph.participation["u_theta"] > 0.5
    assert dr.participation["beta_r"] > 0.5
    for mode in modes.modes:
        assert_allclose(sum(mode.participation.values()), 1.0, rtol=1e-12)


def test_names_do_not_follow_magnitude_order():
    # Dutch roll faster than the short period and a spiral faster than the phugoid: sorting by
    # |lambda| would swap them.
    blocks = airplane_blocks(sp=(0.9, 0.5), ph=(0.05, 0.1), dr=(2.5, 0.2), roll=-0.6, spiral=-0.3)
    modes = classify_modes(synthetic_model(blocks, seed=11))
    assert_allclose(modes.by_name(ModeName.SHORT_PERIOD).omega_n_rad_s, 0.9, rtol=RTOL)
    assert_allclose(modes.by_name(ModeName.DUTCH_ROLL).omega_n_rad_s, 2.5, rtol=RTOL)
    assert_allclose(modes.by_name(ModeName.ROLL).time_constant_s, 1 / 0.6, rtol=RTOL)
    assert_allclose(modes.by_name(ModeName.SPIRAL).time_constant_s, 1 / 0.3, rtol=RTOL)


def test_lateral_quartic_with_equal_magnitudes():
    """(s + 100)(s + 1)(s^2 + s + 1): roll -100, spiral -1 and Dutch roll |lambda| = 1."""
    blocks = {(BETA, R): pair_block(1.0, 0.5), (P,): real_block(-100.0), (PHI,): real_block(-1.0)}
    model = synthetic_model(blocks, seed=3)
    lateral = model.subsystem((BETA, R, P, PHI))
    assert_allclose(np.poly(lateral.A), [1, 102, 202, 201, 100], rtol=1e-9)
    modes = classify_modes(model)
    assert set(modes.names()) == {ModeName.DUTCH_ROLL, ModeName.ROLL, ModeName.SPIRAL}
    assert_allclose(modes.by_name(ModeName.ROLL).eigenvalue, -100.0, rtol=RTOL)
    assert_allclose(modes.by_name(ModeName.SPIRAL).eigenvalue, -1.0, rtol=RTOL)
    dr = modes.by_name(ModeName.DUTCH_ROLL)
    assert_allclose([dr.omega_n_rad_s, dr.zeta], [1.0, 0.5], rtol=RTOL)


def test_short_period_split_into_two_real_roots():
    blocks = airplane_blocks()
    blocks[(ALPHA, Q)] = real_block(-4.0, -0.7)
    modes = classify_modes(synthetic_model(blocks, seed=5))
    split = modes.all_by_name(ModeName.SHORT_PERIOD_REAL)
    assert_allclose(sorted(m.eigenvalue.real for m in split), [-4.0, -0.7], rtol=RTOL)
    assert_allclose(modes.by_name(ModeName.SHORT_PERIOD_REAL).time_constant_s, 0.25, rtol=RTOL)  # the faster first
    assert ModeName.SHORT_PERIOD not in modes.names() and ModeName.PHUGOID in modes.names()


def test_roll_spiral_coupling_is_a_lateral_phugoid():
    blocks = {(ALPHA, Q): pair_block(3.0, 0.4), (U, THETA): pair_block(0.07, 0.05),
              (BETA, R): pair_block(1.2, 0.15), (P, PHI): pair_block(0.6, 0.3)}
    modes = classify_modes(synthetic_model(blocks, seed=2))
    assert set(modes.names()) == {ModeName.SHORT_PERIOD, ModeName.PHUGOID, ModeName.DUTCH_ROLL,
                                  ModeName.LATERAL_PHUGOID}
    lp = modes.by_name(ModeName.LATERAL_PHUGOID)
    assert_allclose([lp.omega_n_rad_s, lp.zeta], [0.6, 0.3], rtol=RTOL)
    with pytest.raises(KeyError, match="modes found: short period"):
        modes.by_name(ModeName.ROLL)


def test_divergent_spiral_time_to_double():
    modes = classify_modes(synthetic_model(airplane_blocks(spiral=0.02), seed=4))
    spiral = modes.by_name(ModeName.SPIRAL)
    assert spiral.time_constant_s is None
    assert_allclose(spiral.time_to_double_s, math.log(2) / 0.02, rtol=RTOL)


def test_unknown_state_becomes_other_with_its_name():
    model = synthetic_model(airplane_blocks(), seed=0, heading=False)
    A = np.block([[model.A, np.zeros((8, 1))], [np.zeros((1, 8)), -np.eye(1) * 20.0]])
    names = model.state_names + ("propulsion/engine/thrust-lbs",)
    extended = LinearModel(A=A, B=np.zeros((9, 0)), C=np.zeros((0, 9)), D=np.zeros((0, 0)),
                           state_names=names, input_names=(), output_names=())
    modes = classify_modes(extended)
    assert modes.names()[-1] == "other: propulsion/engine/thrust-lbs"
    assert_allclose(modes.modes[-1].time_constant_s, 0.05, rtol=RTOL)
    assert any("no known group" in note for note in modes.notes)


def test_group_override_names_states_the_table_does_not_know():
    A = pair_block(2.0, 0.3)
    model = LinearModel(A=A, B=np.zeros((2, 0)), C=np.zeros((0, 2)), D=np.zeros((0, 0)),
                        state_names=("a", "qq"), input_names=(), output_names=())
    assert classify_modes(model).names() == ("other: a, qq",)
    assert classify_modes(model, groups={"a": "alpha_q", "qq": "alpha_q"}).names() == (ModeName.SHORT_PERIOD,)
    with pytest.raises(AnalysisError, match="valid groups"):
        classify_modes(model, groups={"a": "fast"})


def test_mode_numbers_of_known_roots():
    numbers = mode_numbers(complex(-0.5, math.sqrt(0.75)))
    assert_allclose([numbers["omega_n_rad_s"], numbers["zeta"], numbers["period_s"]],
                    [1.0, 0.5, 2 * math.pi / math.sqrt(0.75)], rtol=1e-12)
    assert numbers["time_constant_s"] is None and numbers["time_to_double_s"] is None
    assert mode_numbers(-4.0)["time_constant_s"] == 0.25
    assert_allclose(mode_numbers(complex(0.1, 1.0))["time_to_double_s"], math.log(2) / 0.1, rtol=1e-12)


def test_worked_longitudinal_quartic():
    """Reference: s^4 + 4.5898 s^3 + 21.653584 s^2 + 0.251526 s + 0.18792 -> 4.648 / 0.493, 0.0933 / 0.0525."""
    roots = np.roots([1, 4.5898, 21.653584, 0.251526, 0.18792])
    sp = mode_numbers(max(roots, key=abs))
    ph = mode_numbers(min(roots, key=abs))
    assert_allclose([sp["omega_n_rad_s"], sp["zeta"]], [4.648, 0.493], rtol=1e-3)  # the reference's 4 digits
    assert_allclose([ph["omega_n_rad_s"], ph["zeta"]], [0.0933, 0.0525], rtol=2e-3)
    blocks = airplane_blocks(sp=(sp["omega_n_rad_s"], sp["zeta"]), ph=(ph["omega_n_rad_s"], ph["zeta"]))
    modes = classify_modes(synthetic_model(blocks, seed=8))
    assert_allclose(modes.by_name(ModeName.SHORT_PERIOD).omega_n_rad_s, sp["omega_n_rad_s"], rtol=RTOL)
    assert_allclose(modes.by_name(ModeName.PHUGOID).zeta, ph["zeta"], rtol=RTOL)


def test_mode_set_serialises_and_tabulates():
    modes = classify_modes(synthetic_model(airplane_blocks(), seed=1))
    data = json.loads(json.dumps(modes.to_dict()))
    assert [m["name"] for m in data["modes"]] == list(modes.names())
    assert_allclose(data["modes"][0]["eigenvalue"]["imag"], 3.0 * math.sqrt(1 - 0.16), rtol=RTOL)
    rows = modes.table()
    assert len(rows) == 5 and all(len(row) == len(TABLE_COLUMNS) for row in rows)
    assert rows[0][0] == ModeName.SHORT_PERIOD and rows[0][2] == "3" and rows[0][3] == "0.400"
    assert rows[3][5] == "0.4"  # roll time constant [s]


def test_linear_model_round_trip_and_checks():
    model = synthetic_model(airplane_blocks(), seed=1)
    again = LinearModel.from_dict(json.loads(json.dumps(model.to_dict())))
    for attr in ("A", "B", "C", "D"):
        assert_allclose(getattr(again, attr), getattr(model, attr), rtol=0, atol=0)
    assert again.state_names == model.state_names and again.condition == {"case": "synthetic"}
    values, right, left = model.subsystem(STATES).eigen()
    assert_allclose(left @ right, np.eye(8), atol=1e-10)
    assert_allclose(model.subsystem(STATES).A @ right, right * values, atol=1e-9)
    with pytest.raises(AnalysisError, match=r"matrix B has shape \(2, 1\); expected \(2, 2\)"):
        LinearModel(A=np.eye(2), B=np.ones((2, 1)), C=np.eye(2), D=np.zeros((2, 2)),
                    state_names=("a", "b"), input_names=("x", "y"), output_names=("a", "b"))
    with pytest.raises(AnalysisError, match="unknown keys"):
        LinearModel.from_dict({**model.to_dict(), "E": []})
    with pytest.raises(AnalysisError, match="defective"):
        LinearModel(A=[[0.0, 1.0], [0.0, 0.0]], B=np.zeros((2, 0)), C=np.zeros((0, 2)), D=np.zeros((0, 0)),
                    state_names=("x", "v"), input_names=(), output_names=()).eigen()


def test_slow_roll_at_high_alpha_is_told_from_the_spiral():
    # The F-18/HARV's lateral matrix at its Trim State 1 (alpha 17.2 deg), from `sortie linearize
    # f18-harv-elevator-pulse`: the roll root -0.563 1/s participates more in phi (62 %) than in p
    # (22 %), as does the spiral -0.0266 1/s (phi 28 %); the faster is the roll mode.
    a = np.array([[-1.226706e-01, 2.956759e-01, -9.545443e-01, 1.342395e-01],
                  [-7.055096e+00, -8.454465e-01, 7.043021e-01, 0.0],
                  [3.193896e-01, -7.861984e-03, -8.247934e-02, 0.0],
                  [0.0, 1.0, 3.092657e-01, 0.0]])
    model = LinearModel(state_names=(BETA, P, R, PHI), input_names=(), output_names=(),
                        A=a, B=np.zeros((4, 0)), C=np.zeros((0, 4)), D=np.zeros((0, 0)))
    modes = classify_modes(model)
    assert modes.by_name(ModeName.ROLL).eigenvalue.real == pytest.approx(-0.5631, abs=1e-4)
    assert modes.by_name(ModeName.SPIRAL).eigenvalue.real == pytest.approx(-0.02664, abs=1e-5)
    assert modes.by_name(ModeName.DUTCH_ROLL).eigenvalue.imag == pytest.approx(1.4967, abs=1e-4)
