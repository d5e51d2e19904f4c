"""The robust wrench-resistance oracle: the hidden success probability p of a parallel-jaw grasp.

p is the fraction of ``n_trials`` perturbed copies of a grasp (:mod:`tslp_wrench.perturb`) that
succeed. A trial succeeds when, in this order of cheapness:

1. both jaws touch the object before meeting (:meth:`ParallelJawGripper.contacts`);
2. at both contacts the closing direction lies in the friction cone (Dex-Net's slip check);
3. the contacts resist gravity: the wrench ``-w_g = [0, 0, m g; 0, 0, 0]`` (gravity at the centre
   of mass, torques about it) is within ``residual_tolerance * m g`` of the force-limited positive
   span of the soft-finger contact wrenches (:mod:`tslp_wrench.basis`), each contact pushing with
   a normal force plus twist coefficients summing to at most the gripper's force limit
   (Dex-Net's per-finger L1 limit), decided by :class:`tslp_wrench.problems.WrenchProblems`;
4. no finger hits the object or the table on its way in (:meth:`ParallelJawGripper.collides`).

Noise defaults follow Dex-Net's robust metric configuration (``test/config.yaml`` in
BerkeleyAutomation/dex-net, ``robust_ferrari_canny``) except for translation: that file has
``sigma_grasp_trans_{x,y,z}: 0.005`` m, tslp uses 0.0025 m. tslp's objects are rescaled the
Dex-Net way to a 4 cm smallest dimension for the 5 cm YuMi opening, which leaves about 5 mm per
side; with a 5 mm sigma a finger lands on the object in a large share of trials and the best of
100 sampled grasps has a median p of 0.58 on the test split (0.92 with 2.5 mm), far from the
near-certain best grasps behind the paper's ground-truth score of 94.5. Pass
``wrench:translation_sigma=0.005`` for Dex-Net's value. ``sigma_friction_coef: 0.1`` around ``friction_coef: 0.5`` and ``num_quality_samples: 25``. For
rotation that file gives ``sigma_grasp_rot_{x,y,z}: 0.001`` rad for the gripper and
``sigma_obj_rot_{x,y,z}: 0.01`` rad for the object; the object's pose noise moves the grasp
relative to the object just as the gripper's does, so the grasp frame here is rotated with the
larger 0.01 rad (the object itself stays put, resting on the table). Torques are divided by half
the median bounding-box side of the object, Dex-Net's ``1 / median(bounding box max)`` torque
scaling.
"""

from __future__ import annotations

import numpy as np

from tslp_core.errors import InputError
from tslp_core.types import FloatArray, ParallelJawGrasps, PlacedObject
from tslp_grippers.parallel_jaw import ParallelJawGripper
from tslp_wrench.basis import closing_within_cone
from tslp_wrench.perturb import perturbed_trials
from tslp_wrench.problems import WrenchProblems


def take(grasps: ParallelJawGrasps, index: FloatArray) -> ParallelJawGrasps:
    """The grasps at ``index`` (world-frame arrays only)."""
    return ParallelJawGrasps(
        center=grasps.center[index], axis=grasps.axis[index],
        approach=grasps.approach[index], opening=grasps.opening[index],
    )


