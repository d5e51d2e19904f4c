"""One experiment: arm sets x policies x runs, with the event hooks fired in lifecycle order.

This is the layer between the engine (:mod:`tslp_core.bandit`) and the commands: it checks the
policy names before any work starts, runs the units, tells the plugins what happened and builds
the summary that the CLI prints and loggers record.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tslp_core.bandit import EvaluationProtocol, RolloutResult, RolloutUnit, run_units
from tslp_core.components import build_policy
from tslp_core.errors import InputError, check_count
from tslp_core.memory import check_memory, result_bytes, rollout_bytes
from tslp_core.metrics import ScoreStats, prior_mismatch, score_stats
from tslp_core.plugins import Registry, get_registry
from tslp_core.progress import progress_bar
from tslp_core.seeding import check_seed
from tslp_core.types import ArmSet, BanditProblem, ExperimentInfo, FloatArray

PAPER_POLICIES = ("greedy", "ts-uniform", "tslp-5", "tslp-10", "tslp-50", "tslp-100", "oracle")
"""The policies of the paper's Table I, in its order: the default of every command."""


@dataclass(frozen=True)
class PolicyOutcome:
    """Where a policy ended up: the arm each rollout settled on (highest final posterior mean)
    and that arm's true p."""

    policy: str
    settled_truth: np.ndarray  # (n_sets * runs,)
    modal_arm: int  # arm set 0's most frequent final choice
    modal_share: float  # in what share of set 0's runs
    modal_truth: float


@dataclass(frozen=True)
class BanditReport:
    """Everything an experiment produced: per policy, one :class:`RolloutResult` per arm set."""

    experiment: ExperimentInfo
    arm_sets: list[ArmSet]
    results: dict[str, list[RolloutResult]]
    mismatch: np.ndarray

    def scores(self, policy: str) -> np.ndarray:
        """All episode scores of a policy, arm set after arm set: shape (n_sets * runs,)."""
        return np.concatenate([r.scores for r in self.results[policy]])

    def stats(self, policy: str) -> ScoreStats:
        return score_stats(self.scores(policy))

    def outcome(self, policy: str) -> PolicyOutcome:
        results = self.results[policy]
        settled = [s.truth[r.posterior_means.argmax(axis=1)] for s, r in zip(self.arm_sets, results)]
        first = results[0].posterior_means.argmax(axis=1)
        counts = np.bincount(first, minlength=len(self.arm_sets[0].truth))
        arm = int(counts.argmax())
        return PolicyOutcome(
            policy, np.concatenate(settled), arm, float(counts[arm] / len(first)), float(self.arm_sets[0].truth[arm]),
        )

    def mismatch_text(self) -> str:
        """M as a person reads it: the mean and how many arm sets it covers (M is undefined on a
        set whose q or p is constant)."""
        defined = self.mismatch[np.isfinite(self.mismatch)]
        n = len(self.mismatch)
        if not len(defined):
            return f"undefined (q or p is constant in every one of the {n} arm sets)"
        covers = f"mean over all {n} arm sets" if len(defined) == n else f"mean over the {len(defined)} of {n} arm sets where it is defined"
        return f"{defined.mean():.3f} ({covers})"

    def summary(self) -> dict[str, Any]:
        """JSON-serialisable summary: per policy its score statistics and where it settled, and
        the prior mismatch. Event hooks receive exactly this; ``--json`` prints it."""
        mismatch = self.mismatch[np.isfinite(self.mismatch)]
        return {
            "experiment_id": self.experiment.experiment_id,
            "seed": self.experiment.seed,
            "config": self.experiment.config,
            "n_arm_sets": len(self.arm_sets),
            "n_arms": int(self.arm_sets[0].prior.shape[0]),
            "prior_mismatch": {
                "mean": float(mismatch.mean()) if len(mismatch) else None,
                "per_set": [None if not np.isfinite(m) else float(m) for m in self.mismatch],
            },
            "policies": {name: self._policy_summary(name) for name in self.results},
        }

    def _policy_summary(self, policy: str) -> dict[str, Any]:
        """Score statistics, the mean true p of the arms the runs settled on, and arm set 0's
        most frequent final arm with its true p and share of runs."""
        outcome = self.outcome(policy)
        return {
            **self.stats(policy).as_dict(),
            "settled_truth_mean": float(outcome.settled_truth.mean()),
            "set0_arm": outcome.modal_arm,
            "set0_arm_truth": outcome.modal_truth,
            "set0_arm_share": outcome.modal_share,
        }


def experiment_id(command: str, seed: int, config: dict[str, Any]) -> str:
    """A stable id: the same command, seed and configuration give the same id."""
    blob = json.dumps({"command": command, "seed": seed, "config": config}, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:12]


def check_policies(policies: Sequence[str], registry: Registry, first: ArmSet | None = None) -> tuple[str, ...]:
    """Validate policy references before any work starts: unknown names list the choices, a bad
    parameter fails here rather than in a worker process, and, given the ``first`` arm set, each
    policy is reset on it, so that one refusing the problem (``tslp-kernel`` without grasp
    features, say) fails before the others have run."""
    if not policies:
        raise InputError("no policies given; name at least one (see 'tslp plugins')")
    duplicates = sorted({p for p in policies if list(policies).count(p) > 1})
    if duplicates:
        raise InputError(f"policy listed twice: {', '.join(duplicates)}")
    for reference in policies:
        policy, spec = build_policy(reference, registry)
        if first is not None:
            policy.reset(_one_run(first, spec.uses_truth), 1)
    return tuple(policies)


