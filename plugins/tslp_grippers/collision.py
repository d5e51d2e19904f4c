"""Whether the fingers of a parallel-jaw gripper hit the object or the table on their way in.

The approximation: each finger is a square prism of side ``2 * finger_radius`` whose inner face
lies at the jaw's open position (``opening / 2`` from the grasp centre along the axis) and whose
tip lies ``finger_depth`` beyond the grasp centre along the approach; it is infinitely long
upwards (against the approach), so the hand above it counts as part of it. Such a finger,
translated along the approach from far away down to its grasp position, sweeps exactly the prism
above its tip, so it collides with the object iff the object enters that prism above the tip.
That is tested with a ``grid x grid`` lattice of rays over the finger's cross-section (corners and
edges included), cast along the approach from outside the sphere around the object's bounding box and stopped at
the tip plane: object features thinner than the lattice spacing (``2 * finger_radius /
(grid - 1)``) can slip between the rays. The table is hit when any lattice point of a tip goes
below ``table_z + table_margin``.
"""

from __future__ import annotations

import numpy as np
import trimesh

from tslp_core.types import FloatArray
from tslp_grippers.raycast import first_hits


def finger_tip_lattice(
    center: FloatArray,
    axis: FloatArray,
    approach: FloatArray,
    opening: FloatArray,
    finger_radius: float,
    finger_depth: float,
    grid: int,
) -> FloatArray:
    """Points (N, 2, grid * grid, 3) covering each finger's tip face (finger 0 at ``-axis``)."""
    binormal = np.cross(approach, axis)
    binormal /= np.linalg.norm(binormal, axis=1, keepdims=True)
    side = np.array([-1.0, 1.0])
    # centre of each finger's tip face: outside the open jaw by one finger radius
    offset = (opening / 2.0 + finger_radius)[:, None] * side[None, :]
    tips = center[:, None, :] + offset[..., None] * axis[:, None, :] + finger_depth * approach[:, None, :]
    steps = np.linspace(-finger_radius, finger_radius, grid)
    u, v = (g.ravel() for g in np.meshgrid(steps, steps, indexing="ij"))
    lattice = u[:, None, None] * axis[None] + v[:, None, None] * binormal[None]  # (grid^2, N, 3)
    return tips[:, :, None, :] + lattice.transpose(1, 0, 2)[:, None, :, :]


def fingers_collide(
    mesh: trimesh.Trimesh,
    table_z: float,
    center: FloatArray,
    axis: FloatArray,
    approach: FloatArray,
    opening: FloatArray,
    finger_radius: float,
    finger_depth: float,
    table_margin: float,
    grid: int,
) -> FloatArray:
    """(N,) bool: a finger of the grasp meets the object or the table on its straight way in."""
    points = finger_tip_lattice(center, axis, approach, opening, finger_radius, finger_depth, grid)
    n, fingers, m, _ = points.shape
    below_table = np.any(points[..., 2] < table_z + table_margin, axis=(1, 2))
    # start every ray outside the sphere around the bounding box, so none starts inside the object
    box_center = mesh.bounds.mean(axis=0)
    box_radius = 0.5 * float(np.linalg.norm(mesh.extents))
    reach = np.linalg.norm(points - box_center, axis=-1) + box_radius + 1e-3
    directions = np.broadcast_to(approach[:, None, None, :], points.shape)
    origins = points - directions * reach[..., None]
    distance, _ = first_hits(mesh, origins.reshape(-1, 3), directions.reshape(-1, 3))
    hits_object = np.any(distance.reshape(n, fingers * m) < reach.reshape(n, fingers * m), axis=1)
    return below_table | hits_object
