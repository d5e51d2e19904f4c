"""One object pose, end to end: observe -> arms -> prior q -> truth p -> policies.

This is what ``tslp explore`` runs and what :func:`explore` offers to Python users. Every
component is looked up in the registry by the name the user gave, so a third-party sampler,
prior, oracle or gripper plugs in here without changes.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tslp_core.arms import build_world, sample_arm_sets
from tslp_core.bandit import EvaluationProtocol
from tslp_core.errors import InputError, PluginWarning, check_count
from tslp_core.experiment import (
    PAPER_POLICIES, BanditReport, PolicyOutcome, check_experiment_memory, check_policies, run_experiment,
)
from tslp_core.objects import ObjectModel
from tslp_core.plugins import Registry, get_registry
from tslp_core.scene import Camera, check_fits, place_object, render_depth
from tslp_core.physics import DEFAULT_WORLD, world_preset
from tslp_core.seeding import Stream, check_seed, seed_sequence
from tslp_core.sensor import DEFAULT_SENSOR, sensor_model
from tslp_core.types import Observation, PlacedObject
from tslp_core.world import load_object

DEFAULT_OBJECT = "random-urdfs/990"
"""The default object: a test-split object (never seen by the shipped GQ-CNN) in whose most
probable pose the network's prior is visibly imperfect (see the README)."""


def check_output_path(path: str | os.PathLike[str] | None) -> Path | None:
    """Fail before any work if a recording could not be written there."""
    if path is None:
        return None
    path = Path(path)
    folder = path.parent.resolve()
    if path.is_dir():
        raise InputError(f"cannot write {path}: it is a folder; give a file in it, such as {path / 'run.rrd'}")
    if path.suffix != ".rrd":
        raise InputError(f"cannot write {path}: a recording needs a file name ending in .rrd")
    if not folder.is_dir():
        raise InputError(f"cannot write {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"cannot write {path}: folder {folder} is not writable")
    existed = path.exists()
    try:  # some folders (/proc, read-only mounts) pass the checks above and refuse files
        with open(path, "ab"):
            pass
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    if not existed:
        path.unlink()
    return path


@dataclass(frozen=True)
class ExploreResult:
    """Everything ``explore`` produced."""

    model: ObjectModel
    placed: PlacedObject
    observation: Observation
    report: BanditReport
    recording: Path | None

    def outcome(self, policy: str) -> PolicyOutcome:
        return self.report.outcome(policy)

    def summary(self) -> dict[str, Any]:
        """What ``tslp explore --json`` prints: the summary every event hook receives (the
        object, pose and recording are in its ``config``)."""
        return self.report.summary()


def explore(
    object_ref: str = DEFAULT_OBJECT,
    *,
    pose: int = 0,
    sensor: str = DEFAULT_SENSOR,
    world: str = DEFAULT_WORLD,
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
    plugin_options: Mapping[str, Mapping[str, Any]] | None = None,
) -> ExploreResult:
    """Explore one object pose: sample ``n_sets`` x ``n_arms`` grasps, score them with the prior
    and the oracle, and run every policy ``n_runs`` times on each set.

    ``sensor`` names the depth camera's model (:data:`tslp_core.sensor.SENSORS`), ``world`` the
    physics of the truth (:data:`tslp_core.physics.WORLDS`). ``record`` is the path of a rerun
    recording (.rrd) that the logger plugin writes; None for none. ``plugin_options`` go to the
    event hooks (:func:`~tslp_core.experiment.run_experiment`), checked before any work.
    """
    registry = registry or get_registry()
    registry.resolve_options(plugin_options)
    seed = check_seed(seed)
    protocol = protocol or EvaluationProtocol()
    n_arms = check_count("arms", n_arms)
    n_sets = check_count("arm-sets", n_sets)
    n_runs = check_count("runs", n_runs)
    if n_arms < 2:
        raise InputError(f"arms must be at least 2 for a bandit, got {n_arms}")
    check_experiment_memory((n_sets, n_arms), n_runs, protocol, len(policies), workers=workers, history=True)
    recording = check_output_path(record)
    depth_sensor, physics = sensor_model(sensor), world_preset(world)
    oracle = physics.oracle_reference(oracle)
    components = build_world(gripper=gripper, sampler=sampler, prior=prior, oracle=oracle, registry=registry)
    check_policies(policies, registry)

    model = physics.apply(load_object(object_ref, registry, **(object_params or {})))
    placed = place_object(model, pose)
    camera = Camera()
    check_fits(placed, camera)
    observation = render_depth(placed, camera, sensor=depth_sensor, seed=seed_sequence(seed, Stream.RENDER))
    try:
        arm_sets = sample_arm_sets(
            observation, placed, components, n_sets=n_sets, n_arms=n_arms, seed=seed, progress=progress
        )
    except InputError as exc:
        raise InputError(f"{model.name} pose {pose}: {exc}; try fewer --arms or another --pose") from exc
    config = {
        "object": model.name,
        "pose": pose,
        "pose_probability": placed.pose_probability,
        "sensor": depth_sensor.name,
        "world": physics.name,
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
        config=config, registry=registry, keep_history=True, progress=progress, plugin_options=plugin_options,
    )
    if recording is not None and not recording.exists():
        warnings.warn(PluginWarning(
            f"no plugin wrote the recording {recording}: the recorder plugin (rerun) is not loaded; "
            "see `tslp plugins`"
        ), stacklevel=2)
        recording = None
    return ExploreResult(model, placed, observation, report, recording)
