"""TSLP without a hand-tuned prior strength: a mixture prior over S, inferred exactly."""

from __future__ import annotations

import re

import numpy as np

from tslp_core.beta_argmax import sample_beta_argmax
from tslp_core.errors import InputError
from tslp_core.posterior import beta_prior
from tslp_core.types import BanditProblem, FloatArray, IntArray
from tslp_policies.thompson import ThompsonSampling

DEFAULT_STRENGTHS = "0,2,5,10,20,50,100"


def parse_strengths(text: str | float) -> tuple[float, ...]:
    """``"0,5,50"`` (or ``0/5/50``, ``0;5;50``, ``0 5 50``) -> (0.0, 5.0, 50.0), checked."""
    parts = [part for part in re.split(r"[,;/\s]+", str(text).strip()) if part]
    try:
        strengths = tuple(float(part) for part in parts)
    except ValueError:
        raise InputError(f"tslp-mix: strengths must be numbers separated by ',' or '/', got {text!r}") from None
    if not strengths or any(not np.isfinite(s) or s < 0 for s in strengths) or len(set(strengths)) != len(strengths):
        raise InputError(f"tslp-mix: strengths must be distinct finite numbers >= 0, got {text!r}")
    return strengths


class MixtureThompsonSampling(ThompsonSampling):
    """Thompson sampling with a mixture prior over the prior strength S.

    Model: S is one of ``strengths``, each equally likely a priori; given S every arm's success
    probability is Beta(S q, S (1 - q)) (Beta(1, 1) for S = 0), independently. The posterior
    weight of S is proportional to the Beta-Binomial marginal likelihood of the rewards seen so
    far, prod_k B(a_k + s_k, b_k + f_k) / B(a_k, b_k); it is updated reward by reward in O(R C)
    for C strengths. Given S an arm's posterior is Beta(a_k + s_k, b_k + f_k). An action draws
    S from its posterior, then one Beta draw per arm, and takes the argmax.

    Cost per learning step: O(R C) for the weights and one Thompson draw over K; per evaluation
    of n actions up to C times Thompson sampling's. With one strength it is TSLP with that S,
    draw for draw.

    :param strengths: the strengths S mixed over, separated by ',' (quote them:
        tslp-mix:strengths="0,5,50") or '/'
    """

    def __init__(self, strengths: str = DEFAULT_STRENGTHS) -> None:
        self.strengths = parse_strengths(strengths)
        super().__init__(S=self.strengths[0])
        self._single = len(self.strengths) == 1

    def reset(self, problem: BanditProblem, n_runs: int) -> None:
        super().reset(problem, n_runs)
        if self._single:
            return
        shape = (n_runs, problem.n_arms)
        priors = [beta_prior(problem.prior, s) for s in self.strengths]
        self.alpha0 = np.stack([np.broadcast_to(a, shape) for a, _ in priors])  # (C, R, K)
        self.beta0 = np.stack([np.broadcast_to(b, shape) for _, b in priors])
        self.successes = np.zeros(shape)
        self.failures = np.zeros(shape)
        self.log_weights = np.zeros((n_runs, len(self.strengths)))

    def update(self, arms: IntArray, rewards: FloatArray) -> None:
        if self._single:
            super().update(arms, rewards)
            return
        rows = self._rows
        a, b = self.alpha0[:, rows, arms], self.beta0[:, rows, arms]  # (C, R)
        s, f = self.successes[rows, arms], self.failures[rows, arms]
        chance = np.where(rewards > 0.5, a + s, b + f) / (a + b + s + f)  # predictive P(this reward | S)
        self.log_weights += np.log(chance).T
        self.successes[rows, arms] += rewards
        self.failures[rows, arms] += 1.0 - rewards
        self.t += 1

    def weights(self) -> FloatArray:
        """(R, C): the posterior probability of each strength in every run."""
        shifted = np.exp(self.log_weights - self.log_weights.max(axis=1, keepdims=True))
        return shifted / shifted.sum(axis=1, keepdims=True)

    def select(self, rng: np.random.Generator) -> IntArray:
        if self._single:
            return super().select(rng)
        return self.sample_actions(1, rng)[:, 0]

    def sample_actions(self, n: int, rng: np.random.Generator) -> IntArray:
        if self._single:
            return super().sample_actions(n, rng)
        cumulative = np.cumsum(self.weights(), axis=1)
        drawn = rng.random((len(cumulative), n))
        components = np.minimum((drawn[:, :, None] > cumulative[:, None, :]).sum(axis=2), len(self.strengths) - 1)
        actions = np.zeros(components.shape, dtype=np.intp)
        for c in range(len(self.strengths)):
            chosen = components == c
            rows = np.flatnonzero(chosen.any(axis=1))
            if rows.size:
                draws = sample_beta_argmax(self.alpha0[c, rows] + self.successes[rows],
                                           self.beta0[c, rows] + self.failures[rows], n, rng)
                actions[rows] = np.where(chosen[rows], draws, actions[rows])
        return actions

    def posterior_mean(self) -> FloatArray:
        if self._single:
            return super().posterior_mean()
        means = (self.alpha0 + self.successes) / (self.alpha0 + self.beta0 + self.successes + self.failures)
        return np.einsum("rc,crk->rk", self.weights(), means)
