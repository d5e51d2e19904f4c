"""Keeping a sample of image grasps distinct, in draw order, without a loop per grasp."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tslp_core.types import FloatArray, IntArray


@dataclass(frozen=True)
class GraspMetric:
    """Distance between image grasps, in pixels: Dex-Net's ``Grasp2D.image_dist`` (centre
    distance plus ``angle_weight`` times the sign-free angle between the jaw axes) plus
    ``depth_weight`` times the difference of grasp depths; grasps at most ``min_dist`` apart are
    the same grasp."""

    min_dist: float
    angle_weight: float
    depth_weight: float


def conflicts(a: dict[str, FloatArray], b: dict[str, FloatArray], metric: GraspMetric) -> np.ndarray:
    """Which pairs (i, j) of grasps ``a`` and ``b`` (dicts with "center", "axis", "depth") are the
    same grasp, shape (len(a), len(b)). Angles and depths are only compared where the centres
    alone are close enough."""
    centers_a, centers_b = a["center"], b["center"]
    sq = (centers_a**2).sum(axis=1)[:, None] + (centers_b**2).sum(axis=1)[None, :] - 2.0 * centers_a @ centers_b.T
    rows, cols = np.nonzero(sq <= metric.min_dist**2)
    cosine = np.clip(np.abs(np.einsum("ij,ij->i", a["axis"][rows], b["axis"][cols])), 0.0, 1.0)
    dist = np.sqrt(np.maximum(sq[rows, cols], 0.0)) + metric.angle_weight * np.arccos(cosine)
    same = dist + metric.depth_weight * np.abs(a["depth"][rows] - b["depth"][cols]) <= metric.min_dist
    out = np.zeros(sq.shape, dtype=bool)
    out[rows[same], cols[same]] = True
    return out


def greedy_distinct(candidates: dict[str, FloatArray], kept: dict[str, FloatArray], metric: GraspMetric) -> IntArray:
    """Indices of the candidates a one-by-one greedy pass would keep, in order.

    A candidate is kept when it conflicts with no grasp already kept and with no earlier
    candidate that is kept. The pass is resolved in rounds over the whole batch: each round
    decides every candidate whose earlier conflicting neighbours are all decided, so the result
    equals the sequential greedy pass.
    """
    fresh = np.flatnonzero(~conflicts(candidates, kept, metric).any(axis=1))
    subset = {key: candidates[key][fresh] for key in ("center", "axis", "depth")}
    earlier = np.tril(conflicts(subset, subset, metric), k=-1)
    undecided = np.ones(len(fresh), dtype=bool)
    accepted = np.zeros(len(fresh), dtype=bool)
    while undecided.any():
        blocked = (earlier & accepted[None, :]).any(axis=1)
        waiting = (earlier & undecided[None, :]).any(axis=1)
        accepted |= undecided & ~blocked & ~waiting
        undecided &= ~blocked & waiting
    return fresh[accepted]
