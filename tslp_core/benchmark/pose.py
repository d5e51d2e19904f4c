"""One pose of a benchmark, start to finish: scene, arm sets (from the cache when there), every
policy's runs, and the numbers the result tables keep.

This is the unit of work every backend runs, in whatever process it lands in, so it takes only
picklable arguments and returns plain arrays. A pose the paper would skip (the sampler cannot
find K arms, or no arm has p > 0) comes back *skipped*; one where a plugin fails (a prior that
returns NaN, say) comes back *failed* with the plugin's name; neither stops the benchmark.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from tslp_core.arms import SampledArms, process_world, sample_arms, score_prior
from tslp_core.bandit import RolloutUnit, run_unit
from tslp_core.benchmark.armcache import ArmCache, entry_key
from tslp_core.benchmark.config import BenchmarkConfig
from tslp_core.features import grasp_features
from tslp_core.errors import InputError, PluginError
from tslp_core.metrics import prior_mismatch
from tslp_core.scene import Camera, place_object, render_depth
from tslp_core.seeding import Stream, seed_sequence
from tslp_core.sensor import sensor_model
from tslp_core.sweep import PoseTask, pose_seed
from tslp_core.world import load_object

DONE, SKIPPED, FAILED = "done", "skipped", "failed"


@dataclass(frozen=True)
class PolicyRuns:
    """Every run of one policy on one pose, set-major (row = set x runs + run)."""

    scores: np.ndarray  # (sets x runs,)
    curves: np.ndarray  # (sets x runs, evaluations) float32: mean true p of each evaluation
    settled_p: np.ndarray  # (sets x runs,): true p of the arm with the highest final estimate


@dataclass(frozen=True)
class PoseOutcome:
    """What one pose produced; ``policies`` and the per-set arrays are empty unless done."""

    task: PoseTask
    status: str
    reason: str = ""
    seconds: float = 0.0
    mismatch: np.ndarray = field(default_factory=lambda: np.empty(0))  # (sets,) M of each arm set
    best_p: np.ndarray = field(default_factory=lambda: np.empty(0))  # (sets,) the best arm's p
    greedy_p: np.ndarray = field(default_factory=lambda: np.empty(0))  # (sets,) p of greedy's arm(s)
    mean_q: np.ndarray = field(default_factory=lambda: np.empty(0))
    mean_p: np.ndarray = field(default_factory=lambda: np.empty(0))
    prior: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))  # (sets, K) q of every arm
    truth: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))  # (sets, K) p of every arm
    policies: dict[str, PolicyRuns] = field(default_factory=dict)

    @property
    def pose_mismatch(self) -> float:
        """M of the pose: the mean over its arm sets where defined (NaN where q or p is constant)."""
        finite = self.mismatch[np.isfinite(self.mismatch)]
        return float(finite.mean()) if finite.size else float("nan")


@contextlib.contextmanager
def _one_torch_thread() -> Iterator[None]:
    """A prior on torch runs single-threaded here, so that its q is bit-identical in the main
    process and in pool or Ray workers (which each get one core)."""
    torch = sys.modules.get("torch")
    if torch is None:
        yield
        return
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)


def run_pose(task: PoseTask, config: BenchmarkConfig, cache_dir: str | None) -> PoseOutcome:
    """Run one pose; every error a plugin raises becomes a failed outcome that names it."""
    start = time.perf_counter()
    world = process_world(config.gripper, config.sampler, config.prior, config.oracle_reference)
    stage = "scene"
    try:
        placed = place_object(config.physics.apply(load_object(task.object_id)), task.pose_index)
        render_seed = seed_sequence(pose_seed(config.seed, task), Stream.RENDER)
        observation = render_depth(placed, Camera(), sensor=config.sensor, seed=render_seed)
        cache = ArmCache(cache_dir) if cache_dir else None
        arms_key = _arms_key(config, task, placed)
        stage = world.label("sampler")
        sets = _cached_arms(cache, arms_key, observation, placed, world, config, task)
        stage = world.label("prior")
        priors = _cached_prior(cache, arms_key, observation, sets, world, config)
        truth = np.stack([s.truth for s in sets])
        if not (truth > 0).any():
            return _skipped(task, f"no arm of its {config.arm_sets} x {config.arms} has p > 0", start)
        prior = np.stack(priors)
        stage = "policies"
        features = np.stack([grasp_features(s.grasps) for s in sets])
        policies = {name: _policy_runs(name, prior, truth, features, config, task) for name in config.policies}
    except InputError as exc:
        if stage == world.label("sampler"):  # the sampler found fewer than K grasps
            return _skipped(task, f"{stage}: {exc}", start)
        return PoseOutcome(task, FAILED, f"{stage}: {exc}", time.perf_counter() - start)
    except PluginError as exc:  # its message names the plugin
        return PoseOutcome(task, FAILED, str(exc), time.perf_counter() - start)
    except Exception as exc:  # a plugin's fault must not end an overnight run: report it by name
        message = " ".join(str(exc).split())
        return PoseOutcome(task, FAILED, f"{stage}: {type(exc).__name__}: {message}", time.perf_counter() - start)
    return PoseOutcome(
        task,
        DONE,
        seconds=time.perf_counter() - start,
        mismatch=prior_mismatch(prior, truth),
        best_p=truth.max(axis=1),
        greedy_p=np.array([row_p[row_q == row_q.max()].mean() for row_q, row_p in zip(prior, truth)]),
        mean_q=prior.mean(axis=1),
        mean_p=truth.mean(axis=1),
        prior=prior,
        truth=truth,
        policies=policies,
    )


def _skipped(task: PoseTask, reason: str, start: float) -> PoseOutcome:
    return PoseOutcome(task, SKIPPED, reason, time.perf_counter() - start)


def _arms_key(config: BenchmarkConfig, task: PoseTask, placed) -> str:
    """Everything that decides a pose's grasps and p: the placed mesh itself (so an edited mesh
    file is a new entry) with its mass and centre of mass, the camera and its sensor model, the
    components (the oracle with the world's parameters) with their versions, the counts and seed."""
    return entry_key(
        object=task.object_id,
        pose=task.pose_index,
        vertices=np.asarray(placed.mesh.vertices),
        faces=np.asarray(placed.mesh.faces),
        mass=placed.mass,
        center_of_mass=np.asarray(placed.center_of_mass),
        camera=repr(Camera()),
        sensor=sensor_model(config.sensor).describe(),
        gripper=config.gripper,
        sampler=config.sampler,
        oracle=config.oracle_reference,
        versions={k: config.versions.get(k) for k in ("gripper", "sampler", "oracle")},
        arm_sets=config.arm_sets,
        arms=config.arms,
        seed=config.seed,
    )


def _cached_arms(cache, key, observation, placed, world, config, task) -> list[SampledArms]:
    sets = cache.load_arms(key) if cache else None
    if sets is None:
        sets = sample_arms(
            observation, placed, world, n_sets=config.arm_sets, n_arms=config.arms, seed=pose_seed(config.seed, task)
        )
        if cache:
            cache.save_arms(key, sets)
    return sets


def _cached_prior(cache, arms_key, observation, sets, world, config) -> list[np.ndarray]:
    key = entry_key(arms=arms_key, prior=config.prior, version=config.versions.get("prior"))
    priors = cache.load_prior(key) if cache else None
    if priors is None:
        with _one_torch_thread():
            priors = score_prior(observation, sets, world)
        if cache:
            cache.save_prior(key, priors)
    return priors


def _policy_runs(name: str, prior: np.ndarray, truth: np.ndarray, features: np.ndarray, config: BenchmarkConfig,
                 task: PoseTask) -> PolicyRuns:
    result = run_unit(RolloutUnit(name, prior, truth, features=features), config.runs, config.protocol,
                      pose_seed(config.seed, task))
    rows = np.arange(len(result.scores))
    settled = truth[rows // config.runs, result.posterior_means.argmax(axis=1)]  # rows are set-major
    return PolicyRuns(result.scores, result.curves.astype(np.float32), settled)
