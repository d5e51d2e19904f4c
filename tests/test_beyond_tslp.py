"""Policies beyond a fixed prior strength: tslp-mix, tslp-eb, ttts and tslp-kernel."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import betaln

from tslp_core.armfile import load_arm_file
from tslp_core.bandit import EvaluationProtocol, rollout
from tslp_core.components import build_policy
from tslp_core.errors import InputError
from tslp_core.experiment import run_experiment
from tslp_core.types import BanditProblem
from tslp_policies.empirical_bayes import most_likely_strength, strength_grid
from tslp_policies.kernel import kernel_weights

PROTOCOL = EvaluationProtocol(steps=120, eval_every=10, eval_samples=20)


def synthetic(strength: float, runs: int = 6, arms: int = 30, seed: int = 0):
    """q and p (runs, arms) with p ~ Beta(S q, S (1 - q)), and grasp-like features."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(0.05, 0.95, (runs, arms))
    p = rng.beta(strength * q, strength * (1 - q))
    angle = rng.uniform(0, np.pi, (runs, arms))
    features = np.concatenate([rng.normal(0, 0.006, (runs, arms, 3)),
                               np.stack([np.cos(angle), np.sin(angle), 0 * angle], axis=2),
                               np.full((runs, arms, 1), 0.05)], axis=2)
    return q, p, features


def play(reference: str, q, p, features=None, seed: int = 3):
    policy, spec = build_policy(reference)
    uniforms = np.random.default_rng(1).random((PROTOCOL.steps, len(q)))
    problem = BanditProblem(prior=q, truth=p if spec.uses_truth else None, features=features)
    return rollout(policy, problem, p, PROTOCOL, policy_rng=np.random.default_rng(seed), reward_uniforms=uniforms,
                   keep_history=True), policy


def assert_same_rollouts(first, second):
    np.testing.assert_array_equal(first.pulls, second.pulls)
    np.testing.assert_array_equal(first.curves, second.curves)
    np.testing.assert_array_equal(first.posterior_means, second.posterior_means)
    np.testing.assert_array_equal(first.history, second.history)


@pytest.mark.parametrize("strength", [0, 5, 50])
def test_tslp_mix_with_one_strength_is_tslp_with_that_strength_draw_for_draw(strength):
    q, p, _ = synthetic(10)
    mixed, _ = play(f"tslp-mix:strengths={strength}", q, p)
    plain, _ = play(f"ts:S={strength}", q, p)
    assert_same_rollouts(mixed, plain)


