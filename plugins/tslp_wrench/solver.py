"""Batched force-limited wrench resistance: is a target wrench in the bounded positive span?

For each of M problems, with a basis ``A`` (6, K) whose K columns fall into G equal groups (one
group per contact), decide whether

    d = min ||A x - b||   subject to   x >= 0,   sum of x over each group <= 1

is at most ``tolerance``. This is Dex-Net's ``PointGraspMetrics3D.wrench_in_positive_span`` QP
with the force limit scaled to 1 (the caller multiplies the basis by the force limit and divides
it and the target by the weight), solved for all problems at once instead of one cvxopt call each.

{A x} over that feasible set is a polytope P in wrench space, the Minkowski sum of one polytope
per group, ``conv{0, A_1, ..., A_k}``; d is the distance from b to P, i.e. the norm of the
minimum-norm point of P - b. Wolfe's minimum-norm-point algorithm (Wolfe 1976) finds it exactly
in finitely many steps, and needs only two things from P: a linear minimisation oracle, which
for a Minkowski sum separates into one argmin over each group's k + 1 vertices, and small affine
least-squares problems over a "corral" of at most 7 vertices in 6-D, solved here for every
problem at once as one vectorised (7, 7) elimination per step (:func:`spd_solve`).

Every step also gives two certificates: ``||x||`` of the current point x of P - b bounds d from
above, and Frank-Wolfe duality bounds it from below by ``x . w / ||x||``, where w is the
oracle's vertex for x. A problem leaves the batch as soon as one bound settles the question
(``upper <= tolerance``: resisted; ``lower > tolerance``: not), so decisions are exact and most
problems stop after a few steps. Problems still open after ``max_iterations`` (numerically
stalled ones, in practice none) are decided from the upper bound.

The same two kinds of certificate can come from outside the search, and are checked here against
the basis: coefficients that leave at most the tolerance unbalanced prove resistance
(:func:`candidate_residuals`), and a direction whose dual bound exceeds it refutes it
(:func:`dual_bounds`); :mod:`tslp_wrench.certificate` builds such proofs for two jaw contacts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tslp_core.types import FloatArray

_POSITIVE = 1e-12  # affine weights at or below this leave the corral


@dataclass(frozen=True)
class SpanResult:
    """Per problem: ``resists`` (bool), the residual of the last point found ``residual`` (an
    upper bound on d), the best dual ``lower`` bound on d, and whether a certificate ``decided``
    it; ``iterations`` is the number of search steps the slowest problem took."""

    resists: FloatArray
    residual: FloatArray
    lower: FloatArray
    decided: FloatArray
    iterations: int


class _Corral:
    """Wolfe's state for a batch of problems: up to R + 1 corral points (vertices of P - b) with
    convex ``weights`` whose combination is the current ``point``, and their Gram matrix ``gram``
    (kept up to date row by row, zero for empty slots); ``major`` marks the problems whose next
    step adds a vertex (the others are in a minor cycle)."""

    def __init__(self, columns, target, n_groups, corral, gram, active, weights, point, major) -> None:
        self.columns, self.target, self.n_groups = columns, target, n_groups
        self.corral, self.gram, self.active = corral, gram, active
        self.weights, self.point, self.major = weights, point, major

    @classmethod
    def start(cls, basis: FloatArray, target: FloatArray, n_groups: int) -> _Corral:
        """Every problem starts at the vertex x = 0 of the feasible set, i.e. the point -b."""
        m, rows, _ = basis.shape
        corral = np.zeros((m, rows + 1, rows))
        corral[:, 0] = -target
        gram = np.zeros((m, rows + 1, rows + 1))
        gram[:, 0, 0] = np.einsum("mr,mr->m", target, target)
        active = np.zeros((m, rows + 1), dtype=bool)
        active[:, 0] = True
        weights = active.astype(float)
        columns = np.ascontiguousarray(basis.transpose(0, 2, 1))
        return cls(columns, target, n_groups, corral, gram, active, weights, -target, np.ones(m, dtype=bool))

    def subset(self, keep: FloatArray) -> _Corral:
        return _Corral(
            self.columns[keep], self.target[keep], self.n_groups, self.corral[keep], self.gram[keep],
            self.active[keep], self.weights[keep], self.point[keep], self.major[keep],
        )

    def oracle_vertex(self) -> FloatArray:
        """The vertex w of P - b minimising point . w: per group the best column, or none."""
        m, k, rows = self.columns.shape
        per_group = k // self.n_groups
        scores = (self.columns @ self.point[:, :, None]).reshape(m, self.n_groups, per_group)
        # flat positions of each group's best column among all m * k columns
        best = scores.argmin(axis=2) + np.arange(0, m * k, per_group).reshape(m, self.n_groups)
        use = scores.reshape(-1)[best] < 0.0
        return (use[:, None, :] @ self.columns.reshape(-1, rows)[best])[:, 0] - self.target

    def step(self, vertex: FloatArray) -> None:
        """One major (add ``vertex``) or minor step of Wolfe's algorithm for every problem."""
        grow = np.flatnonzero(self.major)
        slot = np.argmin(self.active[grow], axis=1)
        self.corral[grow, slot] = vertex[grow]
        self.active[grow, slot] = True
        self.weights[grow, slot] = 0.0
        products = np.einsum("msr,mr->ms", self.corral, vertex)[grow]  # zero for empty slots
        self.gram[grow, slot] = products
        self.gram[grow, :, slot] = products
        alpha = _affine_minimum(self.gram, self.active)
        blocked = self.active & (alpha <= _POSITIVE)
        self.major = ~blocked.any(axis=1)
        # minor steps (where alpha leaves the simplex): walk from the weights towards alpha until
        # the first weight reaches 0, and drop the points whose weights did
        minor = np.flatnonzero(~self.major)
        weights, towards = self.weights[minor], alpha[minor]
        ratio = np.where(blocked[minor], weights / np.maximum(weights - towards, 1e-300), np.inf)
        first = (np.arange(len(minor)), ratio.argmin(axis=1))
        stepped = weights + np.clip(ratio[first], 0.0, 1.0)[:, None] * (towards - weights)
        gone = stepped <= _POSITIVE
        gone[first] = True
        alpha[minor] = stepped
        rows, slots = np.nonzero(gone)
        rows = minor[rows]
        self.active[rows, slots] = False
        self.corral[rows, slots] = 0.0
        self.gram[rows, slots] = 0.0
        self.gram[rows, :, slots] = 0.0
        weights = np.where(self.active, alpha, 0.0)
        self.weights = weights / weights.sum(axis=1, keepdims=True)
        self.point = (self.weights[:, None, :] @ self.corral)[:, 0]


