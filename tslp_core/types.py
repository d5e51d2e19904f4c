"""Plain data shared by the core and every plugin.

Grasps come in batches (structure of arrays) rather than as lists of objects, because every
consumer (prior, oracle, logger) works on all K arms at once.
"""

from __future__ import annotations

import uuid
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import trimesh

FloatArray = np.ndarray
IntArray = np.ndarray


@dataclass(frozen=True)
class CameraIntrinsics:
    """A pinhole camera: focal lengths and principal point in pixels, image size."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    @classmethod
    def phoxi_s_half(cls) -> CameraIntrinsics:
        """The default camera: a Photoneo PhoXi S at half of its "small" mode (516x386)."""
        return cls(fx=552.5, fy=552.5, cx=255.5, cy=191.75, width=516, height=386)

    @property
    def matrix(self) -> FloatArray:
        """The 3x3 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def project(self, points: FloatArray) -> FloatArray:
        """Camera-frame points (N, 3) -> pixel coordinates (N, 2) as (u, v) = (column, row)."""
        points = np.asarray(points, dtype=float)
        z = points[:, 2]
        return np.stack([self.fx * points[:, 0] / z + self.cx, self.fy * points[:, 1] / z + self.cy], axis=1)

    def deproject(self, pixels: FloatArray, depths: FloatArray) -> FloatArray:
        """Pixels (N, 2) as (u, v) with depths (N,) in metres -> camera-frame points (N, 3)."""
        pixels = np.asarray(pixels, dtype=float)
        depths = np.asarray(depths, dtype=float)
        x = (pixels[:, 0] - self.cx) * depths / self.fx
        y = (pixels[:, 1] - self.cy) * depths / self.fy
        return np.stack([x, y, depths], axis=1)


@dataclass(frozen=True)
class Observation:
    """One depth image with the camera that took it.

    ``depth`` is float32 metres along the optical axis, shape (height, width), with 0 (or NaN)
    where the sensor lost the pixel; ``camera_pose`` is the 4x4 transform from camera frame to
    world frame (camera looks along its +z axis). Samplers and priors read :attr:`filled_depth`
    and :attr:`table_depth`, computed once per observation and shared.
    """

    depth: FloatArray
    intrinsics: CameraIntrinsics
    camera_pose: FloatArray

    @cached_property
    def filled_depth(self) -> FloatArray:
        """``depth`` (float64) with its lost pixels inpainted from their neighbours."""
        from tslp_core.depth import inpaint  # noqa: PLC0415 - depth imports this module

        return inpaint(self.depth)

    @cached_property
    def table_depth(self) -> FloatArray:
        """(H, W): the depth of the table plane at every pixel, fitted to the image's border."""
        from tslp_core.depth import table_depth  # noqa: PLC0415 - depth imports this module

        return table_depth(self.filled_depth)

    def deproject(self, pixels: FloatArray, depths: FloatArray) -> FloatArray:
        """Pixels (N, 2) and depths (N,) -> world-frame points (N, 3)."""
        cam = self.intrinsics.deproject(pixels, depths)
        return cam @ self.camera_pose[:3, :3].T + self.camera_pose[:3, 3]


@dataclass(frozen=True)
class ImageGrasps:
    """Parallel-jaw grasps in image space: centre pixel (u, v), jaw-axis angle (radians, in the
    image plane), grasp depth (metres from the camera) and jaw width in pixels."""

    center: FloatArray
    angle: FloatArray
    depth: FloatArray
    width: FloatArray

    def __len__(self) -> int:
        return len(self.angle)


@dataclass(frozen=True)
class ParallelJawGrasps:
    """A batch of N parallel-jaw grasps in the world frame.

    ``center`` (N, 3) is the point midway between the jaws, ``axis`` (N, 3) the unit vector along
    which the jaws close, ``approach`` (N, 3) the unit direction the hand moves in (towards the
    object), ``opening`` (N,) the jaw opening in metres before closing. ``image`` holds the same
    grasps in image space when they were sampled from a depth image.
    """

    center: FloatArray
    axis: FloatArray
    approach: FloatArray
    opening: FloatArray
    image: ImageGrasps | None = None

    kind: str = field(default="parallel-jaw", init=False)

    def __len__(self) -> int:
        return len(self.center)


