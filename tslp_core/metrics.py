"""Prior mismatch and score statistics."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats

from tslp_core.errors import InputError
from tslp_core.types import FloatArray


PAIRWISE_MAX_ARMS = 1000
"""Up to this K, tau-b is computed over all pairs at once (fast for the paper's K = 100)."""


def kendall_tau_b(x: FloatArray, y: FloatArray) -> FloatArray:
    """Kendall's tie-corrected tau-b between rows of ``x`` and ``y``, both (n_sets, K) or (K,).

    Vectorised over all K(K-1)/2 pairs of every row. A row in which x or y is constant has no
    defined tau and gives NaN, as :func:`scipy.stats.kendalltau` does.
    """
    x, y = np.atleast_2d(np.asarray(x, dtype=float)), np.atleast_2d(np.asarray(y, dtype=float))
    if x.shape != y.shape:
        raise InputError(f"kendall_tau_b needs arrays of one shape, got {x.shape} and {y.shape}")
    if x.shape[1] > PAIRWISE_MAX_ARMS:  # the pairwise arrays grow as K^2: scipy's O(K log K) instead
        return np.array([stats.kendalltau(a, b, variant="b").statistic for a, b in zip(x, y)])
    upper = np.triu_indices(x.shape[1], k=1)
    sx = np.sign(x[:, :, None] - x[:, None, :])[:, upper[0], upper[1]]
    sy = np.sign(y[:, :, None] - y[:, None, :])[:, upper[0], upper[1]]
    with np.errstate(invalid="ignore", divide="ignore"):
        return (sx * sy).sum(axis=1) / np.sqrt((sx * sx).sum(axis=1) * (sy * sy).sum(axis=1))


def prior_mismatch(prior: FloatArray, truth: FloatArray) -> FloatArray:
    """The paper's prior mismatch M = (1 - tau_b) / 2 of each arm set: 0 when q ranks the arms
    exactly as p does, 1 when it ranks them in reverse, 0.5 for no relation."""
    return (1.0 - kendall_tau_b(prior, truth)) / 2.0


@dataclass(frozen=True)
class ScoreStats:
    """Mean, sample standard deviation and 95 % Student-t confidence interval of the mean.

    With one score the standard deviation and the interval are undefined: NaN here, None in
    :meth:`as_dict` (JSON has no NaN), "undefined" wherever they are printed.
    """

    n: int
    mean: float
    std: float
    ci_low: float
    ci_high: float

    def as_dict(self) -> dict[str, float | None]:
        return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in asdict(self).items()}


def number_text(value: float | None, spec: str = ".2f") -> str:
    """A statistic as printed: ``undefined`` where it has no value (one rollout, say)."""
    return "undefined" if value is None or not np.isfinite(value) else format(value, spec)


def interval_text(low: float | None, high: float | None, spec: str = ".2f") -> str:
    """``[low, high]``, or ``undefined`` where the interval has no value."""
    if low is None or high is None or not (np.isfinite(low) and np.isfinite(high)):
        return "undefined"
    return f"[{format(low, spec)}, {format(high, spec)}]"


def score_stats(scores: FloatArray, confidence: float = 0.95) -> ScoreStats:
    """Statistics of a flat array of episode scores (one per rollout)."""
    scores = np.asarray(scores, dtype=float).ravel()
    n = len(scores)
    if n == 0:
        raise InputError("no scores to summarise")
    mean = float(scores.mean())
    if n == 1:
        return ScoreStats(1, mean, float("nan"), float("nan"), float("nan"))
    std = float(scores.std(ddof=1))
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1) * std / np.sqrt(n))
    return ScoreStats(n, mean, std, mean - half, mean + half)
