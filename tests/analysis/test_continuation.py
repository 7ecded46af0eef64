"""Continuation engine against the thesis's analytic example x' = x³ + C1·x + C2 and a Hopf normal form."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sortie.analysis.continuation import continue_equilibria, cubic_fold_c2, trace_cubic_example


def test_folds_of_the_cubic_at_c1_minus_3():
    branch = trace_cubic_example(-3.0)
    folds = sorted(branch.folds, key=lambda fold: fold[0])
    assert len(folds) == 2
    # f = x³ - 3x + C2: folds where 3x² - 3 = 0, x = ±1, C2 = -x³ + 3x = ±2 (x = +1 at C2 = +2)
    assert_allclose([p for p, _ in folds], [-2.0, 2.0], atol=1e-6)
    assert_allclose([x[0] for _, x in folds], [-1.0, 1.0], atol=1e-4)  # x error ~ sqrt(C2 error)


def test_three_equilibria_between_the_folds_and_their_stability():
    branch = trace_cubic_example(-3.0)
    x, c2 = branch.states[:, 0], branch.params
    # at C2 = 0 the three roots are -sqrt(3), 0, sqrt(3): the branch crosses C2 = 0 three times
    crossings = np.sum(np.diff(np.sign(c2)) != 0)
    assert crossings == 3
    # As the thesis writes equation 1.9 (x' = x³ + C1 x + C2), df/dx = 3x² + C1: the middle branch
    # (|x| < 1) is STABLE and the outer two unstable. The thesis's text says "1 unstable and 2
    # stable" -- true of x' = -(x³ + C1 x + C2), checked below.
    middle, outer = np.abs(x) < 0.99, np.abs(x) > 1.01
    assert branch.stable[middle].all()
    assert not branch.stable[outer].any()
    flipped = continue_equilibria(lambda x, c2: -(x ** 3 - 3 * x + c2), np.array([x[0]]), c2[0], (-3.0, 3.0),
                                  step=0.05, max_step=0.1)
    xf = flipped.states[:, 0]
    assert not flipped.stable[np.abs(xf) < 0.99].any()
    assert flipped.stable[np.abs(xf) > 1.01].all()


@pytest.mark.parametrize("c1", [0.0, 0.5, 3.0], ids=lambda c: f"C1={c}")
def test_no_fold_for_non_negative_c1(c1):
    branch = trace_cubic_example(c1)
    assert branch.folds == []
    assert np.all(np.diff(branch.states[:, 0]) < 0)  # x(C2) single-valued, decreasing


@pytest.mark.parametrize("c1", [-2.5, -1.0, -0.3, -0.05], ids=lambda c: f"C1={c}")
def test_fold_locus_and_the_cusp(c1):
    branch = trace_cubic_example(c1, step=0.01)
    found = sorted(p for p, _ in branch.folds)
    expected = sorted(cubic_fold_c2(c1))
    # fold curve C2 = ±2(-C1/3)^{3/2}
    assert_allclose(found, expected, atol=1e-6)
    assert_allclose(sorted(abs(x[0]) for _, x in branch.folds), [np.sqrt(-c1 / 3)] * 2, rtol=1e-3)


def test_folds_merge_at_the_cusp():
    gaps = [np.ptp([p for p, _ in trace_cubic_example(c1, step=0.01).folds]) for c1 in (-1.0, -0.3, -0.05)]
    assert gaps[0] > gaps[1] > gaps[2] > 0
    assert gaps[-1] == pytest.approx(4 * (0.05 / 3) ** 1.5, rel=1e-4)  # -> 0 as C1 -> 0


def test_hopf_of_the_normal_form():
    # x' = mu x - y - x(x²+y²), y' = x + mu y - y(x²+y²): Hopf at mu = 0 with frequency 1
    def f(z, mu):
        x, y = z
        r2 = x * x + y * y
        return np.array([mu * x - y - x * r2, x + mu * y - y * r2])

    branch = continue_equilibria(f, np.zeros(2), -1.0, (-1.0, 1.0), step=0.1)
    assert len(branch.hopfs) == 1 and branch.folds == []
    assert branch.hopfs[0][0] == pytest.approx(0.0, abs=1e-8)
    assert branch.hopf_frequencies[0] == pytest.approx(1.0, rel=1e-6)
    assert branch.stable[branch.params < 0].all() and not branch.stable[branch.params > 0].any()
    assert set(branch.to_dict()) >= {"params", "states", "folds", "hopfs", "stable"}
