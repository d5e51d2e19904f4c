"""One object pose, end to end: observe -> arms -> prior q -> truth p -> policies.

This is what ``tslp explore`` runs and what :func:`explore` offers to Python users. Every
component is looked up in the registry by the name the user gave, so a third-party sampler,
prior, oracle or gripper plugs in here without changes.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tslp_core.bandit import EvaluationProtocol
from tslp_core.components import build
from tslp_core.errors import InputError, PluginError, check_count
from tslp_core.experiment import PAPER_POLICIES, BanditReport, check_policies, run_experiment
from tslp_core.objects import ObjectModel
from tslp_core.plugins import Registry, get_registry
from tslp_core.progress import progress_bar
from tslp_core.protocols import Gripper, PriorModel, QualityOracle, Sampler
from tslp_core.scene import Camera, check_fits, place_object, render_depth
from tslp_core.seeding import Stream, check_seed, seed_sequence
from tslp_core.types import ArmSet, FloatArray, Observation, PlacedObject
from tslp_core.world import load_object

DEFAULT_OBJECT = "random-urdfs/990"
"""The default object: a test-split object (never seen by the shipped GQ-CNN) in whose most
probable pose the network's prior is visibly imperfect (see the README)."""


@dataclass(frozen=True)
class World:
    """The components of one simulated exploration."""

    gripper: Gripper
    sampler: Sampler
    prior: PriorModel
    oracle: QualityOracle


def build_world(
    *, gripper: str = "yumi", sampler: str = "antipodal", prior: str = "gqcnn", oracle: str = "wrench",
    registry: Registry | None = None,
) -> World:
    """Build the named components (references may carry parameters: ``antipodal:friction=0.4``)."""
    registry = registry or get_registry()
    hand = build("gripper", gripper, registry=registry)
    return World(
        gripper=hand,
        sampler=build("sampler", sampler, hand, registry=registry),
        prior=build("prior", prior, registry=registry),
        oracle=build("oracle", oracle, hand, registry=registry),
    )


def check_probabilities(values: Any, n: int, who: str) -> FloatArray:
    """A plugin's output must be n finite values in [0, 1]; say which plugin broke the rule."""
    array = np.asarray(values, dtype=float)
    if array.shape != (n,):
        raise PluginError(f"{who} returned shape {array.shape} for {n} grasps; expected ({n},)")
    if not np.all(np.isfinite(array) & (array >= 0) & (array <= 1)):
        raise PluginError(f"{who} returned values that are NaN or outside [0, 1]")
    return array


def sample_arm_sets(
    observation: Observation,
    placed: PlacedObject,
    world: World,
    *,
    n_sets: int,
    n_arms: int,
    seed: int,
    progress: bool = False,
) -> list[ArmSet]:
    """``n_sets`` independent sets of ``n_arms`` grasps with their prior q and truth p.

    Set i draws its grasps and its oracle perturbations from streams keyed by (seed, i), so a set
    does not change when more sets are asked for.
    """
    arm_sets = []
    with progress_bar(n_sets, "arm sets", enabled=progress) as bar:
        for index in range(n_sets):
            grasps = world.sampler.sample(observation, n_arms, seed=seed_sequence(seed, index, Stream.SAMPLER))
            prior = check_probabilities(world.prior.score(observation, grasps), n_arms, "prior model")
            truth = check_probabilities(
                world.oracle.quality(placed, grasps, seed=seed_sequence(seed, index, Stream.ORACLE)), n_arms, "oracle"
            )
            arm_sets.append(ArmSet(index, prior, truth, grasps=grasps, observation=observation, placed=placed))
            bar.update()
    return arm_sets


