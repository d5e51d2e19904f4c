"""The protocols a plugin implements, and the conventions every component shares.

Each is a :class:`typing.Protocol`: a plugin's class need not inherit from anything, it only has
to provide these members. Everything is batched: grasps come as a batch, policies hold the state
of R independent runs at once in arrays of shape (R, K).

Conventions (every length in metres, every angle in radians):

- **World frame.** Right-handed, z up. The table is the plane z = ``PlacedObject.table_z`` (0 in
  every built-in scene); the object rests on it, above it. Meshes in a
  :class:`~tslp_core.types.PlacedObject` are already in the world frame, and so are the grasps a
  sampler returns and the oracle receives.
- **Camera frame.** OpenCV's: x to the right of the image, y down it, z along the optical axis,
  away from the camera. ``Observation.camera_pose`` maps camera-frame points to the world frame
  (4x4); the built-in cameras look straight down at the table from about 0.8 m.
- **Pixels.** (u, v) = (column, row), with (0, 0) the centre of the top-left pixel;
  :meth:`~tslp_core.types.CameraIntrinsics.project` and ``deproject`` convert.
- **Depth.** ``Observation.depth`` is the z coordinate in the camera frame (not the ray length),
  float32, shape (height, width), 0 or NaN where the sensor lost the pixel. ``filled_depth`` has
  every pixel filled; ``table_depth`` is the table plane's depth at every pixel (fitted to the
  image border), so ``table_depth - filled_depth`` is the height above the table along the view.
- **Parallel-jaw grasps** (:class:`~tslp_core.types.ParallelJawGrasps`): ``center`` is the
  point midway between the jaws; ``axis`` is the unit vector along which the jaws close (its
  sign only names the jaws: jaw 0 starts at ``center - axis * opening / 2`` and moves along
  +axis); ``approach`` is the unit direction the hand moves in to reach the grasp, pointing from
  the hand towards the object (about -z for a grasp from above), perpendicular to ``axis``;
  ``opening`` is the jaw gap before closing. In image space (``ImageGrasps``) the angle is that of
  the jaw axis, (cos a, sin a) in (u, v), wrapped to [-pi/2, pi/2), and ``depth`` is the camera-z
  of the grasp centre.
- **Suction grasps** (:class:`~tslp_core.types.SuctionGrasps`): ``point`` on the surface, unit
  ``approach`` pointing from the cup into the surface.
- **Probabilities.** A prior's q and an oracle's p are float arrays in [0, 1], one per grasp, in
  the order of the batch.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from tslp_core.types import (
    BanditProblem,
    Contacts,
    FloatArray,
    Grasps,
    IntArray,
    Observation,
    ParallelJawGrasps,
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
class ParallelJawGripper(Gripper, Protocol):
    """A two-finger hand with the geometry and contact model that tslp's parallel-jaw components
    use: the antipodal sampler reads ``min_opening``, ``finger_radius`` and ``friction`` (where a
    gripper lacks them: 0, 0 and 0.5); the wrench oracle needs every member below.

    ``kind`` is ``"parallel-jaw"``. ``min_opening``/``max_opening``: the closest and widest the
    jaws can be. ``force_limit`` (N): the largest normal force one jaw pushes with.
    ``finger_radius``: half the side of a finger's square cross-section. ``finger_depth``: how far
    the fingertips reach beyond the grasp centre along the approach. ``friction``: the pads'
    Coulomb coefficient. ``soft_finger_radius``: radius of a pad's contact patch (its torsional
    friction).
    """

    min_opening: float
    force_limit: float
    finger_radius: float
    finger_depth: float
    friction: float
    soft_finger_radius: float

    def grasp_arrays(self, grasps: ParallelJawGrasps) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Checked (center, unit axis, unit approach, opening) arrays; InputError on grasps it
        cannot execute (another kind, wider than ``max_opening``, non-finite)."""

    def contacts(self, placed: PlacedObject, grasps: ParallelJawGrasps) -> Contacts:
        """Where both jaws first touch the object when they close (see :class:`Contacts`)."""

    def collides(self, placed: PlacedObject, grasps: ParallelJawGrasps) -> FloatArray:
        """(N,) bool: a finger hits the object or goes below the table on its way in."""

    def torsion_coefficient(self, friction: FloatArray | float) -> FloatArray:
        """Largest twisting moment about a contact normal per newton of normal force, at the
        given friction coefficient(s)."""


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


def missing_members(component: Any, protocol: type) -> list[str]:
    """The members of ``protocol`` (its attributes and methods, its bases' included) that
    ``component`` lacks, in declaration order: what an error message should name."""
    attributes: list[str] = []
    methods: list[str] = []
    for cls in reversed(protocol.__mro__):
        if cls is object or cls is Protocol or not getattr(cls, "_is_protocol", False):
            continue
        attributes += [name for name in getattr(cls, "__annotations__", {}) if not name.startswith("_")]
        methods += [name for name, value in vars(cls).items() if callable(value) and not name.startswith("_")]
    lacking = [name for name in attributes if not hasattr(component, name)]
    lacking += [name for name in methods if not callable(getattr(component, name, None))]
    return list(dict.fromkeys(lacking))
