"""The exact Thompson-sampling action sampler against drawing every arm."""

import numpy as np
import pytest
from scipy import stats
from scipy.special import betaln

from tslp_core.beta_argmax import StepSchedule, _bernoulli_slots, _TailEnvelope, sample_beta_argmax
from tslp_core.types import BanditProblem
from tslp_policies.thompson import ThompsonSampling

POSTERIORS = {
    # alpha, beta per arm; each case reaches a different branch of the sampler
    "all-uniform": ([1.0] * 5, [1.0] * 5),  # every arm drawn in full
    "below-one": ([0.3, 0.5, 0.2, 0.9], [0.8, 0.6, 0.9, 0.95]),  # power-law envelopes
    "mixed": ([0.05, 4.5, 2.0, 30.0, 1.0, 0.7], [4.95, 0.5, 2.0, 12.0, 1.0, 0.3]),
    "peaked": ([300.0, 290.0, 5.0, 1.0, 0.2], [100.0, 100.0, 20.0, 9.0, 3.0]),
    # one strong arm below t 28 % of the time: the tail arms are then drawn below t
    "rare-tails": ([8.0, 1.0, 1.0, 2.0, 0.5, 3.0], [2.0, 6.0, 9.0, 14.0, 7.0, 30.0]),
}


@pytest.mark.parametrize("case", sorted(POSTERIORS))
def test_action_frequencies_match_drawing_every_arm(case):
    alpha, beta = (np.array(x) for x in POSTERIORS[case])
    runs, n = 3000, 100
    actions = sample_beta_argmax(np.tile(alpha, (runs, 1)), np.tile(beta, (runs, 1)), n, np.random.default_rng(1))
    reference = np.random.default_rng(2).beta(alpha, beta, size=(1_000_000, len(alpha))).argmax(axis=1)
    table = np.array([np.bincount(actions.ravel(), minlength=len(alpha)), np.bincount(reference, minlength=len(alpha))])
    table = table[:, table.sum(axis=0) > 0]
    assert stats.chi2_contingency(table)[1] > 1e-3, table


def test_rare_winners_keep_their_probability():
    # arm 1 wins about 1 action in 770: a sampler that skipped tail arms would never pick it
    alpha, beta = np.array([[8.0, 1.0, 3.0]]), np.array([[2.0, 6.0, 30.0]])
    rows = np.repeat(alpha, 4000, axis=0), np.repeat(beta, 4000, axis=0)
    share = (sample_beta_argmax(*rows, 100, np.random.default_rng(3)) == 1).mean()
    expected = (np.random.default_rng(4).beta(alpha[0], beta[0], size=(2_000_000, 3)).argmax(axis=1) == 1).mean()
    assert share == pytest.approx(expected, rel=0.1)


def test_envelope_bounds_the_density_and_its_tail_mass():
    rng = np.random.default_rng(5)
    alpha, beta = rng.uniform(0.05, 40.0, (200, 1)), rng.uniform(0.05, 40.0, (200, 1))
    t = rng.uniform(0.05, 0.95, (200, 1))
    envelope = _TailEnvelope.build(alpha, beta, t)
    assert np.all(np.exp(envelope.log_mass) >= stats.beta.sf(t, alpha, beta) * (1 - 1e-9))
    x = t + (1 - t) * np.linspace(0.0, 0.999, 400)
    log_density = stats.beta.logpdf(x, alpha, beta)
    log_envelope = np.where(
        envelope.power,
        envelope.a_const + (beta - 1) * np.log1p(-x),
        envelope.const + envelope.slope * (x - t),
    ) - betaln(alpha, beta)
    assert np.all(log_envelope >= log_density - 1e-9)


def test_accepted_proposals_are_draws_above_the_threshold():
    alpha, beta, t = np.array([[3.0, 0.6]]), np.array([[9.0, 0.7]]), np.array([[0.55]])
    envelope = _TailEnvelope.build(alpha, beta, t).take((np.zeros(2, dtype=int), np.arange(2)))
    rng = np.random.default_rng(6)
    for arm in range(2):
        pairs = np.full(200_000, arm)
        x, accepted = envelope.propose(pairs, rng)
        truth = stats.beta(alpha[0, arm], beta[0, arm])
        assert accepted.mean() * np.exp(envelope.log_mass[arm]) == pytest.approx(truth.sf(0.55), rel=0.02)
        conditional = lambda v: (truth.cdf(v) - truth.cdf(0.55)) / truth.sf(0.55)
        assert stats.kstest(x[accepted], conditional).pvalue > 1e-3


def test_same_seed_same_actions():
    rng = np.random.default_rng(7)
    alpha, beta = rng.uniform(0.1, 20, (50, 30)), rng.uniform(0.1, 20, (50, 30))
    first = sample_beta_argmax(alpha, beta, 100, np.random.default_rng(8))
    again = sample_beta_argmax(alpha, beta, 100, np.random.default_rng(8))
    np.testing.assert_array_equal(first, again)
    assert first.shape == (50, 100) and first.min() >= 0 and first.max() < 30


