"""Beta-Bernoulli posterior state shared by the Bayesian policies."""

from __future__ import annotations

import numpy as np

from tslp_core.posterior import beta_prior
from tslp_core.types import BanditProblem, FloatArray, IntArray


class BetaPosteriorPolicy:
    """Holds Beta(alpha, beta) for every (run, arm), starting from TSLP's prior of strength S.

    :param S: prior strength: the prior q counts as S pseudo-trials, Beta(S q, S (1 - q));
        0 gives the uniform Beta(1, 1)
    """

    def __init__(self, S: float = 0.0) -> None:
        beta_prior(np.array([0.5]), S)  # validates S now, not at the first reset
        self.S = float(S)

    def reset(self, problem: BanditProblem, n_runs: int) -> None:
        alpha, beta = beta_prior(problem.prior, self.S)
        shape = (n_runs, problem.n_arms)
        self.alpha = np.broadcast_to(alpha, shape).copy()
        self.beta = np.broadcast_to(beta, shape).copy()
        self._rows = np.arange(n_runs)
        self.t = 0

    def update(self, arms: IntArray, rewards: FloatArray) -> None:
        self.alpha[self._rows, arms] += rewards
        self.beta[self._rows, arms] += 1.0 - rewards
        self.t += 1

    def posterior_mean(self) -> FloatArray:
        return self.alpha / (self.alpha + self.beta)
