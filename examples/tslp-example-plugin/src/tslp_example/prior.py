"""A hand-made prior: grasps near the middle of the object's silhouette tend to hold."""

import numpy as np

from tslp_core.errors import InputError

OBJECT_HEIGHT = 0.005
"""Pixels standing this many metres above the table plane belong to the object."""


class CentrePrior:
    """q = exp(-d^2 / (2 w^2)) for a grasp whose centre lies d pixels from the centroid of the
    object's pixels, w the silhouette's own spread times ``width``.

    It reads the depth image the documented way (``filled_depth``, ``table_depth``) and scores
    every grasp of the batch in one vectorised expression.

    :param width: the Gaussian's width as a multiple of the silhouette's spread (> 0)
    """

    def __init__(self, width: float = 1.0) -> None:
        if not np.isfinite(width) or width <= 0:
            raise InputError(f"centre prior: width must be a positive number, got {width}")
        self.width = float(width)

    def score(self, observation, grasps):
        if getattr(grasps, "kind", None) != "parallel-jaw":
            raise InputError(f"the centre prior scores parallel-jaw grasps, got {getattr(grasps, 'kind', grasps)!r}")
        rows, cols = np.nonzero(observation.table_depth - observation.filled_depth > OBJECT_HEIGHT)
        if len(rows) == 0:
            raise InputError("the centre prior sees no object above the table in this depth image")
        centroid = np.array([cols.mean(), rows.mean()])
        spread = np.sqrt(cols.var() + rows.var()) * self.width
        pixels = _pixels(observation, np.asarray(grasps.center, dtype=float))
        distance2 = ((pixels - centroid) ** 2).sum(axis=1)
        return np.exp(-distance2 / (2.0 * spread**2))


def _pixels(observation, points):
    """World points (N, 3) -> pixel coordinates (N, 2), through the camera's pose and intrinsics."""
    world_to_camera = np.linalg.inv(observation.camera_pose)
    camera = points @ world_to_camera[:3, :3].T + world_to_camera[:3, 3]
    return observation.intrinsics.project(camera)
