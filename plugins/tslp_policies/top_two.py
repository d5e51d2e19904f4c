"""Top-Two Thompson sampling with the learned prior: explore to identify the best arm."""

from __future__ import annotations

import numpy as np

from tslp_core.beta_argmax import sample_beta_argmax
from tslp_core.errors import InputError
from tslp_core.posterior import sample_argmax
from tslp_core.types import IntArray
from tslp_policies.thompson import ThompsonSampling


RECOMMENDATIONS = ("mean", "sample")


class TopTwoThompsonSampling(ThompsonSampling):
    """Top-Two Thompson sampling (Russo 2016) on TSLP's Beta posterior of strength S.

    The evaluation protocol scores what a policy would do, not what it earned while learning,
    which makes the task one of identifying the best arm. At each learning step one posterior
    draw names a leader; with probability ``leader_share`` the leader is pulled, otherwise a
    challenger: the first of ``tries`` further draws whose argmax is another arm (when all
    ``tries`` name the leader, the arm with the best posterior mean after it). Evaluation actions
    are its recommendation: the arm of highest posterior mean (``recommend="mean"``, ties broken
    at random), or Thompson draws, the leader's distribution (``recommend="sample"``).

    Cost per learning step: 1 + ``tries`` argmax draws over K (:mod:`tslp_core.beta_argmax`,
    far fewer Beta draws than arms); per evaluation O(R K) for "mean", Thompson sampling's for
    "sample".

    :param S: prior strength of the Beta posterior (0: uniform)
    :param leader_share: probability of pulling the leader rather than a challenger, in (0, 1]
    :param tries: posterior draws spent looking for a challenger per step
    :param recommend: "mean" (the best posterior mean) or "sample" (Thompson draws) at evaluations
    """

    def __init__(self, S: float = 5.0, leader_share: float = 0.5, tries: int = 10, recommend: str = "mean") -> None:
        if not 0.0 < leader_share <= 1.0:
            raise InputError(f"ttts: leader_share must lie in (0, 1], got {leader_share}")
        if tries < 1:
            raise InputError(f"ttts: tries must be at least 1, got {tries}")
        if recommend not in RECOMMENDATIONS:
            raise InputError(f"ttts: recommend must be one of {', '.join(RECOMMENDATIONS)}, got {recommend!r}")
        super().__init__(S=S)
        self.leader_share = float(leader_share)
        self.tries = int(tries)
        self.recommend = recommend

    def sample_actions(self, n: int, rng: np.random.Generator) -> IntArray:
        if self.recommend == "sample":
            return super().sample_actions(n, rng)
        return sample_argmax(self.posterior_mean(), n, rng)

    def select(self, rng: np.random.Generator) -> IntArray:
        draws = sample_beta_argmax(self.alpha, self.beta, 1 + self.tries, rng)
        leader = draws[:, 0]
        differs = draws[:, 1:] != leader[:, None]
        challenger = draws[self._rows, 1 + differs.argmax(axis=1)]
        runner_up = np.where(np.arange(self.alpha.shape[1]) == leader[:, None], -np.inf, self.posterior_mean()).argmax(axis=1)
        challenger = np.where(differs.any(axis=1), challenger, runner_up)
        return np.where(rng.random(len(leader)) < self.leader_share, leader, challenger)
