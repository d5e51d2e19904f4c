"""Where the two jaws of a parallel-jaw gripper first touch the object.

Each jaw starts at its open position, ``center -/+ axis * opening / 2``, and slides along the grasp
axis towards the other jaw; its contact is the first surface point it meets (one ray per jaw, on
the grasp's centre line). The jaws are modelled as point contacts for the wrench model; their
size only matters for collisions (:mod:`tslp_grippers.collision`). The result is a
:class:`tslp_core.types.Contacts`.
"""

from __future__ import annotations

import numpy as np
import trimesh

from tslp_core.types import Contacts, FloatArray
from tslp_grippers.raycast import first_hits


def close_jaws(
    mesh: trimesh.Trimesh,
    center: FloatArray,
    axis: FloatArray,
    opening: FloatArray,
    min_opening: float,
) -> Contacts:
    """Close both jaws of N grasps onto ``mesh`` (one batched ray query for all 2N jaws)."""
    n = len(center)
    half = (opening / 2.0)[:, None]
    origins = np.stack([center - axis * half, center + axis * half], axis=1)
    directions = np.stack([axis, -axis], axis=1)
    distance, face = first_hits(mesh, origins.reshape(-1, 3), directions.reshape(-1, 3))
    distance = distance.reshape(n, 2)
    face = face.reshape(n, 2)
    hit = face >= 0
    normals = np.full((n, 2, 3), np.nan)
    normals[hit] = mesh.face_normals[face[hit]]
    # A ray that starts inside the mesh first meets a face from behind (it is leaving the object).
    entering = np.einsum("nkj,nkj->nk", np.where(hit[..., None], normals, 0.0), directions) < 0.0
    gap = opening - distance.sum(axis=1)
    valid = np.all(hit & entering, axis=1) & (gap >= min_opening)
    points = origins + directions * np.where(hit, distance, np.nan)[..., None]
    points[~valid] = np.nan
    normals[~valid] = np.nan
    return Contacts(points=points, normals=normals, valid=valid)
