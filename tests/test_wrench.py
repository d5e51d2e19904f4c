"""The robust wrench-resistance oracle and its batched solver."""

from __future__ import annotations

import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from tslp_core.errors import InputError
from tslp_core.types import SuctionGrasps
from tslp_grippers.parallel_jaw import yumi
from tslp_wrench import tslp_register_oracles
from tslp_wrench.certificate import jaw_candidates
from tslp_wrench.oracle import RobustWrenchOracle
from tslp_wrench.perturb import perturbed_trials, rotation_matrices
from tslp_wrench.problems import GRAVITY_TARGET
from tslp_wrench.basis import tangent_frames
from tslp_wrench.solver import candidate_residuals, spd_solve, wrench_in_span

from scenes import DOWN, box, top_down as grasps

X = [1.0, 0.0, 0.0]


def oracle(**settings) -> RobustWrenchOracle:
    gripper = yumi(friction=settings.pop("friction", 0.5), finger_depth=settings.pop("finger_depth", 0.005))
    return RobustWrenchOracle(gripper, **{"n_trials": 100, **settings})


def test_a_grasp_across_the_narrow_faces_through_the_centre_of_mass_holds():
    p = oracle().quality(box(), grasps([0.0, 0.0, 0.025], X), seed=1)
    assert p[0] > 0.9


def test_a_grasp_across_faces_wider_than_the_gripper_fails():
    p = oracle().quality(box(), grasps([0.0, 0.0, 0.025], [0.0, 1.0, 0.0]), seed=1)
    assert p[0] < 0.1


def test_grasps_without_opposing_contacts_fail():
    # 45 degrees off the face normals (outside the mu = 0.5 cone), and an axis along the faces
    # but beside the box, where the jaws slide past it
    batch = grasps([[0.0, 0.0, 0.025], [0.0, 0.06, 0.025]], [[1.0, 1.0, 0.0], X])
    p = oracle().quality(box(), batch, seed=1)
    assert p[0] < 0.1 and p[1] == 0.0


def test_a_low_friction_grasp_far_from_the_centre_of_mass_of_a_long_bar_fails():
    bar = box((0.03, 0.25, 0.05), mass=0.1)
    batch = grasps([[0.0, 0.0, 0.025], [0.0, 0.09, 0.025]], [X, X])
    p = oracle(friction=0.15, friction_sigma=0.02).quality(bar, batch, seed=1)
    assert p[0] > 0.9  # at the centre the same friction holds it
    assert p[1] < 0.1  # 9 cm away the twist about the jaw line is too large


def test_an_object_heavier_than_the_force_limit_allows_fails():
    # two jaws of 20 N with mu = 0.5 carry at most about 20 N; a 5 kg box weighs 49 N
    p = oracle().quality(box(mass=5.0), grasps([0.0, 0.0, 0.025], X), seed=1)
    assert p[0] == 0.0


def test_a_grasp_whose_fingers_would_go_through_the_table_fails():
    # the jaws touch the box 3 mm above the table, but fingertips 1 cm lower would be in it
    p = oracle(finger_depth=0.01).quality(box(), grasps([0.0, 0.0, 0.003], X), seed=1)
    assert p[0] < 0.1


def test_the_same_seed_gives_the_same_p_and_another_seed_another():
    batch = grasps([[0.009, 0.0, 0.025], [0.0, 0.0, 0.025], [0.0, 0.02, 0.012]], [X, X, X])
    o = RobustWrenchOracle(yumi())
    first = o.quality(box(), batch, seed=7)
    np.testing.assert_array_equal(first, o.quality(box(), batch, seed=7))
    np.testing.assert_array_equal(first, o.quality(box(), batch, seed=np.random.SeedSequence(7)))
    assert 0.0 < first[0] < 1.0  # near the edge of the opening: some trials land on the box
    assert not np.array_equal(first, o.quality(box(), batch, seed=8))


def test_perturbations_are_rigid_and_keep_the_opening():
    turn = rotation_matrices(np.random.default_rng(0).normal(0.0, 0.3, (50, 3)))
    np.testing.assert_allclose(turn @ turn.transpose(0, 2, 1), np.broadcast_to(np.eye(3), (50, 3, 3)), atol=1e-12)
    g = grasps([0.0, 0.0, 0.02], X, opening=0.04)
    rng = np.random.default_rng(0)
    trials, mu = perturbed_trials(g.center, g.axis, g.approach, g.opening, 0.5, 2000, 0.005, 0.01, 0.1, rng)
    np.testing.assert_allclose(np.einsum("ij,ij->i", trials.axis, trials.approach), 0.0, atol=1e-12)
    assert np.all(trials.opening == 0.04) and mu.min() >= 0.0
    assert abs(np.std(trials.center[:, 2]) - 0.005) < 0.0005 and abs(np.mean(mu) - 0.5) < 0.01