def _one_run(arm_set: ArmSet, uses_truth: bool) -> BanditProblem:
    """The bandit problem of one run on ``arm_set``, as the engine would pose it."""
    features = None if arm_set.features is None else np.asarray(arm_set.features, dtype=float)[None]
    truth = np.asarray(arm_set.truth, dtype=float)[None] if uses_truth else None
    return BanditProblem(prior=np.asarray(arm_set.prior, dtype=float)[None], truth=truth, features=features)


def check_experiment_memory(shape: tuple[int, int], n_runs: int, protocol: EvaluationProtocol, n_policies: int,
                            *, workers: int, history: bool) -> None:
    """Refuse before any work an experiment whose arrays would not fit in memory."""
    n_sets, n_arms = shape
    rows, evals = n_sets * n_runs, protocol.n_evals
    running = min(workers, n_policies) * rollout_bytes(rows, n_arms, protocol.steps, evals, protocol.eval_samples,
                                                       history=history)
    kept = n_policies * result_bytes(rows, n_arms, protocol.steps, evals, history=history)
    check_memory(
        running + kept,
        f"{n_policies} policies x {n_sets} arm sets x {n_runs} runs x K={n_arms} arms x {protocol.steps} steps "
        f"x {protocol.eval_samples} evaluation actions",
        "ask for fewer --arms, --runs, --steps or --eval-samples, or fewer --workers",
    )


def stacked_features(arm_sets: Sequence[ArmSet]) -> FloatArray | None:
    """The arm sets' features as one (n_sets, K, F) array, or None unless every set has them."""
    if any(s.features is None for s in arm_sets):
        return None
    shapes = {np.shape(s.features) for s in arm_sets}
    if len(shapes) != 1:
        raise InputError(f"arm sets carry features of different shapes {sorted(shapes)}; give every set (K, F)")
    return np.stack([s.features for s in arm_sets])


def run_experiment(
    arm_sets: Sequence[ArmSet],
    policies: Sequence[str],
    *,
    n_runs: int = 10,
    protocol: EvaluationProtocol | None = None,
    seed: int = 0,
    workers: int = 1,
    command: str = "bandit",
    config: dict[str, Any] | None = None,
    registry: Registry | None = None,
    keep_history: bool = False,
    progress: bool = False,
    plugin_options: Mapping[str, Mapping[str, Any]] | None = None,
) -> BanditReport:
    """Run every policy ``n_runs`` times on every arm set and fire the experiment's events.

    ``plugin_options`` (``{"plugin": {"name": value}}``) reach the event hooks as
    ``experiment.options`` (:meth:`~tslp_core.plugins.Registry.resolve_options`).
    """
    registry = registry or get_registry()
    options = registry.resolve_options(plugin_options)
    protocol = protocol or EvaluationProtocol()
    seed = check_seed(seed)
    n_runs = check_count("runs", n_runs)
    if not arm_sets:
        raise InputError("no arm sets to run on")
    policies = check_policies(policies, registry, arm_sets[0])
    config = {
        **(config or {}),
        "policies": list(policies),
        "runs": n_runs,
        "steps": protocol.steps,
        "eval_every": protocol.eval_every,
        "eval_samples": protocol.eval_samples,
    }
    info = ExperimentInfo(
        experiment_id=experiment_id(command, seed, config),
        command=command,
        seed=seed,
        config=config,
        plugins=registry.versions(),
        policies=policies,
        options=options,
    )
    registry.notify("tslp_experiment_started", experiment=info)
    for arm_set in arm_sets:
        registry.notify("tslp_arms_sampled", experiment=info, arm_set=arm_set)

    prior = np.stack([s.prior for s in arm_sets])
    truth = np.stack([s.truth for s in arm_sets])
    check_experiment_memory(prior.shape, n_runs, protocol, len(policies), workers=workers, history=keep_history)
    indices = tuple(s.index for s in arm_sets)
    features = stacked_features(arm_sets)
    units = [RolloutUnit(name, prior, truth, indices, features) for name in policies]
    with progress_bar(len(units), "policies", enabled=progress) as bar:
        flat = run_units(
            units, n_runs, protocol, seed, workers=workers, keep_history=keep_history, on_done=lambda _: bar.update()
        )
    results: dict[str, list[RolloutResult]] = {
        unit.policy: result.split(len(arm_sets)) for unit, result in zip(units, flat)
    }
    for i, arm_set in enumerate(arm_sets):
        for name in policies:
            registry.notify("tslp_policy_evaluated", experiment=info, arm_set=arm_set, policy=name,
                            result=results[name][i])

    mismatch = prior_mismatch(prior, truth)
    report = BanditReport(info, list(arm_sets), results, mismatch)
    registry.notify("tslp_experiment_finished", experiment=info, summary=report.summary())
    return report
