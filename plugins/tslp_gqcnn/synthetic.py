"""A world of boxes, analytic and torch-free, for testing and benchmarking the GQ-CNN pipeline
without the mesh renderer and the wrench oracle: the depth image of one box on the table seen
from the overhead camera, and top-down grasps on it with a closed-form quality.

The quality is what a parallel jaw of opening ``opening`` needs on a box: the grasp centre over
the box top, the box's extent along the jaw axis (plus twice the centre's offset along it) inside
the open jaws, and the fingertips below the top face. It is a function of what the crop shows,
so a network can learn it; it is not a physical grasp metric.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tslp_core.scene import Camera
from tslp_core.types import CameraIntrinsics, FloatArray, ImageGrasps, Observation


@dataclass(frozen=True)
class Box:
    """A box on the table: footprint centre (x, y) and size (a, b) in metres, yaw in radians
    (about world z), ``height`` metres."""

    center: tuple[float, float]
    size: tuple[float, float]
    yaw: float
    height: float


def random_box(rng: np.random.Generator) -> Box:
    """Sides 1.5-7 cm, height 2-6 cm, within 5 cm of the point under the camera."""
    return Box(
        center=(float(rng.uniform(-0.05, 0.05)), float(rng.uniform(-0.05, 0.05))),
        size=(float(rng.uniform(0.015, 0.07)), float(rng.uniform(0.015, 0.07))),
        yaw=float(rng.uniform(-np.pi, np.pi)),
        height=float(rng.uniform(0.02, 0.06)),
    )


def box_observation(box: Box, intrinsics: CameraIntrinsics | None = None, height: float = 0.8) -> Observation:
    """The depth image of ``box``: a pixel sees the top face where its ray meets the top face
    inside the footprint, and the table elsewhere (the side walls are not drawn)."""
    intr = intrinsics or CameraIntrinsics.phoxi_s_half()
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    top = height - box.height
    x = (u - intr.cx) / intr.fx * top
    y = -(v - intr.cy) / intr.fy * top
    inside = _in_footprint(box, x, y)
    depth = np.where(inside, top, height).astype(np.float32)
    return Observation(depth=depth, intrinsics=intr, camera_pose=Camera(height=height).pose)


def box_grasps(
    box: Box, observation: Observation, n: int, rng: np.random.Generator, *, opening: float = 0.05
) -> tuple[ImageGrasps, FloatArray]:
    """``n`` random top-down grasps near ``box`` and their quality p (n,) in [0.02, 0.97]."""
    intr = observation.intrinsics
    height = float(observation.camera_pose[2, 3])
    top = height - box.height
    local = rng.uniform(-0.6, 0.6, (n, 2)) * np.asarray(box.size)
    c, s = np.cos(box.yaw), np.sin(box.yaw)
    world = np.asarray(box.center) + local @ np.array([[c, s], [-s, c]])
    depth = top + rng.uniform(-0.01, 0.03, n)
    angle = rng.uniform(-np.pi / 2, np.pi / 2, n)
    center = np.stack([world[:, 0] / depth * intr.fx + intr.cx, -world[:, 1] / depth * intr.fy + intr.cy], axis=1)

    # The image axis (cos a, sin a) is the world direction (cos a, -sin a): camera y is world -y.
    relative = -angle - box.yaw
    extent = box.size[0] * np.abs(np.cos(relative)) + box.size[1] * np.abs(np.sin(relative))
    along = np.abs(local[:, 0] * np.cos(relative) + local[:, 1] * np.sin(relative))
    fits = np.clip((opening - extent - 2 * along) / 0.01, 0.0, 1.0)
    over = _in_footprint(box, world[:, 0], world[:, 1])
    below_top = depth >= top + 0.003
    p = 0.02 + 0.95 * fits * over * below_top
    width = np.full(n, opening * intr.fx / height)
    return ImageGrasps(center=center, angle=angle, depth=depth, width=width), p


def _in_footprint(box: Box, x: FloatArray, y: FloatArray) -> np.ndarray:
    dx, dy = x - box.center[0], y - box.center[1]
    c, s = np.cos(box.yaw), np.sin(box.yaw)
    return (np.abs(c * dx + s * dy) <= box.size[0] / 2) & (np.abs(-s * dx + c * dy) <= box.size[1] / 2)
