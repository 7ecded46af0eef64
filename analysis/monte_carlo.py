"""Monte Carlo statistics of a sweep's results: estimates with confidence intervals, exceedance
probabilities of declared limits, and their convergence with the number of cases.

Pure numerics on arrays of independent draws (a ``random`` sweep's cases, in case order):

- mean: Student-t interval;
- standard deviation: percentile bootstrap (seeded, so the interval is reproducible), which
  holds for distributions far from normal where the chi-square interval does not;
- percentiles: distribution-free order-statistic intervals (the ranks from the binomial
  distribution of how many draws fall below the quantile);
- P(result beyond a limit): Clopper-Pearson ("exact") interval, which never covers less than
  asked, and says something even when no case exceeded (the rule of three's bound).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from sortie.io import jsonable

DEFAULT_CONFIDENCE = 0.95
DEFAULT_PERCENTILES = (5.0, 50.0, 95.0)
BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 0  # the standard deviation's interval is the same on every run of the same table


@dataclass(frozen=True)
class Estimate:
    """A value and its confidence interval (NaN bounds: too few cases to bound it)."""

    value: float
    low: float
    high: float

    def to_dict(self) -> dict:
        return jsonable({"value": self.value, "low": self.low, "high": self.high})


@dataclass(frozen=True)
class Exceedance:
    """How often a result went beyond a limit: ``above`` (result > limit) or not (result < limit)."""

    limit: float
    above: bool
    count: int  # cases beyond the limit
    cases: int  # cases with a value
    probability: Estimate  # count / cases, with its Clopper-Pearson interval

    def to_dict(self) -> dict:
        return jsonable({"limit": self.limit, "side": "above" if self.above else "below", "count": self.count,
                         "cases": self.cases, "probability": self.probability.to_dict()})


@dataclass(frozen=True)
class ResultStatistics:
    """One result's Monte Carlo statistics over the cases that gave a value."""

    result: str
    cases: int  # cases with a finite value
    missing: int  # cases without one (failed, or the result not defined for them)
    confidence: float
    mean: Estimate
    std: Estimate
    percentiles: Mapping[float, Estimate] = field(default_factory=dict)
    exceedance: Exceedance | None = None

    def to_dict(self) -> dict:
        return jsonable({"result": self.result, "cases": self.cases, "missing": self.missing,
                         "confidence": self.confidence, "mean": self.mean.to_dict(), "std": self.std.to_dict(),
                         "percentiles": {f"{p:g}": e.to_dict() for p, e in self.percentiles.items()},
                         "exceedance": None if self.exceedance is None else self.exceedance.to_dict()})


@dataclass(frozen=True)
class Convergence:
    """Estimates against the number of cases (the first ``cases[i]`` draws)."""

    result: str
    cases: np.ndarray
    mean: np.ndarray  # columns: value, low, high
    exceedance: np.ndarray | None  # the same for P(beyond the limit); None without a limit


def mean_interval(values: np.ndarray, confidence: float = DEFAULT_CONFIDENCE) -> Estimate:
    """The mean and its Student-t interval."""
    from scipy import stats

    n = values.size
    if n == 0:
        return Estimate(math.nan, math.nan, math.nan)
    mean = float(np.mean(values))
    if n < 2:
        return Estimate(mean, math.nan, math.nan)
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1) * np.std(values, ddof=1) / math.sqrt(n))
    return Estimate(mean, mean - half, mean + half)