def _problems(seed: int = 3, n: int = 60):
    """Perturbed trials of random grasps on a box and on a heavy bar: resisting and failing."""
    rng = np.random.default_rng(seed)
    out = []
    for obj, friction in ((box(mass=1.0), 0.5), (box((0.03, 0.25, 0.03), mass=0.15), 0.3)):
        angle = rng.uniform(-0.5, 0.5, n)
        along = rng.uniform(-0.1, 0.1, n) if obj.mesh.extents[1] > 0.1 else np.zeros(n)
        centers = np.stack([rng.normal(0.0, 0.002, n), along, rng.uniform(0.01, 0.014, n)], axis=1)
        batch = grasps(centers, np.stack([np.cos(angle), np.sin(angle), 0 * angle], axis=1))
        o = RobustWrenchOracle(yumi(friction=friction))
        trials, mu = perturbed_trials(
            batch.center, batch.axis, batch.approach, batch.opening, friction, 2, 0.005, 0.01, 0.1, rng
        )
        out.append(o.wrench_problems(obj, trials, mu))
    return out


def test_the_batched_solver_agrees_with_dex_nets_cvxopt_qp():
    pytest.importorskip("cvxopt")
    from tslp_wrench.reference import cvxopt_residuals

    outcomes = []
    for problems in _problems():
        basis = problems.basis()
        reference = cvxopt_residuals(basis, GRAVITY_TARGET, 2) <= 0.01
        batched = problems.decide(0.01)
        plain = wrench_in_span(basis, GRAVITY_TARGET, 2, 0.01)  # without the geometric certificates
        np.testing.assert_array_equal(batched.resists, reference)
        np.testing.assert_array_equal(plain.resists, reference)
        assert batched.decided.all() and plain.decided.all()
        outcomes.append(reference)
    assert 0.2 < np.concatenate(outcomes).mean() < 0.8  # both outcomes are well represented


def test_the_solver_finds_exact_distances_on_a_hand_made_basis():
    # two contacts that can each push up by 0.4 (and sideways): together 0.8 of the unit target
    column = np.array([0.0, 0.0, 0.4, 0.0, 0.0, 0.0])
    side = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    basis = np.zeros((2, 6, 4))
    basis[:, :, 0] = basis[:, :, 2] = column
    basis[:, :, 1] = side
    basis[:, :, 3] = -side
    basis[1] *= 1.5  # 1.2 in total: enough
    result = wrench_in_span(basis, GRAVITY_TARGET, 2, 1e-6)
    assert result.resists.tolist() == [False, True] and result.decided.all()
    np.testing.assert_allclose(result.lower[0], 0.2, atol=1e-9)  # the distance from the target
    assert result.residual[1] <= 1e-6
    # the tolerance decides around that distance, from either side
    assert wrench_in_span(basis[:1], GRAVITY_TARGET, 2, 0.19).resists.tolist() == [False]
    near = wrench_in_span(basis[:1], GRAVITY_TARGET, 2, 0.21)
    assert near.resists.tolist() == [True] and 0.2 - 1e-9 <= near.residual[0] <= 0.21


def test_geometric_candidates_only_ever_prove_true_resistance():
    for problems in _problems(seed=5):
        basis = problems.basis()
        candidates = jaw_candidates(
            problems.points, problems.inward_normals, problems.center_of_mass,
            problems.friction, problems.torsion, problems.load,
        )
        found = np.all(np.isfinite(candidates), axis=1)
        assert found.any()
        residuals = candidate_residuals(basis, GRAVITY_TARGET, 2, candidates)
        assert np.all(residuals[found] < 1e-9)  # every candidate balances gravity exactly
        assert np.all(wrench_in_span(basis, GRAVITY_TARGET, 2, 0.01).resists[found])


def test_the_vectorised_elimination_solves_like_numpy():
    rng = np.random.default_rng(3)
    points = rng.normal(size=(500, 7, 6))  # 7 points in 6-D: singular Gram matrices, as in the solver
    points[:100, 4:] = 0.0  # corrals with empty slots, decoupled as in the solver
    rhs = rng.normal(size=(500, 7))
    diagonal = np.arange(7)
    for regularisation in (1e-6, 1e-13):  # well conditioned, and the solver's nearly singular case
        gram = points @ points.transpose(0, 2, 1)
        scale = regularisation * np.trace(gram, axis1=1, axis2=2)[:, None]
        gram[:, diagonal, diagonal] += np.where(points.any(axis=2), scale, 1.0)
        solved = spd_solve(gram.transpose(1, 2, 0).copy(), rhs.T.copy()).T
        if regularisation > 1e-10:
            np.testing.assert_allclose(solved, np.linalg.solve(gram, rhs[..., None])[..., 0], rtol=1e-7, atol=1e-9)
        error = np.linalg.norm((gram @ solved[..., None])[..., 0] - rhs, axis=1)
        assert np.all(error <= 1e-14 * np.linalg.norm(gram, axis=(1, 2)) * np.linalg.norm(solved, axis=1))


