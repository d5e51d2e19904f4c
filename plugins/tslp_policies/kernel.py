"""TSLP with correlated arms: a reward also counts, down-weighted, for nearby grasps."""

from __future__ import annotations

import numpy as np

from tslp_core.errors import InputError
from tslp_core.types import BanditProblem, FloatArray, IntArray
from tslp_policies.thompson import ThompsonSampling

NEGLIGIBLE = 1e-3
"""Kernel weights below this are dropped, so that a reward moves only its real neighbours."""


def kernel_weights(features: FloatArray, width: float, angle_width: float, share: float) -> FloatArray:
    """(R, K, K) weights: ``[r, j, k]`` is how much a reward of arm j counts for arm k in run r.

    ``features`` (R, K, F) hold the grasp centre (columns 0-2, m) and axis (3-5, unit). Off the
    diagonal the weight is ``share * exp(-d^2 / 2 width^2 - theta^2 / 2 angle_width^2)`` with d
    the centres' distance and theta the angle between the axes (their sign ignored); the
    diagonal is 1.
    """
    centre, axis = features[..., :3], features[..., 3:6]
    distance2 = ((centre[:, :, None, :] - centre[:, None, :, :]) ** 2).sum(axis=3)
    cosine = np.abs(np.einsum("rjf,rkf->rjk", axis, axis)) / (
        np.linalg.norm(axis, axis=2)[:, :, None] * np.linalg.norm(axis, axis=2)[:, None, :]
    )
    angle = np.arccos(np.clip(cosine, 0.0, 1.0))
    weights = share * np.exp(-distance2 / (2 * width**2) - angle**2 / (2 * angle_width**2))
    weights[weights < NEGLIGIBLE] = 0.0
    diagonal = np.arange(features.shape[1])
    weights[:, diagonal, diagonal] = 1.0
    return weights


class KernelThompsonSampling(ThompsonSampling):
    """Thompson sampling on the learned Beta prior with rewards shared between similar grasps.

    Model (Dex-Net 1.0's correlated rewards, as pseudo-counts): pulling arm j with reward y
    adds ``w_jk y`` to alpha_k and ``w_jk (1 - y)`` to beta_k of every arm k, with ``w_jj = 1``
    and the kernel of :func:`kernel_weights` on grasp centre distance and axis angle off the
    diagonal. The posteriors start from TSLP's Beta(S q, S (1 - q)). ``width = 0`` shares
    nothing and is TSLP, draw for draw. Needs the arms' grasp features
    (``BanditProblem.features``, present for arms from a scene or an arm file that has them).

    Cost: O(R K^2) once per reset for the weights; per learning step an O(R K) update and
    Thompson sampling's draws (every arm a reward moved is drawn afresh).

    :param S: prior strength of the Beta prior (0: uniform)
    :param width: kernel width on the distance between grasp centres, in metres (0: no sharing)
    :param angle_width: kernel width on the angle between jaw axes, in radians
    :param share: weight of a reward for an arm at distance 0 and angle 0, in [0, 1]
    """

    def __init__(self, S: float = 5.0, width: float = 0.002, angle_width: float = 0.2, share: float = 0.5) -> None:
        if not (np.isfinite(width) and width >= 0 and np.isfinite(angle_width) and angle_width > 0):
            raise InputError(f"tslp-kernel: width must be >= 0 and angle_width > 0, got {width} and {angle_width}")
        if not 0.0 <= share <= 1.0:
            raise InputError(f"tslp-kernel: share must lie in [0, 1], got {share}")
        super().__init__(S=S)
        self.width, self.angle_width, self.share = float(width), float(angle_width), float(share)

    def reset(self, problem: BanditProblem, n_runs: int) -> None:
        super().reset(problem, n_runs)
        self.weights = None
        if self.width == 0 or self.share == 0:
            return
        if problem.features is None or np.shape(problem.features)[-1] < 6:
            raise InputError(
                "tslp-kernel needs the arms' grasp features (centre and axis): run it on arms from a scene "
                "(explore, benchmark) or an arm file with a 'features' array, or set width=0"
            )
        self.weights = kernel_weights(np.asarray(problem.features, dtype=float), self.width, self.angle_width, self.share)

    def update(self, arms: IntArray, rewards: FloatArray) -> None:
        if self.weights is None:
            super().update(arms, rewards)
            return
        shared = self.weights[self._rows, arms]  # (R, K)
        self.alpha += shared * rewards[:, None]
        self.beta += shared * (1.0 - rewards)[:, None]
        self.t += 1
        if self._schedule is not None:
            self._schedule.mark_changed(shared > 0)
