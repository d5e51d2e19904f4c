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
* **Work is split into units** of (policy, batch of arm sets): all runs of one policy on every
  arm set of the batch, as one (R, K) array with a prior row per run (R = sets x runs, set-major).
  Ten runs on one arm set are too few to vectorise over; a batch of sets gets the engine's speed.
  The rewards come from streams keyed by (seed, arm set) and the policy's own draws from one
  stream keyed by (seed, policy name), so results are bit-identical whatever the number of
  processes and whatever order the units run in; they depend on how sets are batched, which each
  command fixes from its configuration alone (explore: all its sets; benchmark: one pose).
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from tslp_core.errors import InputError, PluginError, check_count
from tslp_core.features import check_features
from tslp_core.protocols import Policy
from tslp_core.seeding import Seed, Stream, generator, name_key
from tslp_core.specs import canonical_reference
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
    def n_evals(self) -> int:
        """How many evaluations: counted, not listed, so that a huge --steps is checked cheaply."""
        return self.steps // self.eval_every + 1

    @property
    def scale(self) -> float:
        """Factor that turns the sum of evaluation scores into a score out of 100."""
        return 100.0 / self.n_evals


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

    def runs(self, start: int, stop: int) -> RolloutResult:
        """The rollouts ``start:stop`` alone (one arm set's runs out of a batched unit)."""
        rows = slice(start, stop)
        return RolloutResult(
            policy=self.policy,
            eval_steps=self.eval_steps,
            curves=self.curves[rows],
            scores=self.scores[rows],
            posterior_means=self.posterior_means[rows],
            pulls=self.pulls[rows],
            history=None if self.history is None else self.history[:, rows],
        )

    def split(self, n_sets: int) -> list[RolloutResult]:
        """One result per arm set of a unit whose rows are ``n_sets`` equal, set-major blocks."""
        size = len(self.scores) // n_sets
        return [self.runs(i * size, (i + 1) * size) for i in range(n_sets)]


def rollout(
    policy: Policy,
    problem: BanditProblem,
    truth: FloatArray,
    protocol: EvaluationProtocol,
    *,
    policy_rng: np.random.Generator,
    reward_uniforms: FloatArray,
    name: str = "",
    keep_history: bool = False,
    who: str = "",
) -> RolloutResult:
    """Run the rollouts of ``policy`` at once under ``protocol``: one per row of ``truth`` (R, K).

    ``reward_uniforms`` (steps, R) decide the learning rewards: ``reward = u[t, r] < p[r, arm]``.
    Every array the policy returns is checked; a wrong one is a :class:`PluginError` naming
    ``who`` (the policy and its plugin) and the method, not a broadcasting error later.
    """
    truth = np.asarray(truth, dtype=float)
    n_runs = len(truth)
    steps = protocol.steps
    eval_at = set(protocol.eval_steps.tolist())
    n_evals = len(eval_at)
    rows = np.arange(n_runs)

    curves = np.empty((n_runs, n_evals))
    pulls = np.empty((n_runs, steps), dtype=np.int32)
    history = np.empty((n_evals, n_runs, problem.n_arms), dtype=np.float32) if keep_history else None

    who = who or f"policy {name!r}"
    n_arms = problem.n_arms
    policy.reset(problem, n_runs)
    e = 0
    for t in range(steps + 1):
        if t in eval_at:
            actions = _arm_indices(policy.sample_actions(protocol.eval_samples, policy_rng),
                                   (n_runs, protocol.eval_samples), n_arms, who, "sample_actions")
            curves[:, e] = truth[rows[:, None], actions].mean(axis=1)
            if history is not None:
                history[e] = _posterior(policy, n_runs, n_arms, who)
            e += 1
        if t == steps:
            break
        arms = _arm_indices(policy.select(policy_rng), (n_runs,), n_arms, who, "select")
        rewards = (reward_uniforms[t] < truth[rows, arms]).astype(float)
        policy.update(arms, rewards)
        pulls[:, t] = arms
    return RolloutResult(
        policy=name,
        eval_steps=protocol.eval_steps,
        curves=curves,
        scores=curves.sum(axis=1) * protocol.scale,
        posterior_means=_posterior(policy, n_runs, n_arms, who),
        pulls=pulls,
        history=history,
    )


