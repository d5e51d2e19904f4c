"""Random perturbations of grasps and friction: the trials of the robust metric.

Dex-Net's robust metrics (``RobustPointGraspMetrics3D`` with ``ParallelJawGraspPoseGaussianRV``
and ``ParamsGaussianRV``) draw each trial's grasp pose and friction coefficient from Gaussians
around the nominal ones; here the grasp centre gets isotropic Gaussian noise, the grasp frame
(axis and approach together) a rotation exp([w]x) with w isotropic Gaussian, and mu a Gaussian
clipped at 0. The opening is not perturbed.
"""

from __future__ import annotations

import numpy as np

from tslp_core.types import FloatArray, ParallelJawGrasps


def rotation_matrices(rotvec: FloatArray) -> FloatArray:
    """Rodrigues: rotation matrices (M, 3, 3) of rotation vectors (M, 3)."""
    angle = np.linalg.norm(rotvec, axis=1)
    axis = rotvec / np.where(angle > 0, angle, 1.0)[:, None]
    x, y, z = axis.T
    zero = np.zeros_like(x)
    k = np.stack([zero, -z, y, z, zero, -x, -y, x, zero], axis=1).reshape(-1, 3, 3)
    sin, cos = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + sin * k + (1.0 - cos) * (k @ k)


def perturbed_trials(
    center: FloatArray,
    axis: FloatArray,
    approach: FloatArray,
    opening: FloatArray,
    friction: float,
    n_trials: int,
    translation_sigma: float,
    rotation_sigma: float,
    friction_sigma: float,
    rng: np.random.Generator,
) -> tuple[ParallelJawGrasps, FloatArray]:
    """N grasps -> N * n_trials perturbed grasps (grasp-major: trial j of grasp i is row
    ``i * n_trials + j``) and their friction coefficients (N * n_trials,)."""
    n = len(center)
    total = n * n_trials
    shift = rng.normal(0.0, translation_sigma, size=(total, 3))
    turn = rotation_matrices(rng.normal(0.0, rotation_sigma, size=(total, 3)))
    mu = np.maximum(rng.normal(friction, friction_sigma, size=total), 0.0)
    repeat = np.repeat(np.arange(n), n_trials)
    trials = ParallelJawGrasps(
        center=center[repeat] + shift,
        axis=np.einsum("mij,mj->mi", turn, axis[repeat]),
        approach=np.einsum("mij,mj->mi", turn, approach[repeat]),
        opening=opening[repeat],
    )
    return trials, mu
