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
4. no finger hits the object or the table on its way in (:meth:`ParallelJawGripper.collides`):
   in every trial by default, or only once at the unperturbed grasp (``collision_check=
   "nominal"``, as Dex-Net's ``tools/generate_gqcnn_dataset.py`` does).

The defaults are tslp's (:data:`tslp_wrench.presets.DEFAULTS`); ``preset="dexnet"`` takes every
value of Dex-Net's robust metric instead (:data:`tslp_wrench.presets.PRESETS`, with the file and
key of each), and ``docs/dexnet_parameters.md`` compares the two. The defaults depart from
Dex-Net (``test/config.yaml`` in BerkeleyAutomation/dex-net, ``robust_ferrari_canny``) where:

- translation: Dex-Net has ``sigma_grasp_trans_{x,y,z}: 0.005`` m, tslp 0.0025 m. tslp's objects
  are rescaled the Dex-Net way to a 4 cm smallest dimension for the 5 cm YuMi opening, which
  leaves about 5 mm per side; with a 5 mm sigma a finger lands on the object in a large share of
  trials and the best of 100 sampled grasps has a median p of 0.58 on the test split (0.92 with
  2.5 mm), far from the near-certain best grasps behind the paper's ground-truth score of 94.5.
  Dex-Net also moves the object (``sigma_obj_trans_{x,y,z}: 0.01``); tslp's default does not.
- rotation: the object's ``sigma_obj_rot_{x,y,z}: 0.01`` rad dominates the gripper's
  ``sigma_grasp_rot_{x,y,z}: 0.001``; both turn the grasp relative to the object, so the grasp
  frame is rotated with 0.01 rad (the object itself stays put, resting on the table).
- friction: ``sigma_friction_coef: 0.1`` around ``friction_coef: 0.5``, read as a standard
  deviation; Dex-Net's ``ParamsGaussianRV`` uses it as a variance (sigma 0.32).
- mass: the object's own (Dex-Net: ``default_mass: 1.0`` kg for every object).
- torsion: a uniform-pressure disc, ``2/3 * mu * r`` (Dex-Net: ``pi * r**2 * mu``, see
  :func:`tslp_wrench.basis.dexnet_torsion_coefficient`).
- torque scaling: torques are divided by half the median bounding-box side, Dex-Net's fallback
  ``1 / median(bounding box max)`` when no ``torque_scaling`` is configured (its test
  configuration sets 1000 per metre); the tolerance is 1 % of the weight (Dex-Net: a squared
  residual below ``wrench_norm_thresh: 0.001`` N^2).

**Object noise.** Dex-Net's ``GraspableObjectPoseGaussianRV`` moves the mesh and puts the
centre of mass at the moved object-frame origin, so the centre of mass moves with the object.
Moving the object by t relative to the grasp is then the same, for contacts, normals and the
centre of mass, as moving the grasp by -t, and the two translations add: the grasp centre is
shifted with the standard deviation ``hypot(translation_sigma, object_translation_sigma)``. With
``collision_check="every-trial"`` that shift also moves the fingers relative to the table,
although a real object resting on it would not sink into it; Dex-Net's preset checks collisions
at the nominal grasp only, where this does not arise.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tslp_core.errors import InputError
from tslp_core.protocols import ParallelJawGripper, missing_members
from tslp_core.types import FloatArray, ParallelJawGrasps, PlacedObject
from tslp_wrench.basis import closing_within_cone, dexnet_torsion_coefficient
from tslp_wrench.perturb import perturbed_trials
from tslp_wrench.presets import DEFAULTS, PRESETS
from tslp_wrench.problems import WrenchProblems


def take(grasps: ParallelJawGrasps, index: FloatArray) -> ParallelJawGrasps:
    """The grasps at ``index`` (world-frame arrays only)."""
    return ParallelJawGrasps(
        center=grasps.center[index], axis=grasps.axis[index],
        approach=grasps.approach[index], opening=grasps.opening[index],
    )


