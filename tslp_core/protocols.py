"""The five protocols a plugin implements.

Each is a :class:`typing.Protocol`: a plugin's class need not inherit from anything, it only has
to provide these methods. Everything is batched: grasps come as a batch, policies hold the state
of R independent runs at once in arrays of shape (R, K).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from tslp_core.types import (
    BanditProblem,
    FloatArray,
    Grasps,
    IntArray,
    Observation,
    PlacedObject,
)


@runtime_checkable
class Gripper(Protocol):
    """The hand: its geometry and its contact model.

    Attributes every gripper sets: ``name``, ``kind`` (the grasp kind it executes, for example
    ``"parallel-jaw"`` or ``"suction"``), ``max_opening`` in metres (0 for suction).
    """

    name: str
    kind: str
    max_opening: float


@runtime_checkable
class Sampler(Protocol):
    """Proposes grasps for a gripper from one observation.

    ``sample`` returns exactly ``n`` distinct grasps or raises :class:`tslp_core.errors.InputError`
    saying how many it found; the same ``seed`` gives the same grasps.
    """

    def sample(self, observation: Observation, n: int, *, seed: int | np.random.SeedSequence) -> Grasps: ...


@runtime_checkable
class PriorModel(Protocol):
    """Scores a batch of grasps on an observation with P(success), in one call.

    ``score`` returns an array of shape (N,) with values in [0, 1].
    """

    def score(self, observation: Observation, grasps: Grasps) -> FloatArray: ...


@runtime_checkable
class QualityOracle(Protocol):
    """The hidden truth: the success probability p of each grasp on a known object pose.

    Simulation only. ``quality`` returns an array of shape (N,) in [0, 1]; the same seed gives the
    same values.
    """

    def quality(
        self, placed: PlacedObject, grasps: Grasps, *, seed: int | np.random.SeedSequence
    ) -> FloatArray: ...


@runtime_checkable
class Policy(Protocol):
    """A bandit policy run on R independent copies of one K-armed problem at once.

    The engine calls ``reset`` once, then alternates ``select`` and ``update`` for every learning
    step, and calls ``sample_actions`` at every evaluation (which must not change the state).
    All randomness comes from the ``rng`` passed in, never from global state.
    """

    def reset(self, problem: BanditProblem, n_runs: int) -> None:
        """Start R = ``n_runs`` fresh runs on ``problem``, whose arrays have one row per run."""

    def select(self, rng: np.random.Generator) -> IntArray:
        """The arm to pull in each run: int array of shape (R,)."""

    def update(self, arms: IntArray, rewards: FloatArray) -> None:
        """Learn from the reward (0 or 1) that pulling ``arms[r]`` gave in run r."""

    def sample_actions(self, n: int, rng: np.random.Generator) -> IntArray:
        """``n`` actions per run from the current policy without learning: shape (R, n)."""

    def posterior_mean(self) -> FloatArray:
        """The policy's current estimate of every arm's success probability: shape (R, K)."""
