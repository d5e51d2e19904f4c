"""Thompson sampling, TSLP's policy: pull the argmax of one posterior draw per arm."""

from __future__ import annotations

import numpy as np

from tslp_core.beta_argmax import StepSchedule, sample_beta_argmax
from tslp_core.types import BanditProblem, FloatArray, IntArray
from tslp_policies.beta import BetaPosteriorPolicy

BLOCK_STEPS = 20
"""Learning steps scheduled at once (tslp_core.beta_argmax.StepSchedule)."""


class ThompsonSampling(BetaPosteriorPolicy):
    """TS with a Beta prior of strength S set from the prior model (S = 0: uniform Beta(1, 1))."""

    def reset(self, problem: BanditProblem, n_runs: int) -> None:
        super().reset(problem, n_runs)
        self._schedule: StepSchedule | None = None

    def select(self, rng: np.random.Generator) -> IntArray:
        # Same distribution as rng.beta(alpha, beta).argmax(axis=1), from far fewer Beta draws.
        if self._schedule is None or self._schedule.done:
            self._schedule = StepSchedule(self.alpha, self.beta, BLOCK_STEPS, rng)
        return self._schedule.select(self.alpha, self.beta, rng)

    def update(self, arms: IntArray, rewards: FloatArray) -> None:
        super().update(arms, rewards)
        if self._schedule is not None:
            self._schedule.mark_pulled(arms)

    def sample_actions(self, n: int, rng: np.random.Generator) -> IntArray:
        # Same distribution as n rounds of `select`, from far fewer Beta draws; the schedule of
        # the learning steps is left alone, so evaluating changes nothing.
        return sample_beta_argmax(self.alpha, self.beta, n, rng)
