"""Small hand-made scenes shared by the gripper and oracle tests."""

import numpy as np
import trimesh

from tslp_core.types import ParallelJawGrasps, PlacedObject

DOWN = np.array([0.0, 0.0, -1.0])


def on_table(mesh: trimesh.Trimesh, mass: float = 0.2, name: str = "test") -> PlacedObject:
    """``mesh`` moved to rest on the table plane z = 0."""
    mesh.apply_translation([0.0, 0.0, -mesh.bounds[0, 2]])
    return PlacedObject(name, mesh, mass, center_of_mass=mesh.center_mass, table_z=0.0)


def box(extents=(0.03, 0.08, 0.05), mass: float = 0.2) -> PlacedObject:
    return on_table(trimesh.creation.box(extents=extents), mass, "box")


def top_down(centers, axes, opening=0.05) -> ParallelJawGrasps:
    """Grasps approaching straight down, closing along ``axes``."""
    centers = np.atleast_2d(np.asarray(centers, dtype=float))
    axes = np.atleast_2d(np.asarray(axes, dtype=float))
    axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    n = len(centers)
    return ParallelJawGrasps(centers, axes, np.tile(DOWN, (n, 1)), np.full(n, opening))
