"""Cheap proofs for two jaw contacts on one line: forces that hold, directions that refute.

Both jaw contacts lie on the grasp axis, and that makes the balance of the load easy to analyse
by hand. The solver checks every proof built here against the wrench basis itself
(:func:`tslp_wrench.solver.candidate_residuals`, :func:`tslp_wrench.solver.dual_bounds`), so a
proof can only settle a problem the way the exact search would; problems no proof settles go to
that search.

**Holding forces.** With forces f0, f1 (in units of the force limit), twists tau0, tau1 about the
inward normals n0, n1, and g the load in the same units, balance about contact 0 reads

    f0 + f1 = g,    d x f1 = k := -(c0 - com) x g - gamma (tau0 n0 + tau1 n1),    d = c1 - c0.

``d x f1 = k`` is solvable iff ``k . d = 0``: the load's torque about the contact line can only
be carried by the twists (one linear equation in tau0, tau1), and then
``f1 = (k x d) / |d|^2 + s d/|d|`` with a free squeeze s. With that torque shared evenly between
the jaws, every constraint (each force in its 8-edge friction pyramid, normal force plus twist
within the force limit) is linear in s alone, so the feasible squeezes form an interval, and its
middle becomes the candidate coefficients. (Uneven shares, tried on the benchmark's 16 000
problems, added 2 candidates to 5381.)

**Refuting directions.** Any unit wrench direction u bounds the distance from the load to what
the contacts can exert from below (weak duality). In ``u = [-(e x (c0 - com)) / l; e]`` (e the
unit contact line, l the torque length) every contact force has zero component, so only the
twists can oppose the load there: that direction is exact for grasps whose twists are too weak
for the torque about the contact line. Within the plane spanned by it and the load direction,
the contacts' reach is the Minkowski sum of one quadrilateral per jaw (its friction pyramid
projects onto a segment through 0, its twists onto two points), and the best direction of that
plane, the normal of one of their 8 edges, refutes grasps whose twists and friction together,
sharing the force limit, fall short.
"""

from __future__ import annotations

import numpy as np

from tslp_core.types import FloatArray
from tslp_wrench.basis import COLUMNS_PER_CONTACT, N_CONE_EDGES, tangent_frames

_HALF_SECTOR = np.pi / N_CONE_EDGES
_FACET_ANGLES = (2.0 * np.arange(N_CONE_EDGES) + 1.0) * _HALF_SECTOR
_FACETS = np.stack([np.cos(_FACET_ANGLES), np.sin(_FACET_ANGLES)])  # (2, 8) outward tangent normals