def _affine_minimum(gram: FloatArray, active: FloatArray) -> FloatArray:
    """Weights (M, c) of the minimum-norm point of the affine hull of each corral's active points,
    given their Gram matrices (M, c, c), zero in the rows and columns of inactive slots.

    The weights are ``G^-1 e / (e' G^-1 e)``, e the indicator of the active slots; G is
    regularised slightly so that a degenerate corral (7 points in 6-D whose hull holds 0) stays
    solvable, and inactive slots are decoupled (unit diagonal), so that they get zero weight.
    Only the leading slots that hold a point in some corral are solved for (new points fill the
    first free slot, so in the first steps that is far fewer than c).
    """
    m, slots = active.shape
    used = slots - np.argmax(active.any(axis=0)[::-1])
    active = active[:, :used].T
    regularised = gram[:, :used, :used].transpose(1, 2, 0).copy()  # (used, used, M): rows of M numbers
    diagonal = np.arange(used)
    scale = regularised[diagonal, diagonal].sum(axis=0) + 1e-30
    regularised[diagonal, diagonal] += np.where(active, 1e-13 * scale, 1.0)
    y = spd_solve(regularised, active.astype(float))
    weights = np.zeros((m, slots))
    weights[:, :used] = (y / y.sum(axis=0)).T
    return weights


def spd_solve(matrices: FloatArray, rhs: FloatArray) -> FloatArray:
    """Solutions (n, M) of M symmetric positive definite systems given as (n, n, M) and (n, M),
    both overwritten: Gaussian elimination without pivoting (backward stable for such matrices),
    each operation on a row of all M systems at once; for thousands of 7 x 7 systems that is 2-3
    times faster than ``np.linalg.solve``, which solves them one at a time."""
    n = len(matrices)
    for k in range(n - 1):
        factors = matrices[k, k + 1:] / matrices[k, k]  # row k for column k: the matrix is symmetric
        matrices[k + 1:, k + 1:] -= factors[:, None] * matrices[k, k + 1:]
        rhs[k + 1:] -= factors * rhs[k]
    for k in range(n - 1, -1, -1):
        rhs[k] -= (matrices[k, k + 1:] * rhs[k + 1:]).sum(axis=0)
        rhs[k] /= matrices[k, k]
    return rhs


