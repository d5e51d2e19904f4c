"""From one observation to arm sets: the grasps a sampler proposes, their prior q and truth p.

Sampling and the oracle (grasps, p) are one step and scoring with the prior (q) another, so that
a caller can keep the first and redo only the second when the prior changes (the benchmark's
cache does). Every plugin output is checked here, and a bad one is blamed on the plugin by name.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from tslp_core.components import resolve
from tslp_core.errors import PluginError
from tslp_core.features import grasp_features
from tslp_core.plugins import Registry, get_registry
from tslp_core.progress import progress_bar
from tslp_core.protocols import Gripper, PriorModel, QualityOracle, Sampler
from tslp_core.seeding import Seed, Stream, seed_sequence
from tslp_core.types import ArmSet, FloatArray, Grasps, Observation, PlacedObject


@dataclass(frozen=True)
class World:
    """The components of one simulated exploration, with the references they were built from
    (``names["prior"]`` is ``"gqcnn"`` or ``"gqcnn:model_path=my.pt"``), for error messages."""

    gripper: Gripper
    sampler: Sampler
    prior: PriorModel
    oracle: QualityOracle
    names: dict[str, str] = field(default_factory=dict)
    plugins: dict[str, str] = field(default_factory=dict)  # kind -> the plugin that registered it

    def label(self, kind: str) -> str:
        """``prior 'gqcnn' of plugin 'gqcnn'``: how messages name the component of ``kind``."""
        name, plugin = self.names.get(kind), self.plugins.get(kind)
        if not name:
            return f"{kind} plugin"
        return f"{kind} {name!r} of plugin {plugin!r}" if plugin else f"{kind} {name!r}"


def build_world(
    *, gripper: str = "yumi", sampler: str = "antipodal", prior: str = "gqcnn", oracle: str = "wrench",
    registry: Registry | None = None,
) -> World:
    """Build the named components (references may carry parameters: ``antipodal:friction=0.4``)."""
    registry = registry or get_registry()
    names = {"gripper": gripper, "sampler": sampler, "prior": prior, "oracle": oracle}
    resolved = {kind: resolve(kind, reference, registry) for kind, reference in names.items()}

    def make(kind: str, *args: Any) -> Any:
        spec, params = resolved[kind]
        return spec.build(*args, **params)

    hand = make("gripper")
    return World(
        gripper=hand,
        sampler=make("sampler", hand),
        prior=make("prior"),
        oracle=make("oracle", hand),
        names=names,
        plugins={kind: spec.plugin for kind, (spec, _) in resolved.items()},
    )


@lru_cache(maxsize=4)
def process_world(gripper: str, sampler: str, prior: str, oracle: str) -> World:
    """:func:`build_world` from the process-wide registry, built once per process: sweeps over
    many poses (in pool or Ray workers) reuse the loaded network and gripper."""
    return build_world(gripper=gripper, sampler=sampler, prior=prior, oracle=oracle)


def check_probabilities(values: Any, n: int, who: str) -> FloatArray:
    """A plugin's output must be n finite values in [0, 1]; say which plugin broke the rule."""
    array = np.asarray(values, dtype=float)
    if array.shape != (n,):
        raise PluginError(f"{who} returned shape {array.shape} for {n} grasps; expected ({n},)")
    nan = np.isnan(array)
    outside = ~nan & ~((array >= 0) & (array <= 1))
    if nan.any() or outside.any():
        raise PluginError(
            f"{who} returned NaN for {int(nan.sum())} and values outside [0, 1] for {int(outside.sum())} of {n} grasps"
        )
    return array


@dataclass(frozen=True)
class SampledArms:
    """One arm set before the prior has seen it: its grasps and their truth p (K,)."""

    index: int
    grasps: Grasps
    truth: FloatArray


def sample_arms(
    observation: Observation, placed: PlacedObject, world: World, *, n_sets: int, n_arms: int, seed: Seed,
    progress: bool = False,
) -> list[SampledArms]:
    """``n_sets`` independent sets of ``n_arms`` grasps with their truth p.

    Set i draws its grasps and its oracle perturbations from streams keyed by (seed, i), so a set
    does not change when more sets are asked for. A sampler that cannot find ``n_arms`` grasps
    raises :class:`~tslp_core.errors.InputError`.
    """
    sets = []
    with progress_bar(n_sets, "arm sets", enabled=progress) as bar:
        for index in range(n_sets):
            grasps = world.sampler.sample(observation, n_arms, seed=seed_sequence(seed, index, Stream.SAMPLER))
            if len(grasps) != n_arms:
                raise PluginError(f"{world.label('sampler')} returned {len(grasps)} grasps; {n_arms} were asked for")
            quality = world.oracle.quality(placed, grasps, seed=seed_sequence(seed, index, Stream.ORACLE))
            sets.append(SampledArms(index, grasps, check_probabilities(quality, n_arms, world.label("oracle"))))
            bar.update()
    return sets


def score_prior(observation: Observation, sets: Sequence[SampledArms], world: World) -> list[FloatArray]:
    """The prior q of every arm of every set, checked."""
    return [
        check_probabilities(world.prior.score(observation, s.grasps), len(s.truth), world.label("prior")) for s in sets
    ]


def arm_sets_from(
    sets: Sequence[SampledArms], priors: Sequence[FloatArray], observation: Observation, placed: PlacedObject
) -> list[ArmSet]:
    """Sampled sets and their priors as the :class:`ArmSet` records experiments run on."""
    return [
        ArmSet(s.index, q, s.truth, grasps=s.grasps, observation=observation, placed=placed,
               features=grasp_features(s.grasps))
        for s, q in zip(sets, priors)
    ]


def sample_arm_sets(
    observation: Observation, placed: PlacedObject, world: World, *, n_sets: int, n_arms: int, seed: Seed,
    progress: bool = False,
) -> list[ArmSet]:
    """:func:`sample_arms` then :func:`score_prior`: complete arm sets."""
    sets = sample_arms(observation, placed, world, n_sets=n_sets, n_arms=n_arms, seed=seed, progress=progress)
    return arm_sets_from(sets, score_prior(observation, sets, world), observation, placed)
