"""The gravity-resistance problems of a batch of two-jaw grasp trials, and how they are decided.

Each problem asks whether the wrench ``-w_g = [0, 0, m g; 0, 0, 0]`` (gravity at the centre of
mass, torques about it) is within ``tolerance * m g`` of the force-limited positive span of the
two contacts' soft-finger wrenches. Divided by the weight, with budgets in units of the force
limit, that is whether :data:`GRAVITY_TARGET` is within ``tolerance`` of the unit-budget span of
:meth:`WrenchProblems.basis`. :meth:`WrenchProblems.decide` settles the problems in stages,
cheapest first, each stage only on the problems still open: the line-torque refuting directions,
geometric holding forces (:func:`~tslp_wrench.certificate.jaw_candidates`), the load-plane
refuting direction, and finally the exact search (:func:`~tslp_wrench.solver.wrench_in_span`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tslp_core.types import FloatArray
from tslp_wrench.basis import contact_wrench_basis
from tslp_wrench.certificate import jaw_candidates, line_torque_directions, plane_directions
from tslp_wrench.solver import SpanResult, candidate_residuals, dual_bounds, wrench_in_span

GRAVITY_TARGET = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])  # -w_g divided by the weight m g


@dataclass(frozen=True)
class WrenchProblems:
    """M problems: the trials at ``index`` (into their trial batch), two contacts each, with
    ``points`` and ``inward_normals`` (M, 2, 3), ``friction`` and ``torsion`` (M,), and their
    object's ``center_of_mass`` (M, 3), ``torque_length`` (M,) and ``load`` (M,), the weight
    over the force limit. Problems of several objects can be decided together
    (:meth:`concatenate`)."""

    index: FloatArray
    points: FloatArray
    inward_normals: FloatArray
    friction: FloatArray
    torsion: FloatArray
    center_of_mass: FloatArray
    torque_length: FloatArray
    load: FloatArray

    def __len__(self) -> int:
        return len(self.index)

    @classmethod
    def concatenate(cls, parts: list[WrenchProblems]) -> WrenchProblems:
        """All problems of ``parts`` in one batch (each ``index`` still refers to its part)."""
        return cls(**{f: np.concatenate([getattr(p, f) for p in parts]) for f in cls.__dataclass_fields__})

    def subset(self, index: FloatArray) -> WrenchProblems:
        """The problems at positions ``index`` of this batch."""
        return WrenchProblems(**{f: getattr(self, f)[index] for f in self.__dataclass_fields__})

    def basis(self) -> FloatArray:
        """Wrench bases (M, 6, 20) divided by the load (:func:`contact_wrench_basis`)."""
        return contact_wrench_basis(
            self.points, self.inward_normals, self.center_of_mass, self.friction, self.torsion, self.torque_length
        ) / self.load[:, None, None]

    def decide(self, tolerance: float, basis: FloatArray | None = None) -> SpanResult:
        """Decide every problem; ``basis`` may pass :meth:`basis` when it is already built."""
        basis = self.basis() if basis is None else basis
        m = len(basis)
        target = np.broadcast_to(GRAVITY_TARGET, (m, 6))
        resists = np.zeros(m, dtype=bool)
        residual = np.ones(m)  # the residual of the zero force, |target|
        lower = np.zeros(m)

        # most failing grasps have twists too weak for the torque about their contact line
        line = line_torque_directions(self.points, self.center_of_mass, self.torque_length)
        lower[:] = np.maximum(0.0, dual_bounds(basis, target, 2, line[:, None, :], both_signs=True))
        live = np.flatnonzero(lower <= tolerance)
        p = self.subset(live)
        candidates = np.full((m, basis.shape[2]), np.nan)  # checked on the whole basis: no copy of it
        candidates[live] = jaw_candidates(p.points, p.inward_normals, p.center_of_mass, p.friction, p.torsion, p.load)
        tried = candidate_residuals(basis, target, 2, candidates)
        held = tried <= tolerance
        resists[held] = True
        residual[held] = tried[held]
        live = live[~held[live]]
        remaining = basis[live]
        plane = plane_directions(remaining, GRAVITY_TARGET, line[live])
        lower[live] = np.maximum(lower[live], dual_bounds(remaining, target[live], 2, plane))
        unsettled = lower[live] <= tolerance
        live, remaining = live[unsettled], remaining[unsettled]

        search = wrench_in_span(remaining, GRAVITY_TARGET, 2, tolerance)
        resists[live] = search.resists
        residual[live] = search.residual
        lower[live] = np.maximum(lower[live], search.lower)
        decided = np.ones(m, dtype=bool)
        decided[live] = search.decided
        return SpanResult(resists, residual, lower, decided, search.iterations)
