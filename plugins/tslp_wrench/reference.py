"""The per-grasp cvxopt QP that Dex-Net solves, kept as the reference for the batched solver.

Dex-Net's ``PointGraspMetrics3D.wrench_in_positive_span``: minimise ``1/2 x' (A'A + reg I) x -
(A'b)' x`` subject to ``x >= 0`` and, per contact, the sum of that contact's coefficients at most
the force limit (1 here: the basis is already scaled by it), with ``cvxopt.solvers.qp``; the
wrench is resisted when the residual ``||A x - b||`` is within the tolerance. Used by the tests
and ``benchmarks/oracle.py`` only; cvxopt is an optional (dev) dependency.
"""

from __future__ import annotations

import numpy as np

from tslp_core.types import FloatArray

WRENCH_REGULARIZER = 1e-10  # Dex-Net's wrench_regularizer


def cvxopt_residuals(basis: FloatArray, target: FloatArray, n_groups: int) -> FloatArray:
    """Residual ``||A x* - b||`` of the cvxopt QP solution for each of M bases (M, 6, K)."""
    import cvxopt

    basis = np.asarray(basis, dtype=float)
    m, rows, k = basis.shape
    per_group = k // n_groups
    target = np.broadcast_to(np.asarray(target, dtype=float), (m, rows))
    limits = np.kron(np.eye(n_groups), np.ones((1, per_group)))
    g = cvxopt.matrix(np.vstack([-np.eye(k), limits]))
    h = cvxopt.matrix(np.concatenate([np.zeros(k), np.ones(n_groups)]))
    options = {"show_progress": False}
    residuals = np.empty(m)
    for i in range(m):
        a, b = basis[i], target[i]
        p = cvxopt.matrix(a.T @ a + WRENCH_REGULARIZER * np.eye(k))
        q = cvxopt.matrix(-(a.T @ b))
        x = np.array(cvxopt.solvers.qp(p, q, g, h, options=options)["x"]).ravel()
        residuals[i] = np.linalg.norm(a @ x - b)
    return residuals
