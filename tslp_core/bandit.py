"""The vectorised rollout engine and the paper's evaluation protocol.

One *rollout* is one policy learning on one K-armed problem for ``steps`` pulls. The engine runs
R rollouts of one policy at once: the policy keeps (R, K) state arrays, and a learning step is a
handful of array operations, with no Python loop over runs or arms.

Choices that make the comparison between policies fair and low-variance:

* **Evaluation scores use the true p of the chosen actions**, not sampled Bernoulli outcomes. At
  each evaluation the policy draws ``eval_samples`` actions without learning, and the score is the
  mean p of those actions: the expected reward of what the policy would do, so the only noise
  left is the policy's own action sampling.
* **Learning rewards are common random numbers.** Rewards come from uniforms u[t, r] that depend
  only on (seed, arm set, step, run): reward = u[t, r] < p[arm]. Every policy on the same arm set
  sees the same u, so two policies that pull the same arm get the same reward.
* **Work is split into units** of (arm set, policy), all R runs of one policy on one arm set. A
  unit's streams are derived from (seed, arm set) for the rewards and (seed, arm set, policy name)
  for the policy's own draws, so results are bit-identical whatever the number of processes and
  whatever order the units run in.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from tslp_core.errors import check_count
from tslp_core.protocols import Policy
from tslp_core.seeding import Seed, Stream, generator, name_key
from tslp_core.types import BanditProblem, FloatArray, IntArray


@dataclass(frozen=True)
class EvaluationProtocol:
    """How long to learn and how to score: the paper uses 500 steps, evaluations every 10 steps
    from step 0 (51 in all), 100 actions per evaluation."""

    steps: int = 500
    eval_every: int = 10
    eval_samples: int = 100

    def __post_init__(self) -> None:
        for name in ("steps", "eval_every", "eval_samples"):
            check_count(name.replace("_", "-"), getattr(self, name))

    @property
    def eval_steps(self) -> IntArray:
        """The learning steps after which the policy is evaluated: 0, eval_every, ..., <= steps."""
        return np.arange(0, self.steps + 1, self.eval_every)

    @property
    def scale(self) -> float:
        """Factor that turns the sum of evaluation scores into a score out of 100."""
        return 100.0 / len(self.eval_steps)


@dataclass(frozen=True)
class RolloutResult:
    """R rollouts of one policy on one arm set.

    ``curves`` (R, E): mean true p of the evaluation actions at each of the E evaluation steps;
    ``scores`` (R,): the episode score, sum of ``curves`` x 100/E; ``posterior_means`` (R, K): the
    policy's estimates after the last step; ``pulls`` (R, steps): the arm pulled at every step;
    ``history`` (E, R, K) float32: the posterior means at every evaluation, if requested.
    """

    policy: str
    eval_steps: IntArray
    curves: FloatArray
    scores: FloatArray
    posterior_means: FloatArray
    pulls: IntArray
    history: FloatArray | None = None


def rollout(
    policy: Policy,
    problem: BanditProblem,
    truth: FloatArray,
    n_runs: int,
    protocol: EvaluationProtocol,
    *,
    policy_rng: np.random.Generator,
    reward_rng: np.random.Generator,
    name: str = "",
    keep_history: bool = False,
) -> RolloutResult:
    """Run ``n_runs`` rollouts of ``policy`` at once under ``protocol``."""
    truth = np.asarray(truth, dtype=float)
    steps = protocol.steps
    eval_at = set(protocol.eval_steps.tolist())
    n_evals = len(eval_at)
    rows = np.arange(n_runs)

    uniforms = reward_rng.random((steps, n_runs))
    curves = np.empty((n_runs, n_evals))
    pulls = np.empty((n_runs, steps), dtype=np.int32)
    history = np.empty((n_evals, n_runs, problem.n_arms), dtype=np.float32) if keep_history else None

    policy.reset(problem, n_runs)
    e = 0
    for t in range(steps + 1):
        if t in eval_at:
            actions = policy.sample_actions(protocol.eval_samples, policy_rng)
            curves[:, e] = truth[actions].mean(axis=1)
            if history is not None:
                history[e] = policy.posterior_mean()
            e += 1
        if t == steps:
            break
        arms = policy.select(policy_rng)
        rewards = (uniforms[t] < truth[arms]).astype(float)
        policy.update(arms, rewards)
        pulls[:, t] = arms
    return RolloutResult(
        policy=name,
        eval_steps=protocol.eval_steps,
        curves=curves,
        scores=curves.sum(axis=1) * protocol.scale,
        posterior_means=np.asarray(policy.posterior_mean(), dtype=float)[rows],
        pulls=pulls,
        history=history,
    )


@dataclass(frozen=True)
class RolloutUnit:
    """One unit of work: all runs of one policy (a reference like ``"tslp-5"`` or ``"ts:S=20"``)
    on one arm set with prior ``q`` and truth ``p``."""

    set_index: int
    policy: str
    prior: FloatArray
    truth: FloatArray


def run_unit(
    unit: RolloutUnit,
    n_runs: int,
    protocol: EvaluationProtocol,
    seed: Seed,
    keep_history: bool = False,
) -> RolloutResult:
    """Run one unit with its own child streams (see the module docstring)."""
    from tslp_core.components import build_policy  # resolved in the worker process

    policy, spec = build_policy(unit.policy)
    problem = BanditProblem(prior=unit.prior, truth=unit.truth if spec.uses_truth else None)
    return rollout(
        policy,
        problem,
        unit.truth,
        n_runs,
        protocol,
        policy_rng=generator(seed, unit.set_index, Stream.POLICY, name_key(unit.policy)),
        reward_rng=generator(seed, unit.set_index, Stream.REWARDS),
        name=unit.policy,
        keep_history=keep_history,
    )


def _run_unit_args(args: tuple) -> RolloutResult:
    return run_unit(*args)


def run_units(
    units: Sequence[RolloutUnit],
    n_runs: int,
    protocol: EvaluationProtocol,
    seed: Seed,
    *,
    workers: int = 1,
    keep_history: bool = False,
    on_done: Callable[[RolloutResult], None] | None = None,
) -> list[RolloutResult]:
    """Run every unit, in this process (``workers=1``) or in a pool; results in ``units`` order.

    ``on_done`` is called after each unit (for a progress bar).
    """
    workers = check_count("workers", workers)
    jobs = [(unit, n_runs, protocol, seed, keep_history) for unit in units]
    if workers == 1 or len(jobs) <= 1:
        results = map(_run_unit_args, jobs)
        return [_notify(result, on_done) for result in results]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return [_notify(result, on_done) for result in pool.map(_run_unit_args, jobs)]


def _notify(result: RolloutResult, on_done: Callable[[RolloutResult], None] | None) -> RolloutResult:
    if on_done is not None:
        on_done(result)
    return result
