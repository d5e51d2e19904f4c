"""Per-arm grasp features: what a policy may know about how alike two arms are.

Arms are grasps, and grasps a few millimetres apart with almost the same axis succeed or fail
together. Policies that share what they learn between neighbouring arms read these features from
``BanditProblem.features``; the others ignore them.
"""

from __future__ import annotations

import numpy as np

from tslp_core.errors import InputError
from tslp_core.types import FloatArray, Grasps, ParallelJawGrasps, SuctionGrasps

PARALLEL_JAW_FEATURES = ("center_x", "center_y", "center_z", "axis_x", "axis_y", "axis_z", "opening")
"""Columns of a parallel-jaw arm's features: world-frame centre (m), unit jaw axis, opening (m)."""

SUCTION_FEATURES = ("point_x", "point_y", "point_z", "approach_x", "approach_y", "approach_z")
"""Columns of a suction arm's features: world-frame contact point (m), unit approach."""


def grasp_features(grasps: Grasps) -> FloatArray:
    """(N, F) float features of a grasp batch (columns as in :data:`PARALLEL_JAW_FEATURES` or
    :data:`SUCTION_FEATURES`)."""
    if isinstance(grasps, ParallelJawGrasps):
        columns = [grasps.center, grasps.axis, np.asarray(grasps.opening, dtype=float)[:, None]]
    elif isinstance(grasps, SuctionGrasps):
        columns = [grasps.point, grasps.approach]
    else:
        raise InputError(f"no grasp features for {type(grasps).__name__}: expected parallel-jaw or suction grasps")
    return np.concatenate([np.asarray(c, dtype=float) for c in columns], axis=1)


def check_features(features: FloatArray | None, shape: tuple[int, int], who: str) -> FloatArray | None:
    """``features`` as float (n_sets, K, F), or None; a wrong shape or a NaN is an InputError."""
    if features is None:
        return None
    array = np.asarray(features, dtype=float)
    if array.ndim != 3 or array.shape[:2] != shape or array.shape[2] < 1:
        raise InputError(f"{who}: features have shape {array.shape}; expected (n_sets, K, F) = ({shape[0]}, {shape[1]}, F)")
    if not np.isfinite(array).all():
        raise InputError(f"{who}: features hold NaN or infinite values")
    return array