def _arm_indices(values: Any, shape: tuple[int, ...], n_arms: int, who: str, method: str) -> IntArray:
    """``values`` as arm indices of ``shape``, or a PluginError saying what was wrong."""
    array = np.asarray(values)
    if array.shape != shape or not np.issubdtype(array.dtype, np.integer):
        raise PluginError(
            f"{who}: {method} returned {array.dtype} of shape {array.shape}; expected integer arm indices of "
            f"shape {shape}"
        )
    if array.size and (array.min() < 0 or array.max() >= n_arms):
        raise PluginError(f"{who}: {method} returned arm {int(array.max() if array.max() >= n_arms else array.min())}; "
                          f"arms are 0 to {n_arms - 1}")
    return array


def _posterior(policy: Policy, n_runs: int, n_arms: int, who: str) -> FloatArray:
    array = np.asarray(policy.posterior_mean(), dtype=float)
    if array.shape != (n_runs, n_arms):
        raise PluginError(f"{who}: posterior_mean returned shape {array.shape}; expected ({n_runs}, {n_arms})")
    return array


WHOLE_UNIT = 2**32
"""First element of a policy stream's key: an arm-set index no arm set has, since a policy's
draws span every arm set of its unit."""


@dataclass(frozen=True)
class RolloutUnit:
    """One unit of work: all runs of one policy (a reference like ``"tslp-5"`` or ``"ts:S=20"``)
    on a batch of arm sets with priors ``q`` and truths ``p`` of shape (n_sets, K) (or (K,) for
    one set). ``set_indices`` name the sets, which key their reward streams (default 0, 1, ...).
    ``features`` (n_sets, K, F) are the arms' grasp features, where known.
    """

    policy: str
    prior: FloatArray
    truth: FloatArray
    set_indices: tuple[int, ...] = ()
    features: FloatArray | None = None

    def __post_init__(self) -> None:
        prior, truth = np.atleast_2d(self.prior), np.atleast_2d(self.truth)
        if prior.shape != truth.shape or prior.ndim != 2:
            raise InputError(f"prior and truth must both have shape (n_sets, K), got {prior.shape} and {truth.shape}")
        indices = tuple(int(i) for i in self.set_indices) or tuple(range(len(prior)))
        if len(indices) != len(prior):
            raise InputError(f"{len(indices)} set indices for {len(prior)} arm sets")
        object.__setattr__(self, "prior", prior)
        object.__setattr__(self, "truth", truth)
        object.__setattr__(self, "set_indices", indices)
        object.__setattr__(self, "features", check_features(self.features, prior.shape, "rollout unit"))

    @property
    def n_sets(self) -> int:
        return len(self.prior)


def run_unit(
    unit: RolloutUnit,
    n_runs: int,
    protocol: EvaluationProtocol,
    seed: Seed,
    keep_history: bool = False,
) -> RolloutResult:
    """Run ``n_runs`` rollouts on every arm set of a unit, with its own child streams (see the
    module docstring). Rows of the result are set-major: ``result.split(unit.n_sets)`` per set."""
    from tslp_core.components import build_policy  # resolved in the worker process

    policy, spec = build_policy(unit.policy)
    prior = np.repeat(unit.prior, n_runs, axis=0)
    truth = np.repeat(unit.truth, n_runs, axis=0)
    uniforms = np.concatenate(
        [generator(seed, index, Stream.REWARDS).random((protocol.steps, n_runs)) for index in unit.set_indices], axis=1
    )
    features = None if unit.features is None else np.repeat(unit.features, n_runs, axis=0)
    problem = BanditProblem(prior=prior, truth=truth if spec.uses_truth else None, features=features)
    return rollout(
        policy,
        problem,
        truth,
        protocol,
        policy_rng=generator(seed, WHOLE_UNIT, Stream.POLICY, name_key(canonical_reference(unit.policy))),
        reward_uniforms=uniforms,
        name=unit.policy,
        keep_history=keep_history,
        who=f"policy {unit.policy!r} of plugin {spec.plugin!r}",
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