def test_tslp_mix_weights_are_the_exact_posterior_over_strengths():
    q, p, _ = synthetic(20, runs=3)
    _, policy = play('tslp-mix:strengths="2,20,200"', q, p)
    s, f = policy.successes, policy.failures
    strengths = np.array([2.0, 20.0, 200.0])
    a = strengths[:, None, None] * np.clip(q, 0.01, 0.99)
    b = strengths[:, None, None] * (1 - np.clip(q, 0.01, 0.99))
    log_evidence = (betaln(a + s, b + f) - betaln(a, b)).sum(axis=2).T  # (runs, C)
    exact = np.exp(log_evidence - log_evidence.max(axis=1, keepdims=True))
    np.testing.assert_allclose(policy.weights(), exact / exact.sum(axis=1, keepdims=True), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("strength", [3.0, 10.0, 40.0])
def test_tslp_eb_recovers_a_known_strength_within_a_factor_of_1_5(strength):
    """Arm sets drawn from Beta(S q, S (1 - q)), 20 rewards per arm: the median estimate over
    200 arm sets of 100 arms lies within a factor 1.5 of the true S."""
    rng = np.random.default_rng(7)
    q = rng.uniform(0.05, 0.95, (200, 100))
    p = rng.beta(strength * q, strength * (1 - q))
    successes = rng.binomial(20, p).astype(float)
    estimate = most_likely_strength(q, successes, 20.0 - successes, strength_grid(0.5, 500, 81))
    assert strength / 1.5 <= np.median(estimate) <= strength * 1.5


def test_tslp_eb_uses_the_strength_its_estimator_gives_for_the_rewards_seen():
    q, p, _ = synthetic(40, runs=4, arms=20)
    _, policy = play("tslp-eb:every=10", q, p)
    expected = most_likely_strength(np.clip(q, 0.01, 0.99), policy.successes, policy.failures, policy.grid)
    np.testing.assert_array_equal(policy.strength, expected)
    np.testing.assert_allclose(policy.alpha, expected[:, None] * np.clip(q, 0.01, 0.99) + policy.successes)


def test_tslp_kernel_with_zero_width_is_tslp_draw_for_draw():
    q, p, features = synthetic(10)
    kernel, _ = play("tslp-kernel:width=0,S=5", q, p, features)
    plain, _ = play("ts:S=5", q, p)
    assert_same_rollouts(kernel, plain)


def test_tslp_kernel_shares_a_reward_with_near_grasps_only():
    features = np.zeros((1, 3, 7))
    features[0, :, 3] = 1.0  # every axis along x
    features[0, 1, 0] = 0.002  # 2 mm from arm 0
    features[0, 2, 0] = 0.05  # 5 cm away
    weights = kernel_weights(features, width=0.004, angle_width=0.2, share=0.5)[0]
    assert weights[0, 0] == 1.0 and weights[0, 1] == pytest.approx(0.5 * np.exp(-0.125)) and weights[0, 2] == 0.0


def test_tslp_kernel_without_features_says_what_it_needs(tmp_path):
    path = tmp_path / "arms.npz"
    np.savez(path, q=np.full((1, 5), 0.5), p=np.full((1, 5), 0.4))
    with pytest.raises(InputError, match="tslp-kernel needs the arms' grasp features"):
        run_experiment(load_arm_file(path), ["tslp-kernel"], n_runs=2, protocol=PROTOCOL)


def test_an_arm_file_carries_features_to_the_kernel_policy(tmp_path):
    q, p, features = synthetic(10, runs=2, arms=8)
    path = tmp_path / "arms.npz"
    np.savez(path, q=q, p=p, features=features)
    arm_sets = load_arm_file(path)
    np.testing.assert_array_equal(arm_sets[1].features, features[1])
    report = run_experiment(arm_sets, ["tslp-kernel", "tslp-5"], n_runs=2, protocol=PROTOCOL)
    assert set(report.results) == {"tslp-kernel", "tslp-5"}


def test_an_arm_file_with_features_of_the_wrong_shape_is_refused(tmp_path):
    path = tmp_path / "arms.npz"
    np.savez(path, q=np.full((2, 5), 0.5), p=np.full((2, 5), 0.4), features=np.zeros((2, 4, 7)))
    with pytest.raises(InputError, match=r"features have shape \(2, 4, 7\); expected \(n_sets, K, F\) = \(2, 5, F\)"):
        load_arm_file(path)


def test_ttts_explores_a_challenger_while_learning_and_recommends_the_leader():
    q, p, _ = synthetic(10, runs=4, arms=10)
    result, policy = play("ttts:leader_share=0.5", q, p)
    leader_only, _ = play("ttts:leader_share=1.0", q, p)
    def top_share(r):  # share of the last 60 pulls that went to each run's most pulled arm
        late = r.pulls[:, -60:]
        return np.mean([np.bincount(row).max() / len(row) for row in late])

    assert top_share(result) < 0.7 < top_share(leader_only)  # half the pulls go to challengers
    actions = policy.sample_actions(200, np.random.default_rng(0))
    best = policy.posterior_mean().argmax(axis=1)
    assert np.mean(actions == best[:, None]) > 0.5  # evaluations follow the leader


@pytest.mark.parametrize("reference, message", [
    ("tslp-mix:strengths=abc", "tslp-mix: strengths must be numbers separated by ',' or '/', got 'abc'"),
    ('tslp-mix:strengths="5,5"', "tslp-mix: strengths must be distinct finite numbers >= 0, got '5,5'"),
    ("tslp-eb:min_strength=10,max_strength=5", "tslp-eb: need 0 < min_strength < max_strength, got 10 and 5"),
    ("ttts:leader_share=0", "ttts: leader_share must lie in (0, 1], got 0"),
    ("tslp-kernel:share=2", "tslp-kernel: share must lie in [0, 1], got 2"),
])
def test_bad_parameters_are_one_line(reference, message):
    with pytest.raises(InputError) as caught:
        build_policy(reference)
    assert str(caught.value) == message


def test_a_policy_that_refuses_the_arms_fails_before_any_other_policy_runs(tmp_path, monkeypatch):
    import tslp_core.experiment as experiment

    path = tmp_path / "arms.npz"
    np.savez(path, q=np.full((1, 5), 0.5), p=np.full((1, 5), 0.4))
    ran = []
    monkeypatch.setattr(experiment, "run_units", lambda units, *a, **k: ran.append(units))
    with pytest.raises(InputError, match="tslp-kernel needs the arms' grasp features"):
        run_experiment(load_arm_file(path), ["tslp-5", "tslp-kernel"], n_runs=2, protocol=PROTOCOL)
    assert ran == []
