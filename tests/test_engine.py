"""The rollout engine and the paper's policies behave as the method says they must."""

import re

import numpy as np
import pytest

from tslp_core.bandit import EvaluationProtocol, RolloutUnit, run_unit, run_units
from tslp_core.errors import InputError
from tslp_core.metrics import score_stats

FAST = EvaluationProtocol(steps=200, eval_every=10, eval_samples=50)


def scores(policy, q, p, runs=50, protocol=FAST, seed=0):
    return run_unit(RolloutUnit(policy, np.asarray(q), np.asarray(p)), runs, protocol, seed).scores


def test_protocol_has_51_evaluations_scaled_to_100():
    protocol = EvaluationProtocol()
    assert len(protocol.eval_steps) == 51
    assert protocol.eval_steps[0] == 0 and protocol.eval_steps[-1] == 500
    assert protocol.scale * 51 == pytest.approx(100)


def test_result_shapes(arm_problem):
    q, p = arm_problem
    result = run_unit(RolloutUnit("tslp-5", q, p), 7, EvaluationProtocol(), 0, keep_history=True)
    assert result.curves.shape == (7, 51)
    assert result.pulls.shape == (7, 500)
    assert result.posterior_means.shape == (7, 20)
    assert result.history.shape == (51, 7, 20)
    np.testing.assert_allclose(result.scores, result.curves.sum(axis=1) * 100 / 51)


def test_oracle_scores_100_times_best_p(arm_problem):
    q, p = arm_problem
    np.testing.assert_allclose(scores("oracle", q, p), 100 * p.max())


def test_greedy_scores_100_times_p_of_best_prior(arm_problem):
    q, p = arm_problem
    np.testing.assert_allclose(scores("greedy", q, p), 100 * p[np.argmax(q)])


def test_greedy_breaks_ties_at_random():
    q = np.array([0.9, 0.9, 0.1])
    p = np.array([1.0, 0.0, 0.5])
    # Half the evaluation actions go to each tied arm: score near 50, not 100 or 0.
    assert scores("greedy", q, p, runs=20).mean() == pytest.approx(50, abs=5)


def test_huge_prior_strength_behaves_like_greedy(arm_problem):
    q, p = arm_problem
    ts = scores("ts:S=1000000", q, p)
    greedy = scores("greedy", q, p)
    assert abs(ts.mean() - greedy.mean()) < 1.0


def test_exact_prior_helps_thompson_sampling():
    rng = np.random.default_rng(3)
    p = rng.uniform(0.0, 0.8, (5, 100))
    q = p  # ranks the arms exactly like the truth
    tslp = np.concatenate([scores("tslp-5", q[i], p[i], runs=10, seed=i) for i in range(5)])
    uniform = np.concatenate([scores("ts-uniform", q[i], p[i], runs=10, seed=i) for i in range(5)])
    assert tslp.mean() > uniform.mean() + 5
    assert score_stats(tslp).ci_low > score_stats(uniform).ci_high


def reference_thompson(q, p, strength, protocol, rng):
    """A plain one-run, one-arm-at-a-time Thompson sampler, the way textbook code writes it."""
    qc = np.clip(q, 0.01, 0.99)
    alpha = [strength * x if strength else 1.0 for x in qc]
    beta = [strength * (1 - x) if strength else 1.0 for x in qc]
    total = 0.0
    for t in range(protocol.steps + 1):
        if t % protocol.eval_every == 0:
            chosen = []
            for _ in range(protocol.eval_samples):
                draws = [rng.beta(a, b) for a, b in zip(alpha, beta)]
                chosen.append(p[int(np.argmax(draws))])
            total += float(np.mean(chosen))
        if t == protocol.steps:
            break
        draws = [rng.beta(a, b) for a, b in zip(alpha, beta)]
        k = int(np.argmax(draws))
        reward = float(rng.random() < p[k])
        alpha[k] += reward
        beta[k] += 1 - reward
    return total * protocol.scale


def test_engine_agrees_in_distribution_with_a_per_run_loop():
    rng = np.random.default_rng(11)
    p = rng.uniform(0.1, 0.7, 8)
    q = np.clip(p[::-1], 0, 1)  # a misleading prior, so learning matters
    protocol = EvaluationProtocol(steps=60, eval_every=10, eval_samples=20)
    engine = score_stats(scores("tslp-5", q, p, runs=300, protocol=protocol))
    loop_rng = np.random.default_rng(12)
    loop = score_stats([reference_thompson(q, p, 5, protocol, loop_rng) for _ in range(300)])
    assert abs(engine.mean - loop.mean) < (engine.ci_high - engine.ci_low) / 2 + (loop.ci_high - loop.ci_low) / 2


@pytest.mark.parametrize("policy", ["ucb1", "ucb1:S=5", "bayes-ucb", "epsilon-greedy", "ts-uniform"])
def test_learning_policies_improve_on_a_clear_problem(policy):
    p = np.full(10, 0.1)
    p[4] = 0.9
    q = np.full(10, 0.5)
    result = run_unit(RolloutUnit(policy, q, p), 20, EvaluationProtocol(steps=300), 0)
    assert result.curves[:, -1].mean() > result.curves[:, 0].mean() + 0.3
    assert np.mean(result.pulls[:, -50:] == 4) > 0.7


def test_same_seed_same_arrays_whatever_the_process_count_or_order(arm_problem):
    q, p = arm_problem
    units = [RolloutUnit(name, q, p, (s,)) for s in range(2) for name in ("tslp-5", "ucb1", "greedy")]
    one = run_units(units, 5, FAST, 42, workers=1)
    two = run_units(units, 5, FAST, 42, workers=2)
    backwards = run_units(units[::-1], 5, FAST, 42, workers=1)[::-1]
    for a, b, c in zip(one, two, backwards):
        for field in ("curves", "scores", "posterior_means", "pulls"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
            np.testing.assert_array_equal(getattr(a, field), getattr(c, field))
    other_seed = run_units(units[:1], 5, FAST, 43)[0]
    assert not np.array_equal(one[0].pulls, other_seed.pulls)


def test_policies_share_reward_draws(arm_problem):
    """Common random numbers: UCB1 is deterministic given its rewards, so two names for the same
    UCB1 (hence two different policy streams) pull identical arms only if their rewards agree."""
    _, p = arm_problem
    q = np.linspace(0.2, 0.8, len(p))  # no ties, so UCB1 never needs its own random stream
    a = run_unit(RolloutUnit("ucb1:S=5", q, p), 5, FAST, 0)
    b = run_unit(RolloutUnit("ucb1:S=5.0", q, p), 5, FAST, 0)
    np.testing.assert_array_equal(a.pulls, b.pulls)
    other_set = run_unit(RolloutUnit("ucb1:S=5", q, p, (1,)), 5, FAST, 0)
    assert not np.array_equal(a.pulls, other_set.pulls)


@pytest.mark.parametrize("field", ["steps", "eval_every", "eval_samples"])
def test_protocol_rejects_non_positive_values(field):
    with pytest.raises(InputError, match=field.replace("_", "-")):
        EvaluationProtocol(**{field: 0})


@pytest.mark.parametrize("bad", [0, -3, 2.0, True, "5", None])
def test_counts_must_be_whole_numbers_of_at_least_one(bad):
    with pytest.raises(InputError, match=rf"^workers must be an integer >= 1, got {re.escape(repr(bad))}$"):
        run_units([], 10, FAST, 0, workers=bad)


def test_numpy_integers_count_as_whole_numbers():
    assert EvaluationProtocol(steps=np.int64(20)).steps == 20
    assert run_units([], 10, FAST, 0, workers=np.int32(2)) == []