class RobustWrenchOracle:
    """p = P(the grasp resists gravity) under Gaussian grasp-pose and friction noise.

    A value left at None takes the preset's, then tslp's default (:mod:`tslp_wrench.presets`).

    :param n_trials: perturbed trials per grasp; p is the share that hold (default 25)
    :param translation_sigma: standard deviation of the grasp centre's offset, in metres (0.0025)
    :param rotation_sigma: standard deviation of the grasp's rotation, in radians (0.01)
    :param friction_sigma: standard deviation of the friction coefficient (0.1)
    :param residual_tolerance: largest unbalanced wrench, as a share of the weight, that still
        counts as resisted (0.01)
    :param gravity: gravitational acceleration in m/s^2 (9.81)
    :param mass: the load's mass in kg (None: the object's own)
    :param friction_mean: mean friction coefficient (None: the gripper's friction)
    :param object_translation_sigma: standard deviation of the object's offset, in metres (0)
    :param torque_scaling: 1/m factor making torques commensurate with forces (None: 2 / the
        median bounding-box side)
    :param collision_check: "every-trial" or "nominal" (once, at the unperturbed grasp)
    :param torsion: "disc" (the gripper's torsion_coefficient) or "dexnet" (pi r^2 mu)
    :param preset: "dexnet" sets every value not given to Dex-Net's (docs/dexnet_parameters.md)
    """

    def __init__(
        self,
        gripper: ParallelJawGripper,
        n_trials: int | None = None,
        translation_sigma: float | None = None,
        rotation_sigma: float | None = None,
        friction_sigma: float | None = None,
        residual_tolerance: float | None = None,
        gravity: float | None = None,
        mass: float | None = None,
        friction_mean: float | None = None,
        object_translation_sigma: float | None = None,
        torque_scaling: float | None = None,
        collision_check: str | None = None,
        torsion: str | None = None,
        preset: str | None = None,
    ) -> None:
        missing = missing_members(gripper, ParallelJawGripper)
        if missing or gripper.kind != "parallel-jaw":
            lacks = f"it lacks {', '.join(missing)}" if missing else f"its kind is {gripper.kind!r}"
            raise InputError(
                f"the wrench oracle needs a parallel-jaw gripper (tslp_core.protocols.ParallelJawGripper), "
                f"but {getattr(gripper, 'name', type(gripper).__name__)!r} is not one: {lacks}"
            )
        self.gripper = gripper
        if preset is not None and preset not in PRESETS:
            raise InputError(f"wrench oracle: unknown preset {preset!r}; choose one of {', '.join(PRESETS)}")
        # every setting is a parameter of its own (the CLI lists them from this signature)
        given = {name: value for name, value in locals().items() if name in DEFAULTS and value is not None}
        settings = {**DEFAULTS, **PRESETS.get(preset, {}), **given}
        for name, value in settings.items():
            setattr(self, name, _checked(name, value))
        if self.torsion == "dexnet" and not hasattr(gripper, "soft_finger_radius"):
            raise InputError(
                f"wrench oracle: torsion='dexnet' needs the gripper's soft_finger_radius, which "
                f"{getattr(gripper, 'name', gripper)!r} lacks: use torsion='disc'"
            )

    def quality(
        self, placed: PlacedObject, grasps: ParallelJawGrasps, *, seed: int | np.random.SeedSequence
    ) -> FloatArray:
        """(N,) fraction of the perturbed trials of each grasp that succeed; same seed, same p."""
        center, axis, approach, opening = self.gripper.grasp_arrays(grasps)
        self._check_object(placed)
        if len(center) == 0:
            return np.zeros(0)
        friction = self.gripper.friction if self.friction_mean is None else self.friction_mean
        trials, mu = perturbed_trials(
            center, axis, approach, opening, friction, self.n_trials,
            math.hypot(self.translation_sigma, self.object_translation_sigma), self.rotation_sigma,
            self.friction_sigma, np.random.default_rng(seed),
        )
        every_trial = self.collision_check == "every-trial"
        success = self.trial_success(placed, trials, mu, check_collisions=every_trial)
        p = success.reshape(len(center), self.n_trials).mean(axis=1)
        if not every_trial:
            p[self.gripper.collides(placed, grasps)] = 0.0
        return p

    def trial_success(
        self, placed: PlacedObject, trials: ParallelJawGrasps, friction: FloatArray, *, check_collisions: bool = True
    ) -> FloatArray:
        """(M,) bool: which of M (already perturbed) grasps, each with its own mu, succeed;
        ``check_collisions=False`` leaves out step 4."""
        success = np.zeros(len(trials), dtype=bool)
        problems = self.wrench_problems(placed, trials, friction)
        if len(problems) == 0:
            return success
        held = problems.index[problems.decide(self.residual_tolerance).resists]
        if check_collisions:
            held = held[~self.gripper.collides(placed, take(trials, held))]
        success[held] = True
        return success

    def wrench_problems(self, placed: PlacedObject, trials: ParallelJawGrasps, friction: FloatArray) -> WrenchProblems:
        """Steps 1-2 for M trials, and the step-3 problems of the trials that pass them."""
        contacts = self.gripper.contacts(placed, trials)
        index = np.flatnonzero(contacts.valid)
        closing = np.stack([trials.axis[index], -trials.axis[index]], axis=1)
        index = index[closing_within_cone(closing, -contacts.normals[index], friction[index])]
        m = len(index)
        if self.torsion == "dexnet":
            torsion = dexnet_torsion_coefficient(friction[index], self.gripper.soft_finger_radius)
        else:
            torsion = self.gripper.torsion_coefficient(friction[index])
        if self.torque_scaling is None:
            torque_length = 0.5 * float(np.median(placed.mesh.extents))
        else:
            torque_length = 1.0 / self.torque_scaling
        mass = placed.mass if self.mass is None else self.mass
        return WrenchProblems(
            index=index,
            points=contacts.points[index],
            inward_normals=-contacts.normals[index],
            friction=friction[index],
            torsion=torsion,
            center_of_mass=np.tile(np.asarray(placed.center_of_mass, dtype=float), (m, 1)),
            torque_length=np.full(m, torque_length),
            load=np.full(m, mass * self.gravity / self.gripper.force_limit),
        )

    def _check_object(self, placed: PlacedObject) -> None:
        """The object's centre of mass, and its mass unless the oracle's ``mass`` replaces it."""
        try:
            mass = float(placed.mass) if self.mass is None else self.mass
            com = np.asarray(placed.center_of_mass, dtype=float)
        except (TypeError, ValueError):
            mass, com = float("nan"), np.full(3, np.nan)
        if not (np.isfinite(mass) and mass > 0):
            raise InputError(
                f"object {placed.name!r} has mass {placed.mass!r}: the wrench oracle needs a mass > 0 kg "
                "(or pass wrench:mass=...)"
            )
        if com.shape != (3,) or not np.isfinite(com).all():
            raise InputError(
                f"object {placed.name!r} has centre of mass {placed.center_of_mass!r}: give three finite coordinates"
            )


