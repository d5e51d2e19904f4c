"""Thompson sampling, TSLP's policy: pull the argmax of one posterior draw per arm."""

from __future__ import annotations

import numpy as np

from tslp_core.types import IntArray
from tslp_policies.beta import BetaPosteriorPolicy

_DRAWS_PER_CHUNK = 1_000_000
"""Evaluation draws Beta samples for (R, chunk, K) at a time to bound memory."""


class ThompsonSampling(BetaPosteriorPolicy):
    """TS with a Beta prior of strength S set from the prior model (S = 0: uniform Beta(1, 1))."""

    def select(self, rng: np.random.Generator) -> IntArray:
        return rng.beta(self.alpha, self.beta).argmax(axis=1)

    def sample_actions(self, n: int, rng: np.random.Generator) -> IntArray:
        runs, arms = self.alpha.shape
        chunk = max(1, min(n, _DRAWS_PER_CHUNK // (runs * arms)))
        alpha, beta = self.alpha[:, None, :], self.beta[:, None, :]
        parts = [
            rng.beta(alpha, beta, size=(runs, min(chunk, n - start), arms)).argmax(axis=2)
            for start in range(0, n, chunk)
        ]
        return np.concatenate(parts, axis=1)
