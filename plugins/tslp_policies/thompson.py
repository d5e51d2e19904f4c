"""Thompson sampling, TSLP's policy: pull the argmax of one posterior draw per arm."""

from __future__ import annotations

import numpy as np

from tslp_core.beta_argmax import sample_beta_argmax
from tslp_core.types import IntArray
from tslp_policies.beta import BetaPosteriorPolicy


class ThompsonSampling(BetaPosteriorPolicy):
    """TS with a Beta prior of strength S set from the prior model (S = 0: uniform Beta(1, 1))."""

    def select(self, rng: np.random.Generator) -> IntArray:
        return rng.beta(self.alpha, self.beta).argmax(axis=1)

    def sample_actions(self, n: int, rng: np.random.Generator) -> IntArray:
        # Same distribution as n rounds of `select`, from far fewer Beta draws.
        return sample_beta_argmax(self.alpha, self.beta, n, rng)
