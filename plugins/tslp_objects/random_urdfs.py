"""The ``random-urdfs`` object source: the 1000 procedurally generated objects in pybullet_data.

pybullet's wheel ships ``pybullet_data/random_urdfs/000`` to ``999`` (zlib licence), each a URDF
naming one .obj at mesh scale 0.015 (9-15 cm objects) and a mass of 0.1 kg. Google's grasping
work uses the folders ending in 0 as the test split and the other 900 for training.

Known defects of the dataset: ``168.obj`` has only NaN vertices (loading it raises InputError);
``295`` and ``824`` are sheets under 1 mm thick at the URDF scale, so the URDF scaling refuses
them and the Dex-Net scaling blows them up to 0.7-0.8 m, too big for the default camera view.
"""

from __future__ import annotations

import functools
import math
import os
import xml.etree.ElementTree as ET

import numpy as np
import trimesh

from tslp_core.errors import InputError, PluginError
from tslp_core.objects import DEFAULT_MASS, MAX_EXTENT, MIN_EXTENT, ObjectModel, check_extents, validate_closed
from tslp_core.types import FloatArray

SPLITS = ("train", "test")
SCALINGS = ("dexnet", "urdf")


class RandomUrdfs:
    """pybullet's random_urdfs objects, ids ``random-urdfs/000`` to ``random-urdfs/999``.

    ``scaling="dexnet"`` (default) follows Dex-Net's mesh processing (``obj_scaling_mode: min``,
    ``obj_target_scale: 0.040`` in its ``cfg/api_defaults.yaml``): the mesh is moved into its
    principal-axis frame, centred on its bounding box, and scaled so that its smallest
    bounding-box dimension in that frame is ``target_size`` metres. ``scaling="urdf"`` keeps the
    URDF's frame and mesh scale.

    :param scaling: "dexnet" (principal frame, smallest side scaled to target_size) or "urdf"
        (the URDF's own frame and scale)
    :param target_size: the smallest bounding-box side in metres, with scaling="dexnet"
    :param mass: the object's mass in kg; None takes the URDF's <mass> (0.1 kg)
    """

    name = "random-urdfs"

    def __init__(self, scaling: str = "dexnet", target_size: float = 0.04, mass: float | None = None) -> None:
        if scaling not in SCALINGS:
            raise InputError(f"random-urdfs: scaling must be one of {', '.join(SCALINGS)}, got {scaling!r}")
        if not (isinstance(target_size, (int, float)) and MIN_EXTENT <= target_size <= MAX_EXTENT):
            raise InputError(
                f"random-urdfs: target_size is the smallest dimension in metres, between {MIN_EXTENT:g} and "
                f"{MAX_EXTENT:g}; got {target_size!r}"
            )
        if mass is not None and not (isinstance(mass, (int, float)) and math.isfinite(mass) and mass > 0):
            raise InputError(f"random-urdfs: mass must be a positive number of kg, got {mass!r}")
        self.scaling = scaling
        self.target_size = float(target_size)
        self.mass = None if mass is None else float(mass)
        self.root = _data_root()

    def list_objects(self, split: str | None = None) -> list[str]:
        """All 1000 ids, or those of ``split``: ``"test"`` (folders ending in 0) or ``"train"``."""
        folders = _folders(self.root)
        if split is None:
            chosen = folders
        elif split == "test":
            chosen = tuple(f for f in folders if f.endswith("0"))
        elif split == "train":
            chosen = tuple(f for f in folders if not f.endswith("0"))
        else:
            raise InputError(f"random-urdfs has splits {' and '.join(SPLITS)}, not {split!r}")
        return [f"{self.name}/{folder}" for folder in chosen]

    def load(self, object_id: str) -> ObjectModel:
        """Build the object ``random-urdfs/NNN`` (or ``NNN``); cached per process."""
        folder = object_id.removeprefix(f"{self.name}/")
        folders = _folders(self.root)
        if folder not in folders:
            raise InputError(
                f"random-urdfs has no object {object_id!r}: ids run from {self.name}/{folders[0]} to "
                f"{self.name}/{folders[-1]}; list them with `tslp objects random-urdfs`"
            )
        return _load(os.path.join(self.root, folder, f"{folder}.urdf"), self.scaling, self.target_size, self.mass)