@dataclass(frozen=True)
class Contacts:
    """Where the two jaws of N parallel-jaw grasps touch the object.

    ``points`` (N, 2, 3) are the contact points in the world frame and ``normals`` (N, 2, 3) the
    *outward* unit surface normals there (as the mesh stores them; the force a jaw can push with
    points along ``-normals``). Index 0 is the jaw that starts at ``center - axis * opening / 2``
    and closes along ``+axis``; index 1 starts at ``center + axis * opening / 2`` and closes along
    ``-axis``. ``valid`` (N,) is True when both jaws touch the object before meeting, neither
    starts inside it, and the contacts end up at least the gripper's minimum opening apart.
    Points and normals of invalid grasps are NaN.
    """

    points: FloatArray
    normals: FloatArray
    valid: FloatArray

    def __len__(self) -> int:
        return len(self.valid)


@dataclass(frozen=True)
class SuctionGrasps:
    """A batch of N suction grasps: contact ``point`` (N, 3) and unit ``approach`` (N, 3)."""

    point: FloatArray
    approach: FloatArray
    image_center: FloatArray | None = None
    image_depth: FloatArray | None = None

    kind: str = field(default="suction", init=False)

    def __len__(self) -> int:
        return len(self.point)


Grasps = ParallelJawGrasps | SuctionGrasps


@dataclass(frozen=True)
class PlacedObject:
    """An object resting on the table in one stable pose, in the world frame.

    The table is the plane z = ``table_z``; ``mesh`` is already transformed into the world.
    """

    name: str
    mesh: trimesh.Trimesh
    mass: float
    center_of_mass: FloatArray
    table_z: float = 0.0
    pose_index: int = 0
    pose_probability: float = 1.0
    metadata: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class BanditProblem:
    """What a policy may know about the K arms of its R runs: the prior ``q`` (R, K) and, only for
    policies that declare ``uses_truth``, the hidden success probabilities ``p`` (R, K).

    Each run has its own row, since the engine batches the runs of many arm sets into one array;
    runs on the same arm set have equal rows. ``features`` (R, K, F) describe each arm's grasp
    (:mod:`tslp_core.features`: centre, axis, opening of a parallel-jaw grasp) where the arms
    came with grasps, else None; a policy that needs them says so when they are missing.
    """

    prior: FloatArray
    truth: FloatArray | None = None
    features: FloatArray | None = None

    @property
    def n_arms(self) -> int:
        return self.prior.shape[-1]


@dataclass(frozen=True)
class ArmSet:
    """One sampled set of K arms with their prior ``q`` and truth ``p`` (both shape (K,)).

    ``grasps``, ``observation`` and ``placed`` are present when the arms come from a simulated
    scene, and None when they were given as arrays (``tslp bandit``). ``features`` (K, F) are the
    arms' grasp features (:func:`tslp_core.features.grasp_features`), or those of an arm file,
    or None.
    """

    index: int
    prior: FloatArray
    truth: FloatArray
    grasps: Grasps | None = None
    observation: Observation | None = None
    placed: PlacedObject | None = None
    features: FloatArray | None = None


@dataclass(frozen=True)
class ExperimentInfo:
    """What an event hook learns about the experiment it observes.

    ``experiment_id`` names the configuration: a rerun with the same command, seed and options
    has the same id (its numbers are the same too). ``run_id`` names this run: unique per run,
    drawn from the operating system (it never touches a number); name files and keep state per
    run after it, so that a rerun does not overwrite the first. ``command`` is the CLI command or
    API entry point ("bandit", "explore", "benchmark"), ``config`` the resolved options
    (JSON-serialisable), ``plugins`` maps plugin name to "distribution version". ``options`` holds
    every plugin option by plugin and name (``options["rerun"]["..."]``), given or default: they
    steer observers only, so they are not part of the configuration or its id.
    """

    experiment_id: str
    command: str
    seed: int
    config: dict[str, Any]
    plugins: dict[str, str]
    policies: tuple[str, ...]
    run_id: str = field(default_factory=lambda: uuid.uuid4().hex[:12])
    options: dict[str, dict[str, Any]] = field(default_factory=dict)
