"""Boltzmann (softmax) exploration on a Beta posterior seeded by the learned prior."""

import numpy as np

from tslp_core.errors import InputError
from tslp_core.posterior import beta_prior


class Boltzmann:
    """Pull arm k with probability proportional to exp(mean_k / tau).

    The means are those of Beta posteriors that start from TSLP's prior of strength S. Draws use
    the Gumbel-max trick (argmax of mean / tau plus Gumbel noise), so one step costs O(R K) and
    every random number comes from the engine's rng.

    :param tau: temperature: small follows the best mean, large explores uniformly (> 0)
    :param S: prior strength of the Beta posterior, Beta(S q, S (1 - q)); 0 is uniform
    """

    def __init__(self, tau: float = 0.05, S: float = 5.0) -> None:
        if not np.isfinite(tau) or tau <= 0:
            raise InputError(f"boltzmann: tau must be a positive number, got {tau}")
        beta_prior(np.array([0.5]), S)  # checks S now, with tslp's own message
        self.tau, self.S = float(tau), float(S)

    def reset(self, problem, n_runs):
        alpha, beta = beta_prior(problem.prior, self.S)  # problem.prior is (R, K)
        self.alpha = np.broadcast_to(alpha, (n_runs, problem.n_arms)).copy()
        self.beta = np.broadcast_to(beta, (n_runs, problem.n_arms)).copy()
        self.rows = np.arange(n_runs)

    def select(self, rng):
        return self.sample_actions(1, rng)[:, 0]

    def update(self, arms, rewards):
        self.alpha[self.rows, arms] += rewards
        self.beta[self.rows, arms] += 1.0 - rewards

    def sample_actions(self, n, rng):
        runs, arms = self.alpha.shape
        logits = self.posterior_mean() / self.tau
        return (logits[:, None, :] + rng.gumbel(size=(runs, n, arms))).argmax(axis=2)

    def posterior_mean(self):
        return self.alpha / (self.alpha + self.beta)
