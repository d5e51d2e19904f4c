"""Grasps as line strips ("whiskers"): one strip per arm, in the world and over the depth image.

A parallel-jaw whisker is the jaw segment (centre +- axis x opening / 2) with a tick from the
centre back along the approach, towards the hand; a suction whisker is the approach stick ending
at the contact. Over the image, a parallel-jaw grasp is its jaw segment with a short bar across
each jaw, a suction grasp a small cross at its pixel.
"""

from __future__ import annotations

import numpy as np

from tslp_core.types import FloatArray, Grasps, ImageGrasps, ParallelJawGrasps, SuctionGrasps

SUCTION_STICK = 0.02  # metres of approach drawn behind a suction contact
APPROACH_TICK = 0.5  # length of the approach tick, as a fraction of the jaw opening
JAW_BAR = 0.15  # half-length of the bar across each jaw, as a fraction of the jaw width
CROSS_HALF_SIZE = 4.0  # pixels, for suction grasps over the image


def world_strips(grasps: Grasps) -> FloatArray:
    """(K, P, 3) float32 points: one world-frame strip per arm."""
    if isinstance(grasps, ParallelJawGrasps):
        center = np.asarray(grasps.center, dtype=float)
        opening = np.asarray(grasps.opening, dtype=float)[:, None]
        half = np.asarray(grasps.axis, dtype=float) * (opening / 2)
        back = center - np.asarray(grasps.approach, dtype=float) * (APPROACH_TICK * opening)
        strips = np.stack([center - half, center, back, center, center + half], axis=1)
    elif isinstance(grasps, SuctionGrasps):
        point = np.asarray(grasps.point, dtype=float)
        strips = np.stack([point - np.asarray(grasps.approach, dtype=float) * SUCTION_STICK, point], axis=1)
    else:
        raise TypeError(f"no whisker for grasps of type {type(grasps).__name__}")
    return strips.astype(np.float32)


def image_strips(grasps: Grasps) -> FloatArray | None:
    """(K, P, 2) float32 pixel strips as (u, v), or None when the grasps have no image form."""
    if isinstance(grasps, ParallelJawGrasps):
        return None if grasps.image is None else _jaw_strips(grasps.image)
    if isinstance(grasps, SuctionGrasps) and grasps.image_center is not None:
        center = np.asarray(grasps.image_center, dtype=float)
        du = np.array([CROSS_HALF_SIZE, 0.0])
        dv = np.array([0.0, CROSS_HALF_SIZE])
        strips = np.stack([center - du, center + du, center, center - dv, center + dv], axis=1)
        return strips.astype(np.float32)
    return None


def _jaw_strips(image: ImageGrasps) -> FloatArray:
    angle = np.asarray(image.angle, dtype=float)
    width = np.asarray(image.width, dtype=float)[:, None]
    center = np.asarray(image.center, dtype=float)
    along = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    across = np.stack([-np.sin(angle), np.cos(angle)], axis=1) * (JAW_BAR * width)
    e1 = center - along * (width / 2)
    e2 = center + along * (width / 2)
    strips = np.stack([e1 + across, e1 - across, e1, e2, e2 - across, e2 + across], axis=1)
    return strips.astype(np.float32)


def labels(prior: FloatArray, truth: FloatArray) -> list[str]:
    """One label per arm: its index, prior q and truth p."""
    return [f"{k}: q={q:.2f} p={p:.2f}" for k, (q, p) in enumerate(zip(prior.tolist(), truth.tolist()))]