def chi_square_p(sample, reference, arms):
    table = np.array([np.bincount(sample, minlength=arms), np.bincount(reference, minlength=arms)])
    return stats.chi2_contingency(table[:, table.sum(axis=0) > 0])[1]


@pytest.mark.parametrize("case", sorted(POSTERIORS))
def test_scheduled_steps_match_drawing_every_arm(case):
    # every step of a block, with the posterior left as it is, is one argmax of fresh draws
    alpha, beta = (np.tile(np.array(x), (2000, 1)) for x in POSTERIORS[case])
    rng = np.random.default_rng(9)
    schedule = StepSchedule(alpha, beta, 20, rng)
    steps = np.stack([schedule.select(alpha, beta, rng) for _ in range(20)])
    assert schedule.done
    reference = np.random.default_rng(10).beta(alpha[0], beta[0], size=(400_000, alpha.shape[1])).argmax(axis=1)
    assert chi_square_p(steps.ravel(), reference, alpha.shape[1]) > 1e-3


def textbook_pulls(alpha, beta, truth, steps, rng):
    """The arm pulled at each step of one run, drawing every arm at every step."""
    alpha, beta = alpha.copy(), beta.copy()
    pulls = []
    for _ in range(steps):
        arm = int(rng.beta(alpha, beta).argmax())
        reward = float(rng.random() < truth[arm])
        alpha[arm] += reward
        beta[arm] += 1.0 - reward
        pulls.append(arm)
    return pulls


@pytest.mark.parametrize("case", ["mixed", "peaked", "rare-tails"])
def test_pulls_with_updates_match_the_textbook_loop(case):
    # pulled arms become dirty mid-block: the arm pulled at each step keeps the textbook law
    alpha0, beta0 = (np.array(x) for x in POSTERIORS[case])
    truth = np.linspace(0.9, 0.1, len(alpha0))
    runs, steps = 4000, 8
    policy = ThompsonSampling()
    policy.reset(BanditProblem(prior=np.full((runs, len(alpha0)), 0.5)), runs)
    policy.alpha, policy.beta = np.tile(alpha0, (runs, 1)), np.tile(beta0, (runs, 1))
    rng = np.random.default_rng(11)
    engine = []
    for _ in range(steps):
        arms = policy.select(rng)
        policy.update(arms, (rng.random(runs) < truth[arms]).astype(float))
        engine.append(arms)
    loop_rng = np.random.default_rng(12)
    loop = np.array([textbook_pulls(alpha0, beta0, truth, steps, loop_rng) for _ in range(runs)]).T
    for step in (0, 3, steps - 1):
        assert chi_square_p(engine[step], loop[step], len(alpha0)) > 1e-3, step


def test_evaluations_leave_the_learning_steps_alone():
    q = np.random.default_rng(13).uniform(0.05, 0.95, (30, 40))
    policies = [ThompsonSampling(S=5) for _ in range(2)]
    for policy in policies:
        policy.reset(BanditProblem(prior=q), 30)
    pulls = []
    for policy, evaluate in zip(policies, (False, True)):
        rng, rewards = np.random.default_rng(14), np.random.default_rng(15)
        arms = []
        for _ in range(45):
            if evaluate:
                policy.sample_actions(50, np.random.default_rng(16))
            arms.append(policy.select(rng))
            policy.update(arms[-1], (rewards.random(30) < 0.5).astype(float))
        pulls.append(np.array(arms))
    np.testing.assert_array_equal(*pulls)


def test_bernoulli_slots_hit_each_cell_with_its_mass():
    mass = np.array([0.3, 0.05, 2e-3, 4e-4, 0.0])  # strong pairs, and weak ones thinned from one process
    n, repeats = 50, 4000
    hits = np.zeros((len(mass), n))
    rng = np.random.default_rng(17)
    for _ in range(repeats):
        pair, slot = _bernoulli_slots(mass, n, rng)
        assert len(np.unique(pair * n + slot)) == len(pair)  # at most one success per cell
        np.add.at(hits, (pair, slot), 1)
    trials = n * repeats
    z = (hits.sum(axis=1) - trials * mass) / np.sqrt(trials * mass * (1 - mass) + 1e-12)
    assert np.all(np.abs(z) < 4), z
    assert hits[-1].sum() == 0
    assert stats.chisquare(hits[0]).pvalue > 1e-3  # no slot favoured


def test_same_seed_same_steps():
    rng = np.random.default_rng(18)
    alpha, beta = rng.uniform(0.1, 20, (50, 30)), rng.uniform(0.1, 20, (50, 30))
    runs = []
    for _ in range(2):
        rng = np.random.default_rng(19)
        schedule = StepSchedule(alpha, beta, 10, rng)
        runs.append([schedule.select(alpha, beta, rng) for _ in range(10)])
    np.testing.assert_array_equal(*runs)
