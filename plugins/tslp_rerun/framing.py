"""Where the viewer should look: the object's box in the depth image and its depths, and an eye
for the 3-D view, so that a recording opens on the grasps rather than on the whole table.

The object fills well under 1 % of a 516 x 386 image seen from 0.8 m, and a colour range set
over the whole image (table included) makes it one flat colour; both are fixed here, from the
observation itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from tslp_core.types import FloatArray, Observation, PlacedObject

OBJECT_HEIGHT = 0.003
"""Pixels standing this many metres above the table plane belong to the object."""

MARGIN = 0.3
"""Margin around the object's pixel box, as a share of the box's larger side."""

MIN_MARGIN = 12.0
"""Least margin in pixels, so that a tiny object still shows its surroundings."""

WHISKER_SHARE = 0.004
"""Whisker radius as a share of the framed box's larger side."""

DEPTH_PAD = 0.002
"""Metres added on either side of the colour range."""

EYE_DISTANCE = 2.2
"""How far the 3-D eye stands from the object, in object sizes."""


@dataclass(frozen=True)
class ImageFrame:
    """Visual bounds (u and v ranges, pixels), the depth colour range (m) and the whisker radius
    (pixels) of one observation's 2-D views."""

    u_range: tuple[float, float]
    v_range: tuple[float, float]
    depth_range: tuple[float, float]
    radius: float


def object_pixels(observation: Observation) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) of the pixels that stand above the table plane, without the lone pixels
    that sensor noise lifts (a 3 x 3 morphological opening)."""
    above = (observation.table_depth - observation.filled_depth > OBJECT_HEIGHT).astype(np.uint8)
    opened = cv2.morphologyEx(above, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    return np.nonzero(opened if opened.any() else above)


def image_frame(observation: Observation, strips: FloatArray | None = None) -> ImageFrame:
    """The 2-D frame of ``observation``: the box around the object's pixels and the whiskers'
    points (``strips`` (K, P, 2) as (u, v)), with a margin; the depth range from the object's
    nearest point to the farthest table point inside the box."""
    intr = observation.intrinsics
    rows, cols = object_pixels(observation)
    us, vs = [cols.astype(float)], [rows.astype(float)]
    if strips is not None and len(strips):
        points = np.asarray(strips, dtype=float).reshape(-1, 2)
        us.append(points[:, 0])
        vs.append(points[:, 1])
    u, v = np.concatenate(us), np.concatenate(vs)
    if not u.size:  # nothing stands out: the whole image
        return ImageFrame((-0.5, intr.width - 0.5), (-0.5, intr.height - 0.5), _depth_range(observation, None), 1.0)
    side = max(u.max() - u.min(), v.max() - v.min(), 1.0)
    margin = max(MARGIN * side, MIN_MARGIN)
    u_range = (max(u.min() - margin, -0.5), min(u.max() + margin, intr.width - 0.5))
    v_range = (max(v.min() - margin, -0.5), min(v.max() + margin, intr.height - 0.5))
    window = (slice(int(np.floor(v_range[0] + 0.5)), int(np.ceil(v_range[1] + 0.5))),
              slice(int(np.floor(u_range[0] + 0.5)), int(np.ceil(u_range[1] + 0.5))))
    framed = max(u_range[1] - u_range[0], v_range[1] - v_range[0])
    return ImageFrame(u_range, v_range, _depth_range(observation, window), max(0.3, WHISKER_SHARE * framed))


def _depth_range(observation: Observation, window: tuple[slice, slice] | None) -> tuple[float, float]:
    """From the nearest valid depth to the farthest table depth, in ``window`` (or the image)."""
    depth = np.asarray(observation.depth, dtype=float)
    table = np.asarray(observation.table_depth, dtype=float)
    if window is not None:
        depth, table = depth[window], table[window]
    valid = depth[np.isfinite(depth) & (depth > 0)]
    near = float(valid.min()) if valid.size else float(table.min())
    far = float(max(table.max(), valid.max() if valid.size else near))
    return near - DEPTH_PAD, far + DEPTH_PAD


@dataclass(frozen=True)
class Eye:
    """A 3-D view's eye: where it stands and what it looks at (world frame, metres)."""

    position: tuple[float, float, float]
    look_target: tuple[float, float, float]


def world_eye(placed: PlacedObject) -> Eye:
    """An eye above and in front of the object, looking at its centre, far enough to show the
    object whole with its whiskers and a patch of table."""
    bounds = np.asarray(placed.mesh.bounds, dtype=float)
    centre = bounds.mean(axis=0)
    size = float(np.linalg.norm(bounds[1] - bounds[0]))
    direction = np.array([0.35, -0.6, 0.75])
    position = centre + direction / np.linalg.norm(direction) * EYE_DISTANCE * size
    return Eye(tuple(position.tolist()), tuple(centre.tolist()))
