"""95% percentile-bootstrap intervals for leaderboard means (scipy.stats.bootstrap).

The percentile method, unlike a normal approximation, keeps an interval of 0 / 1 outcomes inside [0, 1].
The resampling seed is fixed, so a leaderboard is reproducible from its results file.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.stats import bootstrap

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
