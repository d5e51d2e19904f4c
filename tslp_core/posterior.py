"""Beta priors from a prior model's estimates, and choosing among the best arms.

Helpers shared by policies; third-party policies are welcome to use them.
"""

from __future__ import annotations

import numpy as np

from tslp_core.errors import InputError
from tslp_core.types import FloatArray, IntArray

PRIOR_CLIP = (0.01, 0.99)
"""q is clipped to this range before it sets a Beta prior, so that no parameter is 0."""


def beta_prior(q: FloatArray, strength: float) -> tuple[FloatArray, FloatArray]:
    """TSLP's prior: ``alpha = S*q``, ``beta = S*(1-q)`` with q clipped to :data:`PRIOR_CLIP`.

    ``strength`` S = 0 gives the uniform prior Beta(1, 1) on every arm.
    """
    if not np.isfinite(strength) or strength < 0:
        raise InputError(f"prior strength S must be a finite number >= 0, got {strength}")
    q = np.asarray(q, dtype=float)
    if strength == 0:
        return np.ones_like(q), np.ones_like(q)
    q = np.clip(q, *PRIOR_CLIP)
    return strength * q, strength * (1.0 - q)


def sample_argmax(values: FloatArray, n: int, rng: np.random.Generator) -> IntArray:
    """``n`` draws per row of an index of ``values`` (R, K) that attains the row's maximum.

    Ties are broken uniformly at random, so a deterministic policy facing equal arms does not
    always favour the lowest index. Returns shape (R, n).
    """
    values = np.asarray(values)
    is_max = values == values.max(axis=1, keepdims=True)
    counts = is_max.sum(axis=1)
    if np.all(counts == 1):
        return np.repeat(values.argmax(axis=1)[:, None], n, axis=1)
    rank = np.floor(rng.random((len(values), n)) * counts[:, None])  # which of the tied arms
    cumulative = np.cumsum(is_max, axis=1)
    return (cumulative[:, None, :] > rank[:, :, None]).argmax(axis=2)
