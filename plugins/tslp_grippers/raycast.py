"""First hits of many rays on a mesh, in one embree call.

Every geometric query of the parallel-jaw gripper (where a jaw first touches the object, whether
a finger sweeping down meets it) is a batch of rays asking for the distance to the first surface
they hit. Embree (through ``embreex``) answers with the face index; the distance comes from that
face's plane in float64, so it does not inherit embree's float32 rounding.
"""

from __future__ import annotations

import numpy as np
import trimesh
from trimesh.ray.ray_pyembree import RayMeshIntersector

from tslp_core.types import FloatArray, IntArray


def intersector(mesh: trimesh.Trimesh) -> RayMeshIntersector:
    """The mesh's embree intersector, reusing the one trimesh caches on the mesh when it has one."""
    ray = getattr(mesh, "ray", None)
    if isinstance(ray, RayMeshIntersector):
        return ray
    return RayMeshIntersector(mesh)


def first_hits(mesh: trimesh.Trimesh, origins: FloatArray, directions: FloatArray) -> tuple[FloatArray, IntArray]:
    """Distance along each unit ``direction`` from ``origin`` to the first face hit, and that face.

    Returns ``(distance (n,), face (n,))``; a ray that hits nothing has distance ``inf`` and
    face -1.
    """
    origins = np.asarray(origins, dtype=float).reshape(-1, 3)
    directions = np.asarray(directions, dtype=float).reshape(-1, 3)
    distance = np.full(len(origins), np.inf)
    if len(origins) == 0:
        return distance, np.full(0, -1, dtype=np.int64)
    face = np.asarray(intersector(mesh).intersects_first(origins, directions), dtype=np.int64)
    hit = np.flatnonzero(face >= 0)
    normals = mesh.face_normals[face[hit]]
    on_plane = mesh.triangles[face[hit], 0]
    cos = np.einsum("ij,ij->i", directions[hit], normals)
    grazing = np.abs(cos) < 1e-12
    safe_cos = np.where(grazing, 1.0, cos)
    t = np.einsum("ij,ij->i", on_plane - origins[hit], normals) / safe_cos
    distance[hit] = np.where(grazing, np.inf, np.maximum(t, 0.0))
    face[hit[grazing]] = -1
    return distance, face