class RobustWrenchOracle:
    """p = P(the grasp resists gravity) under Gaussian grasp-pose and friction noise.

    ``translation_sigma`` (m), ``rotation_sigma`` (rad) and ``friction_sigma`` are the standard
    deviations of the noise (see the module docstring for their Dex-Net sources); friction is
    centred on ``gripper.friction``. ``residual_tolerance`` is the largest unbalanced wrench, as a
    fraction of the object's weight, that still counts as resisted. ``gravity`` is in m/s^2.
    """

    def __init__(
        self,
        gripper: ParallelJawGripper,
        n_trials: int = 25,
        translation_sigma: float = 0.0025,
        rotation_sigma: float = 0.01,
        friction_sigma: float = 0.1,
        residual_tolerance: float = 0.01,
        gravity: float = 9.81,
    ) -> None:
        needed = ("contacts", "collides", "grasp_arrays", "torsion_coefficient", "friction", "force_limit")
        if getattr(gripper, "kind", None) != "parallel-jaw" or not all(hasattr(gripper, a) for a in needed):
            raise InputError(
                f"the wrench oracle needs a parallel-jaw gripper with a contact model, got "
                f"{getattr(gripper, 'name', gripper)!r}: choose one of yumi, robotiq-85, baxter"
            )
        self.gripper = gripper
        rules = {
            "n_trials": (int, n_trials, lambda v: v >= 1, ">= 1"),
            "translation_sigma": (float, translation_sigma, lambda v: v >= 0, ">= 0"),
            "rotation_sigma": (float, rotation_sigma, lambda v: v >= 0, ">= 0"),
            "friction_sigma": (float, friction_sigma, lambda v: v >= 0, ">= 0"),
            "residual_tolerance": (float, residual_tolerance, lambda v: v > 0, "> 0"),
            "gravity": (float, gravity, lambda v: v > 0, "> 0"),
        }
        for name, (kind, value, ok, rule) in rules.items():
            try:
                number = kind(value)
            except (TypeError, ValueError):
                raise InputError(f"wrench oracle: {name}={value!r} is not a number") from None
            if not (np.isfinite(number) and ok(number)) or (kind is int and number != float(value)):
                whole = " (an integer)" if kind is int else ""
                raise InputError(f"wrench oracle: {name}={value!r} must be {rule}{whole}")
            setattr(self, name, number)

    def quality(
        self, placed: PlacedObject, grasps: ParallelJawGrasps, *, seed: int | np.random.SeedSequence
    ) -> FloatArray:
        """(N,) fraction of the perturbed trials of each grasp that succeed; same seed, same p."""
        center, axis, approach, opening = self.gripper.grasp_arrays(grasps)
        self._check_object(placed)
        if len(center) == 0:
            return np.zeros(0)
        trials, friction = perturbed_trials(
            center, axis, approach, opening, self.gripper.friction, self.n_trials,
            self.translation_sigma, self.rotation_sigma, self.friction_sigma, np.random.default_rng(seed),
        )
        return self.trial_success(placed, trials, friction).reshape(len(center), self.n_trials).mean(axis=1)

    def trial_success(self, placed: PlacedObject, trials: ParallelJawGrasps, friction: FloatArray) -> FloatArray:
        """(M,) bool: which of M (already perturbed) grasps, each with its own mu, succeed."""
        success = np.zeros(len(trials), dtype=bool)
        problems = self.wrench_problems(placed, trials, friction)
        if len(problems) == 0:
            return success
        held = problems.index[problems.decide(self.residual_tolerance).resists]
        success[held[~self.gripper.collides(placed, take(trials, held))]] = True
        return success

    def wrench_problems(self, placed: PlacedObject, trials: ParallelJawGrasps, friction: FloatArray) -> WrenchProblems:
        """Steps 1-2 for M trials, and the step-3 problems of the trials that pass them."""
        contacts = self.gripper.contacts(placed, trials)
        index = np.flatnonzero(contacts.valid)
        closing = np.stack([trials.axis[index], -trials.axis[index]], axis=1)
        index = index[closing_within_cone(closing, -contacts.normals[index], friction[index])]
        m = len(index)
        return WrenchProblems(
            index=index,
            points=contacts.points[index],
            inward_normals=-contacts.normals[index],
            friction=friction[index],
            torsion=self.gripper.torsion_coefficient(friction[index]),
            center_of_mass=np.tile(np.asarray(placed.center_of_mass, dtype=float), (m, 1)),
            torque_length=np.full(m, 0.5 * float(np.median(placed.mesh.extents))),
            load=np.full(m, placed.mass * self.gravity / self.gripper.force_limit),
        )

    @staticmethod
    def _check_object(placed: PlacedObject) -> None:
        try:
            mass = float(placed.mass)
            com = np.asarray(placed.center_of_mass, dtype=float)
        except (TypeError, ValueError):
            mass, com = float("nan"), np.full(3, np.nan)
        if not (np.isfinite(mass) and mass > 0):
            raise InputError(f"object {placed.name!r} has mass {placed.mass!r}: the wrench oracle needs a mass > 0 kg")
        if com.shape != (3,) or not np.isfinite(com).all():
            raise InputError(
                f"object {placed.name!r} has centre of mass {placed.center_of_mass!r}: give three finite coordinates"
            )
