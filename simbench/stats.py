"""95% percentile-bootstrap intervals for leaderboard means and rank correlations (scipy.stats.bootstrap).

The percentile method, unlike a normal approximation, keeps an interval of 0 / 1 outcomes inside [0, 1].
The resampling seed is fixed, so a leaderboard is reproducible from its results file.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
from scipy.stats import bootstrap, spearmanr

LEVEL = 0.95
RESAMPLES = 2000
SEED = 0


def _mean_of_means(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean([np.mean(sample, axis=axis) for sample in samples], axis=0)


def mean_interval(values: Sequence[float]) -> tuple[float, float]:
    """Interval of the mean of one sample; a sample of under two values, or of one value repeated, is its
    own interval."""
    return stratified_interval([values])


def stratified_interval(groups: Sequence[Sequence[float]]) -> tuple[float, float]:
    """Interval of the mean of the groups' means (e.g. an agent's mean over scenarios), each group resampled
    on its own so that every scenario keeps its weight."""
    samples = [np.asarray(group, dtype=float) for group in groups if len(group)]
    if not samples:
        return float("nan"), float("nan")
    point = float(_mean_of_means(*samples))
    if any(len(sample) < 2 for sample in samples) or all(np.ptp(sample) == 0 for sample in samples):
        return point, point
    result = bootstrap(
        samples,
        _mean_of_means,
        confidence_level=LEVEL,
        n_resamples=RESAMPLES,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(SEED),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def rank_correlation(first: np.ndarray, second: np.ndarray) -> tuple[float, float, float]:
    """Spearman's rho across the rows (agents) between the row means of two [agents, scenes] arrays (NaN: no
    value), with its 95% percentile-bootstrap interval from resampling the scenes, the same scenes for every
    row of both: how much the correlation owes to the sample of scenes. (rho, low, high); NaN where a
    mean is constant across the agents, since ranks are then undefined."""
    first, second = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    agents = len(first)

    def rho(*rows: np.ndarray) -> float:
        means = np.nanmean(np.stack(rows), axis=1)  # a row of NaN only: NaN, and so is rho
        return float(spearmanr(means[:agents], means[agents:]).statistic)

    rows = (*first, *second)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a resample with a constant mean: NaN, and so the interval is NaN
        point = rho(*rows)
        if not np.isfinite(point) or first.shape[1] < 2:
            return point, float("nan"), float("nan")
        result = bootstrap(
            rows,
            rho,
            paired=True,
            vectorized=False,
            confidence_level=LEVEL,
            n_resamples=RESAMPLES,
            method="percentile",
            rng=np.random.default_rng(SEED),
        )
    return point, float(result.confidence_interval.low), float(result.confidence_interval.high)
