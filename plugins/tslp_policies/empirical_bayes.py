"""TSLP with its prior strength estimated from the rewards (empirical Bayes)."""

from __future__ import annotations

import numpy as np
from scipy.special import betaln

from tslp_core.errors import InputError
from tslp_core.posterior import PRIOR_CLIP
from tslp_core.types import BanditProblem, FloatArray, IntArray
from tslp_policies.thompson import ThompsonSampling


def strength_grid(low: float, high: float, points: int) -> FloatArray:
    """``points`` strengths spaced evenly in log S from ``low`` to ``high``."""
    return np.geomspace(low, high, points)


def most_likely_strength(q: FloatArray, successes: FloatArray, failures: FloatArray, grid: FloatArray) -> FloatArray:
    """(R,): per row, the S of ``grid`` that maximises the Beta-Binomial marginal likelihood
    prod_k B(S q_k + s_k, S (1 - q_k) + f_k) / B(S q_k, S (1 - q_k)) of the rewards so far.

    Only pulled arms contribute (an unpulled arm's factor is 1). Ties (no data) go to the
    smallest S of the grid.
    """
    rows, arms = np.nonzero(successes + failures)
    a = grid[:, None] * q[rows, arms]
    b = grid[:, None] * (1.0 - q[rows, arms])
    terms = betaln(a + successes[rows, arms], b + failures[rows, arms]) - betaln(a, b)  # (G, pulled)
    log_likelihood = np.zeros((len(grid), len(q)))
    np.add.at(log_likelihood.T, rows, terms.T)
    return grid[log_likelihood.argmax(axis=0)]


class EmpiricalBayesThompsonSampling(ThompsonSampling):
    """Thompson sampling whose prior strength is the one the rewards make most likely.

    Model: every arm's p is Beta(S q, S (1 - q)) with one unknown S per run. S starts at
    ``initial``; every ``every`` learning steps it is re-estimated as the maximiser of the
    Beta-Binomial marginal likelihood of all rewards so far given q
    (:func:`most_likely_strength`), over ``points`` strengths log-spaced between
    ``min_strength`` and ``max_strength``; the posterior is then Beta(S q + s, S (1 - q) + f).
    The bounds keep a few early rewards from setting an extreme S.

    Cost per learning step: Thompson sampling's; every ``every`` steps one estimate, O(G P) log-Beta
    evaluations for G grid points and P pulled (run, arm) pairs.

    :param initial: S before the first estimate (5, the paper's best overall)
    :param every: learning steps between estimates (and before the first)
    :param min_strength: smallest S considered (> 0)
    :param max_strength: largest S considered
    :param points: grid points between the bounds
    """

    def __init__(self, initial: float = 5.0, every: int = 10, min_strength: float = 1.0,
                 max_strength: float = 100.0, points: int = 41) -> None:
        if not (0 < min_strength < max_strength and np.isfinite(max_strength)):
            raise InputError(f"tslp-eb: need 0 < min_strength < max_strength, got {min_strength} and {max_strength}")
        if every < 1 or points < 2:
            raise InputError(f"tslp-eb: every must be >= 1 and points >= 2, got {every} and {points}")
        super().__init__(S=initial)
        self.every = int(every)
        self.grid = strength_grid(min_strength, max_strength, int(points))

    def reset(self, problem: BanditProblem, n_runs: int) -> None:
        super().reset(problem, n_runs)
        shape = (n_runs, problem.n_arms)
        self.q = np.broadcast_to(np.clip(problem.prior, *PRIOR_CLIP), shape)
        self.successes = np.zeros(shape)
        self.failures = np.zeros(shape)
        self.strength = np.full(n_runs, self.S)

    def update(self, arms: IntArray, rewards: FloatArray) -> None:
        super().update(arms, rewards)
        self.successes[self._rows, arms] += rewards
        self.failures[self._rows, arms] += 1.0 - rewards
        if self.t % self.every == 0:
            estimate = most_likely_strength(self.q, self.successes, self.failures, self.grid)
            if not np.array_equal(estimate, self.strength):
                self.strength = estimate
                self.alpha = estimate[:, None] * self.q + self.successes
                self.beta = estimate[:, None] * (1.0 - self.q) + self.failures
                self._schedule = None  # every arm's posterior moved: schedule afresh