_CHOICES = {"collision_check": ("every-trial", "nominal"), "torsion": ("disc", "dexnet")}
_OPTIONAL = ("mass", "friction_mean", "torque_scaling")  # None keeps the object's or gripper's own
_RULES = {
    "n_trials": (int, lambda v: v >= 1, ">= 1"),
    "translation_sigma": (float, lambda v: v >= 0, ">= 0"),
    "rotation_sigma": (float, lambda v: v >= 0, ">= 0"),
    "friction_sigma": (float, lambda v: v >= 0, ">= 0"),
    "residual_tolerance": (float, lambda v: v > 0, "> 0"),
    "gravity": (float, lambda v: v > 0, "> 0"),
    "mass": (float, lambda v: v > 0, "> 0 kg"),
    "friction_mean": (float, lambda v: v >= 0, ">= 0"),
    "object_translation_sigma": (float, lambda v: v >= 0, ">= 0"),
    "torque_scaling": (float, lambda v: v > 0, "> 0 per metre"),
}


def _checked(name: str, value: Any) -> Any:
    """One oracle setting, converted from a number or a command-line string and checked."""
    if name in _CHOICES:
        if value not in _CHOICES[name]:
            raise InputError(f"wrench oracle: {name}={value!r} is not one of {', '.join(_CHOICES[name])}")
        return value
    if value is None and name in _OPTIONAL:
        return None
    kind, ok, rule = _RULES[name]
    try:
        number = kind(value)
    except (TypeError, ValueError):
        raise InputError(f"wrench oracle: {name}={value!r} is not a number") from None
    if not (np.isfinite(number) and ok(number)) or (kind is int and number != float(value)):
        whole = " (an integer)" if kind is int else ""
        raise InputError(f"wrench oracle: {name}={value!r} must be {rule}{whole}")
    return number