def std_interval(values: np.ndarray, confidence: float = DEFAULT_CONFIDENCE) -> Estimate:
    """The standard deviation (ddof 1) and its percentile-bootstrap interval (seeded resamples)."""
    n = values.size
    if n < 2:
        return Estimate(math.nan, math.nan, math.nan)
    std = float(np.std(values, ddof=1))
    if n < 3:
        return Estimate(std, math.nan, math.nan)
    # resampled by hand: scipy.stats.bootstrap takes a seeded generator only from scipy 1.15
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    resampled = np.empty(BOOTSTRAP_RESAMPLES)
    batch = max(1, 2_000_000 // n)  # resamples drawn at once: at most 16 MB of indices
    for start in range(0, BOOTSTRAP_RESAMPLES, batch):
        stop = min(start + batch, BOOTSTRAP_RESAMPLES)
        resampled[start:stop] = np.std(values[rng.integers(0, n, size=(stop - start, n))], ddof=1, axis=1)
    low, high = np.percentile(resampled, [50.0 * (1 - confidence), 50.0 * (1 + confidence)])
    return Estimate(std, float(low), float(high))


def percentile_interval(values: np.ndarray, percent: float, confidence: float = DEFAULT_CONFIDENCE) -> Estimate:
    """The ``percent`` percentile and its distribution-free interval: order statistics ranked by the
    binomial distribution of the number of draws below the quantile (NaN bounds: too few cases)."""
    from scipy import stats

    n = values.size
    if n == 0:
        return Estimate(math.nan, math.nan, math.nan)
    ordered = np.sort(values)
    p, alpha = percent / 100.0, 1.0 - confidence
    low_rank = int(stats.binom.ppf(alpha / 2, n, p))  # X_(low_rank) <= q with the asked probability ...
    high_rank = int(stats.binom.ppf(1 - alpha / 2, n, p)) + 1  # ... and q <= X_(high_rank) (ranks from 1)
    low = float(ordered[low_rank - 1]) if low_rank >= 1 else math.nan
    high = float(ordered[high_rank - 1]) if high_rank <= n else math.nan
    return Estimate(float(np.percentile(ordered, percent)), low, high)


def exceedance_probability(values: np.ndarray, limit: float, above: bool = True,
                           confidence: float = DEFAULT_CONFIDENCE) -> Exceedance:
    """How often ``values`` go beyond ``limit``, with the Clopper-Pearson interval."""
    from scipy import stats

    n = values.size
    count = int(np.count_nonzero(values > limit if above else values < limit))
    if n == 0:
        return Exceedance(limit, above, 0, 0, Estimate(math.nan, math.nan, math.nan))
    interval = stats.binomtest(count, n).proportion_ci(confidence_level=confidence, method="exact")
    return Exceedance(limit, above, count, n, Estimate(count / n, float(interval.low), float(interval.high)))


def result_statistics(result: str, values: Sequence[float] | np.ndarray, confidence: float = DEFAULT_CONFIDENCE,
                      percentiles: Sequence[float] = DEFAULT_PERCENTILES, limit: float | None = None,
                      above: bool = True) -> ResultStatistics:
    """The statistics of one result over independent cases (NaN values are cases without one)."""
    values = np.asarray(values, dtype=float)
    finite = values[np.isfinite(values)]
    return ResultStatistics(
        result=result, cases=int(finite.size), missing=int(values.size - finite.size), confidence=confidence,
        mean=mean_interval(finite, confidence), std=std_interval(finite, confidence),
        percentiles={float(p): percentile_interval(finite, p, confidence) for p in percentiles},
        exceedance=None if limit is None else exceedance_probability(finite, limit, above, confidence))


def convergence(result: str, values: Sequence[float] | np.ndarray, confidence: float = DEFAULT_CONFIDENCE,
                limit: float | None = None, above: bool = True, points: int = 40) -> Convergence:
    """The mean (and the exceedance probability) with their intervals over the first n cases, for
    about ``points`` values of n spaced evenly on a log scale."""
    values = np.asarray(values, dtype=float)
    counts = np.unique(np.geomspace(2, max(values.size, 2), points).astype(int))
    counts = counts[counts <= values.size]
    means, exceeding = [], []
    for n in counts:
        head = values[:n]
        head = head[np.isfinite(head)]
        m = mean_interval(head, confidence)
        means.append((m.value, m.low, m.high))
        if limit is not None:
            e = exceedance_probability(head, limit, above, confidence).probability
            exceeding.append((e.value, e.low, e.high))
    return Convergence(result, counts, np.array(means, dtype=float).reshape(-1, 3),
                       np.array(exceeding, dtype=float).reshape(-1, 3) if limit is not None else None)