def _octagon_weights(w: FloatArray) -> FloatArray:
    """Convex weights (8, ...) over the unit vectors at angles 2 pi j / 8 that average to w
    (2, ...), for w inside their octagon: two adjacent vertices plus the uniform remainder."""
    sector = 2.0 * _HALF_SECTOR
    angle = np.mod(np.arctan2(w[1], w[0]), 2.0 * np.pi)
    j = np.minimum((angle // sector).astype(int), N_CONE_EDGES - 1)
    a0, a1 = j * sector, (j + 1) * sector
    det = np.sin(sector)
    first = (w[0] * np.sin(a1) - w[1] * np.cos(a1)) / det
    second = (w[1] * np.cos(a0) - w[0] * np.sin(a0)) / det
    remainder = (1.0 - first - second) / N_CONE_EDGES
    vertex = np.arange(N_CONE_EDGES).reshape(-1, *(1,) * j.ndim)
    weights = np.where(vertex == j, remainder + first, remainder)
    return np.where(vertex == (j + 1) % N_CONE_EDGES, weights + second, weights)


def _constraints(local: FloatArray, friction: FloatArray) -> FloatArray:
    """Values (10, 2, M) that must be <= 0 (pyramid facets, -N) or <= 1 - |tau| (N) of forces
    given in contact coordinates (3, 2, M) = (normal, t1, t2)."""
    values = np.empty((N_CONE_EDGES + 2, *local.shape[1:]))
    values[:N_CONE_EDGES] = (_FACETS.T @ local[1:].reshape(2, -1)).reshape(N_CONE_EDGES, *local.shape[1:])
    values[:N_CONE_EDGES] -= friction * np.cos(_HALF_SECTOR) * local[0]
    values[N_CONE_EDGES] = -local[0]
    values[N_CONE_EDGES + 1] = local[0]
    return values


def _local(frame: FloatArray, forces: FloatArray) -> FloatArray:
    """Forces (3, 2, M) in the contact coordinates of ``frame`` (3 rows, 3, 2, M)."""
    return frame[:, 0] * forces[0] + frame[:, 1] * forces[1] + frame[:, 2] * forces[2]


def jaw_candidates(
    points: FloatArray,
    inward_normals: FloatArray,
    center_of_mass: FloatArray,
    friction: FloatArray,
    torsion: FloatArray,
    load: FloatArray | float,
) -> FloatArray:
    """Candidate basis coefficients (M, 20) that balance ``load`` (the weight over the force
    limit, a number or (M,)) for M two-contact grasps about their ``center_of_mass`` ((3,) or
    (M, 3)); rows without a feasible squeeze are NaN."""
    # Computed with coordinates first, (3, 2, M) per contact and (3, M) per grasp, so that every
    # operation and reduction runs over the M grasps at once.
    m = len(points)
    n = np.ascontiguousarray(inward_normals.transpose(2, 1, 0))
    frame = np.stack([n, *tangent_frames(n, axis=0)])  # rows n, t1, t2
    c0 = points[:, 0].T
    d = points[:, 1].T - c0
    length2 = np.einsum("jm,jm->m", d, d)
    along = np.einsum("jcm,jm->cm", n, d) / np.sqrt(np.maximum(length2, 1e-300))  # n_i . e
    usable = (length2 > 1e-12) & (torsion > 0.0) & (friction > 0.0) & np.all(np.abs(along) > 0.1, axis=0)
    length2 = np.where(usable, length2, 1.0)
    along = np.where(usable, along, 1.0)
    gamma = np.where(usable, torsion, 1.0)
    e = d / np.sqrt(length2)
    g = np.zeros((3, m))
    g[2] = load
    k_load = -np.cross(c0 - np.reshape(center_of_mass, (-1, 3)).T, g, axis=0)
    needed = np.einsum("jm,jm->m", k_load, e) / gamma  # tau0 n0.e + tau1 n1.e must equal this

    # the jaws share the torque about the contact line evenly
    tau = 0.5 * needed / along
    k = k_load - gamma * (tau[0] * n[:, 0] + tau[1] * n[:, 1])
    base1 = np.cross(k, d, axis=0) / length2
    base = np.stack([g - base1, base1], axis=1)  # forces at s = 0
    slope = np.stack([-e, e], axis=1)  # d f_i / d s
    slope_local, base_local = _local(frame, slope), _local(frame, base)
    rate = _constraints(slope_local, friction)
    slack = -_constraints(base_local, friction)  # need rate * s <= slack
    slack[-1] += 1.0 - np.abs(tau)
    rising, falling = rate > 1e-12, rate < -1e-12
    flat = ~(rising | falling)
    limit = slack / np.where(flat, 1.0, rate)
    upper = np.where(rising, limit, np.inf).min(axis=(0, 1))
    lower = np.where(falling, limit, -np.inf).max(axis=(0, 1))
    bounded = np.isfinite(lower) & np.isfinite(upper) & (lower <= upper)
    found = usable & bounded & np.all(~flat | (slack >= 0.0), axis=(0, 1))

    candidates = np.full((m, 2 * COLUMNS_PER_CONTACT), np.nan)
    hit = np.flatnonzero(found)
    local = base_local[..., hit] + 0.5 * (lower[hit] + upper[hit]) * slope_local[..., hit]  # the middle squeeze
    candidates[hit] = _coefficients(local, friction[hit], tau[:, hit])
    return candidates


def _coefficients(local: FloatArray, friction: FloatArray, tau: FloatArray) -> FloatArray:
    """Basis coefficients (M, 20) of contact forces in contact coordinates (3, 2, M) and twists
    (2, M)."""
    normal = local[0]
    w = local[1:] / np.maximum(friction * normal, 1e-300)
    cone = normal * _octagon_weights(w)
    twist = np.stack([np.maximum(tau, 0.0), np.maximum(-tau, 0.0)])
    return np.concatenate([cone, twist]).T.reshape(-1, 2 * COLUMNS_PER_CONTACT)


def line_torque_directions(
    points: FloatArray, center_of_mass: FloatArray, torque_length: FloatArray | float
) -> FloatArray:
    """Unit wrench directions u (M, 6) in which only twists act (see module); -u is one too."""
    e = points[:, 1] - points[:, 0]
    e /= np.maximum(np.linalg.norm(e, axis=1, keepdims=True), 1e-300)
    arm = points[:, 0] - np.reshape(center_of_mass, (-1, 3))
    u = np.concatenate([-np.cross(e, arm) / np.reshape(torque_length, (-1, 1)), e], axis=1)
    # coincident contacts give u = 0, which bounds nothing and so refutes nothing
    return u / np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-300)


def plane_directions(basis: FloatArray, target: FloatArray, line: FloatArray) -> FloatArray:
    """The best unit direction (M, 1, 6) in the plane of the unit ``target`` (6,) and the line
    directions ``line`` (M, 6), for bases laid out as in :mod:`tslp_wrench.basis` (see module)."""
    m = len(basis)
    w2 = line - (line @ target)[:, None] * target
    w2 /= np.maximum(np.linalg.norm(w2, axis=1, keepdims=True), 1e-300)
    # plane coordinates first: (2, contact, column, M), so that every step runs over the M problems
    coords = np.stack([np.broadcast_to(target, w2.shape), w2], axis=1) @ basis
    coords = coords.reshape(m, 2, 2, COLUMNS_PER_CONTACT).transpose(1, 2, 3, 0).copy()
    cone, twists = coords[:, :, :N_CONE_EDGES], coords[:, :, N_CONE_EDGES:]
    # the pyramid projects onto a segment through 0 along which the first coordinate varies
    top = np.take_along_axis(cone, cone[0].argmax(axis=1)[None, :, None], axis=2)
    bottom = np.take_along_axis(cone, cone[0].argmin(axis=1)[None, :, None], axis=2)
    ring = np.concatenate([top, twists[:, :, :1], bottom, twists[:, :, 1:]], axis=2)  # (2, 2, 4, M), cyclic
    edges = np.roll(ring, -1, axis=2) - ring
    normals = np.stack([edges[1], -edges[0]])
    outward = normals[0] * ring[0] + normals[1] * ring[1] >= 0.0  # 0 lies inside each quadrilateral
    normals = np.where(outward, normals, -normals).reshape(2, 8, m)
    normals /= np.maximum(np.sqrt(normals[0] ** 2 + normals[1] ** 2), 1e-300)
    # (direction, contact, ring point, M): how far each contact reaches along each normal
    reach = normals[0, :, None, None] * ring[0] + normals[1, :, None, None] * ring[1]
    bound = normals[0] - np.maximum(reach.max(axis=2), 0.0).sum(axis=1)  # target is (1, 0) here
    best = np.take_along_axis(normals, bound.argmax(axis=0)[None, None], axis=1)[:, 0]
    return (best[0, :, None] * target + best[1, :, None] * w2)[:, None, :]
