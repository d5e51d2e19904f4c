"""The ``mesh`` object source: any mesh file on disk, named by its path."""

from __future__ import annotations

import functools
import math
import os

import numpy as np
import trimesh

from tslp_core.errors import InputError
from tslp_core.objects import DEFAULT_MASS, MESH_EXTENSIONS, ObjectModel, validate_mesh


class MeshFiles:
    """Objects read from mesh files; the object id is the file's path.

    :param scale: factor from the file's units to metres (0.001 for a mesh in millimetres)
    :param mass: the object's mass in kg
    """

    name = "mesh"

    def __init__(self, scale: float = 1.0, mass: float = DEFAULT_MASS) -> None:
        if not _positive(scale):
            raise InputError(f"mesh: scale must be a positive number (mesh units to metres), got {scale!r}")
        if not _positive(mass):
            raise InputError(f"mesh: mass must be a positive number of kg, got {mass!r}")
        self.scale = float(scale)
        self.mass = float(mass)

    def list_objects(self, split: str | None = None) -> list[str]:
        """No catalogue: any mesh file path is an object id, so there is nothing to list."""
        return []

    def load(self, object_id: str) -> ObjectModel:
        """Read, scale and check the mesh file ``object_id``.

        Cached per process by (path, modification time, scale, mass): benchmarks load an object
        once per pose. The model is shared: copy its mesh before changing it.
        """
        path = os.path.abspath(os.path.expanduser(object_id))
        extension = os.path.splitext(path)[1].lower()
        if os.path.isdir(path):
            raise InputError(f"{object_id} is a folder, not a mesh file; give the path of a {', '.join(MESH_EXTENSIONS)} file")
        if not os.path.isfile(path):
            raise InputError(f"mesh file {object_id} does not exist; check the path")
        if extension not in MESH_EXTENSIONS:
            raise InputError(
                f"{object_id} is not a mesh file: its extension {extension or '(none)'!r} is not one of "
                f"{', '.join(MESH_EXTENSIONS)}"
            )
        return load_mesh_file(object_id, path, scale=self.scale, mass=self.mass)


def load_mesh_file(
    name: str, path: str, *, scale: float = 1.0, mass: float = DEFAULT_MASS, source: str = "mesh",
    fix: str | None = None,
) -> ObjectModel:
    """Read, scale and check the mesh file at ``path`` as object ``name`` of ``source``.

    Every source backed by files reads them here, so they all apply the same checks. Cached per
    process by (path, modification time, ...): an edited file is read again. ``fix`` replaces the
    ``--scale`` advice given for a wrongly sized mesh (see :func:`tslp_core.objects.check_extents`).
    """
    return _load(name, path, os.stat(path).st_mtime_ns, scale, mass, source, fix)


@functools.lru_cache(maxsize=256)
def _load(name: str, path: str, mtime_ns: int, scale: float, mass: float, source: str, fix: str | None) -> ObjectModel:
    """Read and check one file; ``mtime_ns`` only keys the cache."""
    try:
        mesh = trimesh.load(path, force="mesh", process=False)  # processing would drop NaN vertices unseen
    except Exception as exc:  # trimesh raises many kinds on a corrupt file; the user needs one line
        # an ImportError names an optional decoder trimesh tried, which tells the user nothing
        detail = "" if isinstance(exc, ImportError) else f" ({' '.join(str(exc).split()) or type(exc).__name__})"
        extension = os.path.splitext(path)[1].lower()
        raise InputError(f"cannot read mesh file {name}: it is not a valid {extension} file{detail}") from exc
    if not isinstance(mesh, trimesh.Trimesh):
        raise InputError(f"mesh file {name} holds no triangle mesh (trimesh read a {type(mesh).__name__})")
    if not np.isfinite(mesh.vertices).all():
        raise InputError(f"object {name}: the mesh has vertices that are not finite numbers (NaN or inf); fix them in the file")
    mesh.process()
    mesh.apply_scale(scale)
    mesh = validate_mesh(mesh, name, fix=fix, scale=scale)
    return ObjectModel(name=name, mesh=mesh, mass=mass, source=source, metadata={"path": path, "scale": scale})


def _positive(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0