def _data_root() -> str:
    try:
        import pybullet_data  # the data package only; pybullet itself is not needed
    except ImportError as exc:
        raise PluginError("random-urdfs needs pybullet's data files: pip install pybullet") from exc
    root = os.path.join(pybullet_data.getDataPath(), "random_urdfs")
    if not os.path.isdir(root):
        raise PluginError(
            f"random-urdfs: {root} is missing; reinstall pybullet (pip install --force-reinstall pybullet)"
        )
    return root


@functools.lru_cache(maxsize=8)
def _folders(root: str) -> tuple[str, ...]:
    return tuple(sorted(f for f in os.listdir(root) if os.path.isfile(os.path.join(root, f, f"{f}.urdf"))))


@functools.lru_cache(maxsize=2048)
def _load(urdf_path: str, scaling: str, target_size: float, mass: float | None) -> ObjectModel:
    folder = os.path.basename(os.path.dirname(urdf_path))
    name = f"random-urdfs/{folder}"
    mesh_path, mesh_scale, urdf_mass = _read_urdf(urdf_path)
    mesh = trimesh.load(mesh_path, force="mesh", process=True)
    mesh = validate_closed(mesh, name)
    if scaling == "dexnet":
        transform = dexnet_transform(mesh.vertices, target_size)
        fix = f"lower target_size (now {target_size:g} m) or choose another object"
    else:
        transform = np.diag([*mesh_scale, 1.0])
        fix = "use scaling=dexnet, which rescales its smallest dimension to target_size"
    mesh.apply_transform(transform)
    check_extents(mesh, name, fix=fix)
    return ObjectModel(
        name=name,
        mesh=mesh,
        mass=urdf_mass if mass is None else mass,
        source="random-urdfs",
        metadata={
            "urdf": urdf_path,
            "mesh_file": mesh_path,
            "scaling": scaling,
            "split": "test" if folder.endswith("0") else "train",
            "file_to_object": transform,
        },
    )


def _read_urdf(urdf_path: str) -> tuple[str, FloatArray, float]:
    """The mesh file, its (3,) scale and the link mass that a one-link URDF declares."""
    root = ET.parse(urdf_path).getroot()
    mesh = root.find("link/collision/geometry/mesh")
    if mesh is None:
        mesh = root.find("link/visual/geometry/mesh")
    if mesh is None or not mesh.get("filename"):
        raise InputError(f"{urdf_path} names no mesh file in its collision or visual geometry")
    scale = np.array([float(s) for s in mesh.get("scale", "1 1 1").split()])
    mass = root.find("link/inertial/mass")
    return (
        os.path.join(os.path.dirname(urdf_path), mesh.get("filename")),
        np.broadcast_to(scale, (3,)).copy(),
        float(mass.get("value")) if mass is not None else DEFAULT_MASS,
    )


def dexnet_transform(vertices: FloatArray, target_size: float) -> FloatArray:
    """The 4x4 transform of Dex-Net's mesh scaling: into :func:`principal_frame`, then scaled so
    that the smallest bounding-box dimension in that frame is ``target_size``."""
    transform = principal_frame(vertices)
    transform[:3] *= target_size / np.ptp(trimesh.transform_points(vertices, transform), axis=0).min()
    return transform


def principal_frame(vertices: FloatArray) -> FloatArray:
    """The 4x4 transform into Dex-Net's standard object frame (its ``_standardize_pose``).

    Origin at the bounding-box centre; z along the vertices' first principal axis, y along the
    second, each signed so that most vertices lie on its positive side; x = y cross z.
    """
    vertices = np.asarray(vertices, dtype=float)
    centred = vertices - (vertices.min(axis=0) + vertices.max(axis=0)) / 2
    _, axes = np.linalg.eigh(np.cov(centred.T))  # eigenvalues ascending: columns 2, 1 are z, y
    z, y = axes[:, 2], axes[:, 1]
    z = z if np.sum(centred @ z >= 0) >= np.sum(centred @ z < 0) else -z
    y = y if np.sum(centred @ y >= 0) >= np.sum(centred @ y < 0) else -y
    rotation = np.stack([np.cross(y, z), y, z])  # rows: the new axes in the old frame
    rotated = centred @ rotation.T
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = -rotation @ (vertices.min(axis=0) + vertices.max(axis=0)) / 2
    transform[:3, 3] -= (rotated.min(axis=0) + rotated.max(axis=0)) / 2
    return transform
