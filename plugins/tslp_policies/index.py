"""Index policies: always an arm with the highest index, ties broken at random.

Greedy and the ground-truth oracle have fixed indices (the prior q, the truth p); UCB1 and
Bayes-UCB recompute theirs from what they have learned.
"""

from __future__ import annotations

import numpy as np
from scipy.special import betaincinv

from tslp_core.posterior import PRIOR_CLIP, sample_argmax
from tslp_core.errors import InputError
from tslp_core.types import BanditProblem, FloatArray, IntArray
from tslp_policies.beta import BetaPosteriorPolicy


class IndexPolicy:
    """Base: subclasses define ``index()`` of shape (R, K)."""

    def index(self) -> FloatArray:
        raise NotImplementedError

    def select(self, rng: np.random.Generator) -> IntArray:
        return sample_argmax(self.index(), 1, rng)[:, 0]

    def sample_actions(self, n: int, rng: np.random.Generator) -> IntArray:
        return sample_argmax(self.index(), n, rng)


class FixedIndexPolicy(IndexPolicy):
    """A policy that never learns: its index and its estimate are one fixed vector."""

    def values(self, problem: BanditProblem) -> FloatArray:
        raise NotImplementedError

    def reset(self, problem: BanditProblem, n_runs: int) -> None:
        self._values = np.broadcast_to(np.asarray(self.values(problem), dtype=float), (n_runs, problem.n_arms))

    def update(self, arms: IntArray, rewards: FloatArray) -> None:
        pass

    def index(self) -> FloatArray:
        return self._values

    def posterior_mean(self) -> FloatArray:
        return self._values


class Greedy(FixedIndexPolicy):
    """Always an arm with the highest prior q: what a robot does that trusts its network."""

    def values(self, problem: BanditProblem) -> FloatArray:
        return problem.prior


class GroundTruthOracle(FixedIndexPolicy):
    """Always an arm with the highest true p: the upper bound of the benchmark."""

    def values(self, problem: BanditProblem) -> FloatArray:
        if problem.truth is None:
            raise InputError("the oracle policy needs the truth p; register it with uses_truth=True")
        return problem.truth


class UCB1(IndexPolicy):
    """UCB1 (Auer et al. 2002): empirical mean + sqrt(2 ln t / n).

    With S > 0 every arm starts with S pseudo-pulls whose mean is the prior q (clipped like the
    Beta prior), so the prior counts as S observations; with S = 0 each arm is tried once first.

    :param S: pseudo-pulls per arm at the prior q before any real pull (0: none)
    """

    def __init__(self, S: float = 0.0) -> None:
        if not np.isfinite(S) or S < 0:
            raise InputError(f"prior strength S must be a finite number >= 0, got {S}")
        self.S = float(S)

    def reset(self, problem: BanditProblem, n_runs: int) -> None:
        shape = (n_runs, problem.n_arms)
        self.pulls = np.full(shape, self.S)
        self.wins = np.broadcast_to(self.S * np.clip(problem.prior, *PRIOR_CLIP), shape).copy()
        self._rows = np.arange(n_runs)

    def update(self, arms: IntArray, rewards: FloatArray) -> None:
        self.pulls[self._rows, arms] += 1.0
        self.wins[self._rows, arms] += rewards

    def posterior_mean(self) -> FloatArray:
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.pulls > 0, self.wins / self.pulls, 0.5)

    def index(self) -> FloatArray:
        total = self.pulls.sum(axis=1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            bonus = np.sqrt(2.0 * np.log(np.maximum(total, 1.0)) / self.pulls)
        return np.where(self.pulls > 0, self.posterior_mean() + bonus, np.inf)


class BayesUCB(BetaPosteriorPolicy, IndexPolicy):
    """Bayes-UCB (Kaufmann et al. 2012, c = 0): the 1 - 1/(t+1) quantile of each posterior.

    t counts the pulls made so far plus one, so the first pull uses the posterior median.
    """

    def index(self) -> FloatArray:
        level = 1.0 - 1.0 / (self.t + 2.0)
        return betaincinv(self.alpha, self.beta, level)


class EpsilonGreedy(BetaPosteriorPolicy):
    """With probability epsilon a uniformly random arm, otherwise the best posterior mean
    (Beta posterior with TSLP's prior of strength S).

    :param epsilon: probability of a uniformly random arm at each step, in [0, 1]
    :param S: prior strength of the Beta posterior whose mean is followed (0: uniform)
    """

    def __init__(self, epsilon: float = 0.1, S: float = 0.0) -> None:
        if not 0.0 <= epsilon <= 1.0:
            raise InputError(f"epsilon must lie in [0, 1], got {epsilon}")
        super().__init__(S)
        self.epsilon = float(epsilon)

    def sample_actions(self, n: int, rng: np.random.Generator) -> IntArray:
        runs, arms = self.alpha.shape
        best = sample_argmax(self.posterior_mean(), n, rng)
        explore = rng.random((runs, n)) < self.epsilon
        return np.where(explore, rng.integers(0, arms, size=(runs, n)), best)

    def select(self, rng: np.random.Generator) -> IntArray:
        return self.sample_actions(1, rng)[:, 0]