def check_output_path(path: str | os.PathLike[str] | None) -> Path | None:
    """Fail before any work if a recording could not be written there."""
    if path is None:
        return None
    path = Path(path)
    folder = path.parent.resolve()
    if path.is_dir() or path.suffix != ".rrd":
        raise InputError(f"cannot write {path}: a recording needs a file name ending in .rrd")
    if not folder.is_dir():
        raise InputError(f"cannot write {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"cannot write {path}: folder {folder} is not writable")
    return path


@dataclass(frozen=True)
class PolicyOutcome:
    """Where a policy ended up: the arm each rollout settled on (highest final posterior mean)
    and that arm's true p."""

    policy: str
    settled_truth: FloatArray  # (n_sets * runs,)
    modal_arm: int  # arm set 0's most frequent final choice
    modal_share: float  # in what share of set 0's runs
    modal_truth: float


@dataclass(frozen=True)
class ExploreResult:
    """Everything ``explore`` produced."""

    model: ObjectModel
    placed: PlacedObject
    observation: Observation
    report: BanditReport
    recording: Path | None

    def outcome(self, policy: str) -> PolicyOutcome:
        results = self.report.results[policy]
        settled = [s.truth[r.posterior_means.argmax(axis=1)] for s, r in zip(self.report.arm_sets, results)]
        first = results[0].posterior_means.argmax(axis=1)
        counts = np.bincount(first, minlength=len(self.report.arm_sets[0].truth))
        arm = int(counts.argmax())
        return PolicyOutcome(
            policy, np.concatenate(settled), arm, float(counts[arm] / len(first)),
            float(self.report.arm_sets[0].truth[arm]),
        )

    def summary(self) -> dict[str, Any]:
        summary = self.report.summary()
        for name, stats in summary["policies"].items():
            outcome = self.outcome(name)
            stats["settled_truth_mean"] = float(outcome.settled_truth.mean())
            stats["set0_arm"] = outcome.modal_arm
            stats["set0_arm_truth"] = outcome.modal_truth
            stats["set0_arm_share"] = outcome.modal_share
        summary["object"] = self.model.name
        summary["pose"] = self.placed.pose_index
        summary["pose_probability"] = self.placed.pose_probability
        summary["recording"] = None if self.recording is None else str(self.recording)
        return summary


def explore(
    object_ref: str = DEFAULT_OBJECT,
    *,
    pose: int = 0,
    gripper: str = "yumi",
    sampler: str = "antipodal",
    prior: str = "gqcnn",
    oracle: str = "wrench",
    policies: Sequence[str] = PAPER_POLICIES,
    n_arms: int = 100,
    n_sets: int = 10,
    n_runs: int = 10,
    protocol: EvaluationProtocol | None = None,
    seed: int = 0,
    record: str | os.PathLike[str] | None = None,
    workers: int = 1,
    progress: bool = False,
    object_params: dict[str, Any] | None = None,
    registry: Registry | None = None,
) -> ExploreResult:
    """Explore one object pose: sample ``n_sets`` x ``n_arms`` grasps, score them with the prior
    and the oracle, and run every policy ``n_runs`` times on each set.

    ``record`` is the path of a rerun recording (.rrd) that the logger plugin writes; None for none.
    """
    registry = registry or get_registry()
    seed = check_seed(seed)
    protocol = protocol or EvaluationProtocol()
    n_arms = check_count("arms", n_arms)
    n_sets = check_count("arm-sets", n_sets)
    n_runs = check_count("runs", n_runs)
    if n_arms < 2:
        raise InputError(f"arms must be at least 2 for a bandit, got {n_arms}")
    recording = check_output_path(record)
    world = build_world(gripper=gripper, sampler=sampler, prior=prior, oracle=oracle, registry=registry)
    check_policies(policies, registry)

    model = load_object(object_ref, registry, **(object_params or {}))
    placed = place_object(model, pose)
    camera = Camera()
    check_fits(placed, camera)
    observation = render_depth(placed, camera)
    try:
        arm_sets = sample_arm_sets(
            observation, placed, world, n_sets=n_sets, n_arms=n_arms, seed=seed, progress=progress
        )
    except InputError as exc:
        raise InputError(f"{model.name} pose {pose}: {exc}; try fewer --arms or another --pose") from exc
    config = {
        "object": model.name,
        "pose": pose,
        "gripper": gripper,
        "sampler": sampler,
        "prior": prior,
        "oracle": oracle,
        "arms": n_arms,
        "arm_sets": n_sets,
        "record": None if recording is None else str(recording),
    }
    report = run_experiment(
        arm_sets, policies, n_runs=n_runs, protocol=protocol, seed=seed, workers=workers, command="explore",
        config=config, registry=registry, keep_history=True, progress=progress,
    )
    return ExploreResult(model, placed, observation, report, recording)
