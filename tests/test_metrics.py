import numpy as np
import pytest
from scipy import stats

from tslp_core.metrics import kendall_tau_b, prior_mismatch, score_stats


def test_tau_b_matches_scipy_with_ties():
    rng = np.random.default_rng(0)
    x = rng.integers(0, 5, (6, 40)).astype(float)  # many ties
    y = x + rng.integers(0, 3, (6, 40))
    ours = kendall_tau_b(x, y)
    theirs = [stats.kendalltau(a, b, variant="b").statistic for a, b in zip(x, y)]
    np.testing.assert_allclose(ours, theirs, rtol=1e-12)


def test_mismatch_extremes():
    p = np.linspace(0, 1, 30)
    assert prior_mismatch(p, p)[0] == pytest.approx(0.0)
    assert prior_mismatch(p[::-1], p)[0] == pytest.approx(1.0)
    assert np.isnan(prior_mismatch(np.full(30, 0.5), p)[0])


def test_score_stats_ci_is_student_t():
    scores = np.array([50.0, 60.0, 70.0, 80.0])
    s = score_stats(scores)
    half = stats.t.ppf(0.975, 3) * scores.std(ddof=1) / 2
    assert (s.mean, s.n) == (65.0, 4)
    assert s.ci_high - s.mean == pytest.approx(half)