def candidate_residuals(basis: FloatArray, target: FloatArray, n_groups: int, candidates: FloatArray) -> FloatArray:
    """(M,) residual ``||A x - b||`` of candidate coefficients x (M, K); inf where x is NaN or
    infeasible (a negative coefficient, or a group summing to more than 1)."""
    m, _, k = basis.shape
    # row sums as matrix products (much faster than reductions over 10 or 20 numbers); a NaN or
    # infinite coefficient makes the sum non-finite, and so does an overflow, which is infeasible
    finite = np.isfinite(candidates @ np.ones(k))
    x = np.where(finite[:, None], candidates, 0.0)
    budget = x.reshape(-1, k // n_groups) @ np.ones(k // n_groups)
    feasible = finite & np.all(x >= -1e-12, axis=1) & np.all(budget.reshape(m, n_groups) <= 1.0 + 1e-9, axis=1)
    gap = (basis @ x[:, :, None])[..., 0] - target
    return np.where(feasible, np.sqrt(np.einsum("mr,mr->m", gap, gap)), np.inf)


def dual_bounds(
    basis: FloatArray, target: FloatArray, n_groups: int, directions: FloatArray, *, both_signs: bool = False
) -> FloatArray:
    """(M,) best lower bound on the distance over unit directions u (M, D, R), and their
    opposites -u too when ``both_signs``: ``u . b - sum_g max(0, max_{j in g} A_j . u)`` (weak
    duality)."""
    m, _, k = basis.shape
    # (column in group, group, direction, M): the reductions then run over whole rows of M
    reach = (directions @ basis).reshape(m, directions.shape[1], n_groups, k // n_groups).transpose(3, 2, 1, 0).copy()
    along = np.einsum("mdr,mr->dm", directions, target)
    bound = along - np.maximum(reach.max(axis=0), 0.0).sum(axis=0)
    if both_signs:
        bound = np.maximum(bound, np.minimum(reach.min(axis=0), 0.0).sum(axis=0) - along)
    return bound.max(axis=0)


def wrench_in_span(
    basis: FloatArray,
    target: FloatArray,
    n_groups: int,
    tolerance: float,
    max_iterations: int = 100,
) -> SpanResult:
    """Decide for M problems whether ``target`` is within ``tolerance`` of the group-budgeted
    positive span of ``basis`` (M, R, K); ``target`` is (R,) or (M, R)."""
    basis = np.asarray(basis, dtype=float)
    m, rows, _ = basis.shape
    target = np.broadcast_to(np.asarray(target, dtype=float), (m, rows))
    residual = np.linalg.norm(target, axis=1)
    lower = np.zeros(m)
    decided = np.zeros(m, dtype=bool)
    resists = np.zeros(m, dtype=bool)
    live = np.arange(m)
    state = _Corral.start(basis, target, n_groups)
    iterations = 0
    while len(live) and iterations < max_iterations:
        iterations += 1
        vertex = state.oracle_vertex()
        norm2 = np.einsum("mr,mr->m", state.point, state.point)
        upper = np.sqrt(norm2)
        gap_dot = np.einsum("mr,mr->m", state.point, vertex)
        residual[live] = upper
        bound = lower[live] = np.maximum(lower[live], gap_dot / np.maximum(upper, 1e-300))
        held = upper <= tolerance
        certain = held | (bound > tolerance) | (norm2 - gap_dot <= 1e-12 * np.maximum(norm2, 1e-300))
        done = certain | (state.major & state.active.all(axis=1))  # a full corral cannot grow
        resists[live[done]] = held[done]
        decided[live[done]] = certain[done]
        keep = ~done
        live, state, vertex = live[keep], state.subset(keep), vertex[keep]
        if len(live):
            state.step(vertex)
    resists[live] = residual[live] <= tolerance
    return SpanResult(resists=resists, residual=residual, lower=lower, decided=decided, iterations=iterations)
