"""Monte Carlo statistics against distributions with known answers: each interval covers the true
value about as often as its confidence says, over many seeded experiments."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sortie.analysis.monte_carlo import (
    convergence,
    exceedance_probability,
    mean_interval,
    percentile_interval,
    result_statistics,
    std_interval,
)

EXPERIMENTS = 200  # seeded repetitions per coverage check
# With 200 experiments the observed coverage of a 95 % interval has a standard error of 1.5 %:
# 0.905 .. 0.99 is about -3 .. +3 standard errors (an interval that is too short or too long fails).
COVERAGE_BOUNDS = (0.905, 0.99)


def _coverage(estimate, truth, n: int, draw) -> float:
    rng = np.random.default_rng(12345)
    hits = 0
    for _ in range(EXPERIMENTS):
        e = estimate(draw(rng, n))
        hits += e.low <= truth <= e.high
    return hits / EXPERIMENTS


def _squared_uniform(rng, n):  # y = x^2, x ~ U(0, 1): E y = 1/3, sd = sqrt(4/45), median 1/4, P(y > 0.81) = 0.1
    return rng.uniform(0.0, 1.0, n) ** 2


@pytest.mark.parametrize("name, estimate, truth", [
    ("mean", mean_interval, 1 / 3),
    ("std", std_interval, math.sqrt(4 / 45)),
    ("median", lambda v: percentile_interval(v, 50.0), 0.25),
    ("95th percentile", lambda v: percentile_interval(v, 95.0), 0.95 ** 2),
    ("P(y > 0.81)", lambda v: exceedance_probability(v, 0.81).probability, 0.1),
])
def test_intervals_cover_the_true_value_of_a_function_of_a_uniform_parameter(name, estimate, truth):
    coverage = _coverage(estimate, truth, 200, _squared_uniform)
    assert COVERAGE_BOUNDS[0] <= coverage <= COVERAGE_BOUNDS[1], f"{name}: coverage {coverage:.3f}"


def test_a_skewed_distribution_keeps_the_bootstrap_interval_of_its_spread():
    # exponential(1): sd 1, far from normal (the chi-square interval would cover about 75 % at n = 100)
    coverage = _coverage(std_interval, 1.0, 100, lambda rng, n: rng.exponential(1.0, n))
    assert 0.85 <= coverage <= 0.99, coverage  # the percentile bootstrap runs a little short on skewed data


def test_estimates_of_a_large_normal_sample():
    values = np.random.default_rng(7).normal(10.0, 2.0, 20_000)
    stats = result_statistics("x", values, percentiles=(5, 50, 95), limit=13.29, above=True)
    assert stats.cases == 20_000 and stats.missing == 0
    assert_allclose(stats.mean.value, 10.0, atol=0.05)
    assert_allclose(stats.std.value, 2.0, rtol=0.02)
    for percent, z in ((5, -1.6449), (50, 0.0), (95, 1.6449)):
        e = stats.percentiles[float(percent)]
        assert e.low <= e.value <= e.high and e.high - e.low < 0.2
        assert_allclose(e.value, 10.0 + 2.0 * z, atol=0.1)
    # P(x > mean + 1.645 sd) = 0.05
    assert stats.exceedance.probability.low <= 0.05 <= stats.exceedance.probability.high


def test_no_exceedance_still_bounds_the_probability():
    e = exceedance_probability(np.zeros(300), 1.0)
    assert e.count == 0 and e.probability.value == 0.0 and e.probability.low == 0.0
    assert_allclose(e.probability.high, 3.0 / 300, rtol=0.25)  # the rule of three: 95 % bound near 3/n


def test_failed_cases_are_counted_as_missing_and_too_few_cases_give_no_bounds():
    stats = result_statistics("x", [1.0, math.nan, 2.0], percentiles=(5,))
    assert stats.cases == 2 and stats.missing == 1
    assert math.isnan(stats.percentiles[5.0].low)  # no two draws bound the 5th percentile
    assert math.isnan(result_statistics("x", [math.nan]).mean.value)


def test_convergence_narrows_with_the_number_of_cases():
    values = _squared_uniform(np.random.default_rng(3), 2000)
    curve = convergence("y", values, limit=0.81)
    assert curve.cases[0] == 2 and curve.cases[-1] == 2000 and np.all(np.diff(curve.cases) > 0)
    width = curve.mean[:, 2] - curve.mean[:, 1]
    assert width[-1] < width[5] / 5  # ~ 1/sqrt(n)
    assert curve.exceedance[-1, 1] <= 0.1 <= curve.exceedance[-1, 2]
    assert_allclose(curve.mean[-1, 0], values.mean())
