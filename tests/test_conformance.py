"""The plugin conformance kit: every first-party plugin passes it, and deliberately broken
components fail it with a message that says what is wrong."""

from __future__ import annotations

import re
from functools import partial

import numpy as np
import pytest
import trimesh

from tslp_core.errors import InputError
from tslp_core.plugins import get_registry
from tslp_core.testing import (
    ConformanceError,
    check_oracle,
    check_policy,
    check_prior,
    check_sampler,
    gripper_checks,
    object_source_checks,
    oracle_checks,
    parametrize_with_checks,
    policy_checks,
    prior_checks,
    sampler_checks,
)
from tslp_policies.thompson import ThompsonSampling

REGISTRY = get_registry()
FIRST_PARTY = (
    [c for name in REGISTRY.names("policy") for c in policy_checks(name)]
    + [c for name in REGISTRY.names("gripper") for c in gripper_checks(name)]
    + [c for name in REGISTRY.names("sampler") for c in sampler_checks(name)]
    + [c for name in REGISTRY.names("prior") for c in prior_checks(name)]
    + [c for name in REGISTRY.names("oracle") for c in oracle_checks(name)]
    + [c for name in ("procedural", "random-urdfs") for c in object_source_checks(name)]
)


@parametrize_with_checks(FIRST_PARTY)
def test_first_party_plugins_conform(check):
    check()


def test_the_folder_source_conforms(tmp_path):
    trimesh.creation.box(extents=(0.03, 0.04, 0.05)).export(tmp_path / "block.stl")
    for check in object_source_checks("mesh-dir", split=str(tmp_path)):
        check()


# --- deliberately broken policies ------------------------------------------------------------


class GlobalRandom(ThompsonSampling):
    def select(self, rng):
        return np.random.randint(0, self.alpha.shape[1], len(self.alpha))


class LearnsWhileEvaluated(ThompsonSampling):
    def sample_actions(self, n, rng):
        self.alpha += 1.0
        return super().sample_actions(n, rng)


class FloatArms(ThompsonSampling):
    def select(self, rng):
        return super().select(rng).astype(float)


class SharedAcrossRuns(ThompsonSampling):
    def posterior_mean(self):
        return np.broadcast_to(super().posterior_mean().mean(axis=0), self.alpha.shape)


class NoPosterior:
    def reset(self, problem, n_runs): ...
    def select(self, rng): ...
    def update(self, arms, rewards): ...
    def sample_actions(self, n, rng): ...


@pytest.mark.parametrize(("policy", "message"), [
    (GlobalRandom, "fails deterministic_under_a_seed: two fresh policies given the same rng seed"),
    (LearnsWhileEvaluated, "fails sample_actions_leaves_state_alone: calling sample_actions between steps changed"),
    (FloatArms, "fails shapes_and_ranges: select returned float64 of shape (4,); expected integers of shape (4,)"),
    (SharedAcrossRuns, "fails runs_are_independent: changing the rewards of run 0 changed the posterior of other runs"),
    (NoPosterior, "fails protocol: it has no posterior_mean (tslp_core.protocols.Policy)"),
])
def test_a_broken_policy_fails_the_kit_saying_what_is_wrong(policy, message):
    with pytest.raises(ConformanceError, match=re.escape(f"policy {policy.__name__!r} {message}")):
        check_policy(policy if policy is NoPosterior else partial(policy, S=5))


# --- deliberately broken samplers, priors, oracles -------------------------------------------


def built_in_sampler(gripper):
    return REGISTRY.get("sampler", "antipodal").build(gripper)


class TooFew:
    def __init__(self, gripper):
        self.inner = built_in_sampler(gripper)

    def sample(self, observation, n, *, seed):
        grasps = self.inner.sample(observation, n, seed=seed)
        return type(grasps)(center=grasps.center[:3], axis=grasps.axis[:3], approach=grasps.approach[:3],
                            opening=grasps.opening[:3])


class IndexErrorWhenShort(TooFew):
    def sample(self, observation, n, *, seed):
        if n > 100:
            raise IndexError("index 100 is out of bounds")
        return self.inner.sample(observation, n, seed=seed)


@pytest.mark.parametrize(("sampler", "message"), [
    (TooFew, "fails grasps_of_the_gripper_on_the_object: asked for 10 grasps under sensor 'ideal', it returned 3"),
    (IndexErrorWhenShort, "fails too_many_is_an_input_error: .* it raised IndexError .* raise tslp_core.errors.InputError"),
])
def test_a_broken_sampler_fails_the_kit_saying_what_is_wrong(sampler, message):
    with pytest.raises(ConformanceError, match=message):
        check_sampler(sampler)


class Overconfident:
    def score(self, observation, grasps):
        return np.full(len(grasps), 1.5)


class RanksWithinTheBatch:
    def score(self, observation, grasps):
        height = np.asarray(grasps.center)[:, 1]
        return (np.argsort(np.argsort(height)) / max(len(height) - 1, 1)).astype(float)


@pytest.mark.parametrize(("prior", "message"), [
    (Overconfident, r"fails probabilities_per_grasp: score returned values outside \[0, 1\] \(min 1.5, max 1.5\)"),
    (RanksWithinTheBatch, "fails batch_independent: a grasp's q changed with the other grasps in its batch"),
])
def test_a_broken_prior_fails_the_kit_saying_what_is_wrong(prior, message):
    with pytest.raises(ConformanceError, match=f"prior '{prior.__name__}' {message}"):
        check_prior(prior)


class Unseeded:
    def __init__(self, gripper):
        self.inner = REGISTRY.get("oracle", "wrench").build(gripper)

    def quality(self, placed, grasps, *, seed):
        return self.inner.quality(placed, grasps, seed=np.random.randint(1 << 30))


class AnyGraspGoes:
    def __init__(self, gripper): ...

    def quality(self, placed, grasps, *, seed):
        return np.linspace(0.0, 1.0, len(grasps))


@pytest.mark.parametrize(("oracle", "message"), [
    (Unseeded, "fails deterministic_under_a_seed: the same seed gave different p"),
    (AnyGraspGoes, "fails wrong_grasp_kind_is_an_input_error: given suction grasps for a parallel-jaw gripper it returned p"),
])
def test_a_broken_oracle_fails_the_kit_saying_what_is_wrong(oracle, message):
    with pytest.raises(ConformanceError, match=message):
        check_oracle(oracle)


def test_a_source_that_raises_key_error_for_an_unknown_id_fails_the_kit():
    class Dictionary:
        def list_objects(self, split=None):
            return ["a"]

        def load(self, object_id):
            raise {"a": InputError}[object_id]

    failing = [c for c in object_source_checks(Dictionary) if c.name == "unknown_id_is_an_input_error"]
    with pytest.raises(ConformanceError, match="load of an unknown id raised KeyError"):
        failing[0]()