def test_tangent_frames_with_coordinates_first_match_the_default_layout():
    rng = np.random.default_rng(4)
    normals = np.concatenate([rng.normal(size=(50, 3)), [[0.0, 0.1, -1.0], [0.0, 0.0, 1.0]]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    t1, t2 = tangent_frames(normals)
    first = tangent_frames(normals.T.copy(), axis=0)
    np.testing.assert_array_equal(first[0].T, t1)
    np.testing.assert_array_equal(first[1].T, t2)
    np.testing.assert_allclose(np.cross(t1, t2), normals, atol=1e-12)  # right-handed
    assert np.all(np.abs(t1[np.abs(normals[:, 2]) <= 0.99, 2]) < 1e-15)  # horizontal unless the normal is vertical


def test_candidate_residuals_reject_nan_negative_and_over_budget_coefficients():
    basis = np.zeros((4, 6, 4))
    basis[:, 2, :] = 1.0  # every column pushes straight up
    x = np.array([[0.5, 0.0, 0.5, 0.0], [np.nan, 0.0, 0.5, 0.0], [-0.1, 0.6, 0.5, 0.0], [0.6, 0.5, 0.0, 0.0]])
    residuals = candidate_residuals(basis, GRAVITY_TARGET, 2, x)
    assert residuals[0] == 0.0 and np.all(np.isinf(residuals[1:]))


def test_the_oracle_is_registered_and_takes_the_gripper_first():
    (spec,) = tslp_register_oracles()
    assert spec.name == "wrench"
    built = spec.build(yumi(), n_trials="10")
    assert isinstance(built, RobustWrenchOracle) and built.n_trials == 10
    assert built.quality(box(), grasps([0.0, 0.0, 0.025], X), seed=0).shape == (1,)


def test_bad_inputs_raise_input_errors():
    with pytest.raises(InputError, match="n_trials"):
        RobustWrenchOracle(yumi(), n_trials=0)
    with pytest.raises(InputError, match="residual_tolerance"):
        RobustWrenchOracle(yumi(), residual_tolerance="tight")
    with pytest.raises(InputError, match="parallel-jaw gripper"):
        RobustWrenchOracle(object())
    o = RobustWrenchOracle(yumi())
    with pytest.raises(InputError, match="mass"):
        o.quality(box(mass=0.0), grasps([0.0, 0.0, 0.025], X), seed=0)
    with pytest.raises(InputError, match="parallel-jaw"):
        o.quality(box(), SuctionGrasps(np.zeros((1, 3)), np.tile(DOWN, (1, 1))), seed=0)


HAND_GEOMETRY = ("max_opening", "min_opening", "force_limit", "finger_radius", "finger_depth", "friction", "soft_finger_radius")


class ThirdPartyHand:
    """A parallel-jaw hand written outside tslp: it satisfies the core protocol by delegation,
    without importing or subclassing tslp_grippers' class."""

    def __init__(self, inner):
        self._inner = inner
        self.name, self.kind = "third-party-hand", "parallel-jaw"
        for attribute in HAND_GEOMETRY:
            setattr(self, attribute, getattr(inner, attribute))

    def grasp_arrays(self, grasps):
        return self._inner.grasp_arrays(grasps)

    def contacts(self, placed, grasps):
        return self._inner.contacts(placed, grasps)

    def collides(self, placed, grasps):
        return self._inner.collides(placed, grasps)

    def torsion_coefficient(self, friction):
        return self._inner.torsion_coefficient(friction)


def test_a_third_party_parallel_jaw_hand_gets_the_same_truth_as_the_built_in_one():
    batch = grasps([[0.0, 0.0, 0.025], [0.0, 0.03, 0.025], [0.01, 0.0, 0.04]], [X, X, [1.0, 1.0, 0.0]])
    built_in = RobustWrenchOracle(yumi(), n_trials=50).quality(box(), batch, seed=3)
    theirs = RobustWrenchOracle(ThirdPartyHand(yumi()), n_trials=50).quality(box(), batch, seed=3)
    np.testing.assert_array_equal(theirs, built_in)


def test_a_hand_without_the_contact_model_is_told_which_members_it_lacks():
    inner = yumi()
    geometry = {a: getattr(inner, a) for a in HAND_GEOMETRY}
    hand = SimpleNamespace(name="third-party-hand", kind="parallel-jaw", grasp_arrays=inner.grasp_arrays,
                           contacts=inner.contacts, **geometry)
    with pytest.raises(InputError, match=r"'third-party-hand' is not one: it lacks collides, torsion_coefficient"):
        RobustWrenchOracle(hand)


def test_the_oracle_depends_on_the_core_protocol_and_not_on_the_gripper_plugin():
    code = "import sys, tslp_wrench.oracle; print('tslp_grippers' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "False"
