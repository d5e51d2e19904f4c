"""The parallel-jaw gripper: its geometry, its contact model and Dex-Net's three hands.

Opening ranges and force limits are Dex-Net's ``data/grippers/<name>/params.json``
(BerkeleyAutomation/dex-net): ``yumi_metal_spline`` {min_width 0.0, max_width 0.05,
force_limit 20.0, finger_radius 0.01}, Robotiq 85 (0-0.085 m, 235 N) and Baxter
(0.025-0.06 m, 30 N). Dex-Net gives no finger depth or contact-patch size; those defaults are ours
and are documented on :class:`ParallelJawGripper`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from tslp_core.errors import InputError
from tslp_core.types import Contacts, FloatArray, ParallelJawGrasps, PlacedObject
from tslp_grippers.collision import fingers_collide
from tslp_grippers.contacts import close_jaws


@dataclass(frozen=True)
class ParallelJawGripper:
    """Two opposed fingers closing along the grasp axis: tslp's implementation of
    :class:`tslp_core.protocols.ParallelJawGripper`.

    ``min_opening``/``max_opening`` (m): the jaws cannot close further than ``min_opening`` nor
    open wider than ``max_opening``. ``force_limit`` (N): the largest normal force one jaw can
    push with. ``finger_radius`` (m): half the side of each finger's square cross-section.
    ``finger_depth`` (m): how far the fingertips reach beyond the grasp centre along the
    approach (below it, for a top-down grasp); the jaws touch the object on the grasp centre
    line, so this is how much finger hangs below the contacts, and it is what meets the table
    first. The presets use 5 mm, the ``soft_finger_radius``: just enough pad below the contact
    for its contact patch (a grasp depth in Dex-Net's sense is then nearly a fingertip depth).
    ``friction`` (mu): Coulomb friction coefficient of the finger pads. ``soft_finger_radius``
    (m): radius of the circular patch a pad presses onto the object; with a uniform pressure over
    it the pad resists a twist about the contact normal of up to ``2/3 * mu * radius`` times its
    normal force (see e.g. Howe & Cutkosky 1996 on soft fingers). ``table_margin`` (m): the
    fingertips must stay this far above the table. ``collision_grid``: rays per side of each
    finger's cross-section in the collision test (:mod:`tslp_grippers.collision`).
    """

    name: str
    min_opening: float
    max_opening: float
    force_limit: float
    finger_radius: float
    finger_depth: float
    friction: float = 0.5
    soft_finger_radius: float = 0.005
    table_margin: float = 0.002
    collision_grid: int = 3
    kind: str = field(default="parallel-jaw", init=False)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if f.init and f.name != "name":
                given = getattr(self, f.name)
                try:
                    value = float(given)
                except (TypeError, ValueError):
                    raise InputError(f"gripper {self.name!r}: {f.name}={given!r} is not a number") from None
                if f.name == "collision_grid":
                    if not math.isfinite(value) or value != int(value):
                        raise InputError(f"gripper {self.name!r}: collision_grid={given!r} must be an integer >= 2")
                    value = int(value)
                object.__setattr__(self, f.name, value)
        checks = [
            ("min_opening", self.min_opening >= 0.0, ">= 0"),
            ("max_opening", self.max_opening > self.min_opening, f"> min_opening ({self.min_opening})"),
            ("force_limit", self.force_limit > 0.0, "> 0"),
            ("finger_radius", self.finger_radius > 0.0, "> 0"),
            ("finger_depth", self.finger_depth >= 0.0, ">= 0"),
            ("friction", self.friction >= 0.0, ">= 0"),
            ("soft_finger_radius", self.soft_finger_radius >= 0.0, ">= 0"),
            ("table_margin", self.table_margin >= 0.0, ">= 0"),
            ("collision_grid", self.collision_grid >= 2, "an integer >= 2"),
        ]
        for name, ok, rule in checks:
            if not ok or not math.isfinite(float(getattr(self, name))):
                raise InputError(f"gripper {self.name!r}: {name}={getattr(self, name)!r} must be {rule}")

    def torsion_coefficient(self, friction: FloatArray | float) -> FloatArray:
        """Largest twisting moment per newton of normal force (m) at the given friction."""
        return (2.0 / 3.0) * np.asarray(friction, dtype=float) * self.soft_finger_radius

    def contacts(self, placed: PlacedObject, grasps: ParallelJawGrasps) -> Contacts:
        """Close the jaws of every grasp onto the object; see :class:`Contacts` for validity."""
        center, axis, _, opening = self.grasp_arrays(grasps)
        return close_jaws(placed.mesh, center, axis, opening, self.min_opening)

    def collides(self, placed: PlacedObject, grasps: ParallelJawGrasps) -> FloatArray:
        """(N,) bool: a finger would hit the object or go below the table on its way in.

        See :mod:`tslp_grippers.collision` for the finger model and its approximation.
        """
        center, axis, approach, opening = self.grasp_arrays(grasps)
        return fingers_collide(
            placed.mesh, placed.table_z, center, axis, approach, opening,
            self.finger_radius, self.finger_depth, self.table_margin, self.collision_grid,
        )

    def grasp_arrays(self, grasps: ParallelJawGrasps) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Checked float arrays (center, unit axis, unit approach, opening) of a grasp batch."""
        kind = getattr(grasps, "kind", type(grasps).__name__)
        if kind != "parallel-jaw":
            raise InputError(
                f"gripper {self.name!r} executes parallel-jaw grasps, got {kind!r} grasps: "
                "use a parallel-jaw sampler with this gripper"
            )
        center = np.asarray(grasps.center, dtype=float)
        n = len(center)
        axis = np.asarray(grasps.axis, dtype=float)
        approach = np.asarray(grasps.approach, dtype=float)
        opening = np.asarray(grasps.opening, dtype=float)
        if center.shape != (n, 3) or axis.shape != (n, 3) or approach.shape != (n, 3) or opening.shape != (n,):
            raise InputError(
                f"grasp arrays have shapes center {center.shape}, axis {axis.shape}, approach "
                f"{approach.shape}, opening {opening.shape}; expected (N, 3), (N, 3), (N, 3), (N,)"
            )
        if not all(np.isfinite(a).all() for a in (center, axis, approach, opening)):
            raise InputError("grasp arrays contain NaN or infinite values: pass finite grasps")
        axis_norm = np.linalg.norm(axis, axis=1)
        approach_norm = np.linalg.norm(approach, axis=1)
        if np.any(axis_norm < 1e-9) or np.any(approach_norm < 1e-9):
            raise InputError("a grasp has a zero-length axis or approach: both must be unit vectors")
        axis = axis / axis_norm[:, None]
        approach = approach / approach_norm[:, None]
        if np.any(np.abs(np.einsum("ij,ij->i", axis, approach)) > 1e-3):
            raise InputError("a grasp's axis is not perpendicular to its approach: the jaws close across the approach")
        too_wide = opening > self.max_opening * (1 + 1e-9)
        if np.any(opening <= 0.0) or np.any(too_wide):
            worst = float(opening[too_wide].max()) if too_wide.any() else float(opening.min())
            raise InputError(
                f"grasp opening {worst:.4f} m is outside (0, {self.max_opening}] of gripper {self.name!r}: "
                "sample grasps for this gripper"
            )
        return center, axis, approach, opening


PRESETS: dict[str, ParallelJawGripper] = {
    "yumi": ParallelJawGripper("yumi", 0.0, 0.05, 20.0, finger_radius=0.01, finger_depth=0.005),
    "robotiq-85": ParallelJawGripper("robotiq-85", 0.0, 0.085, 235.0, finger_radius=0.01, finger_depth=0.005),
    "baxter": ParallelJawGripper("baxter", 0.025, 0.06, 30.0, finger_radius=0.01, finger_depth=0.005),
}


def preset(
    name: str,
    *,
    friction: float | None = None,
    finger_depth: float | None = None,
    soft_finger_radius: float | None = None,
    table_margin: float | None = None,
    collision_grid: int | None = None,
) -> ParallelJawGripper:
    """One of :data:`PRESETS`, with any of its contact-model settings overridden.

    :param friction: Coulomb friction coefficient of the finger pads (None: 0.5)
    :param finger_depth: how far the fingertips reach beyond the grasp centre, in metres (None: 0.005)
    :param soft_finger_radius: radius of a pad's contact patch in metres, for torsional friction
        (None: 0.005)
    :param table_margin: how far above the table the fingertips must stay, in metres (None: 0.002)
    :param collision_grid: rays per side of a finger's cross-section in the collision test (None: 3)
    """
    if name not in PRESETS:
        raise InputError(f"unknown parallel-jaw gripper {name!r}; choose one of {', '.join(PRESETS)}")
    overrides = {
        key: value
        for key, value in {
            "friction": friction,
            "finger_depth": finger_depth,
            "soft_finger_radius": soft_finger_radius,
            "table_margin": table_margin,
            "collision_grid": collision_grid,
        }.items()
        if value is not None
    }
    return dataclasses.replace(PRESETS[name], **overrides)


yumi = partial(preset, "yumi")
robotiq_85 = partial(preset, "robotiq-85")
baxter = partial(preset, "baxter")
