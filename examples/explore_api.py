"""Explore one object pose from Python, the way ``tslp explore`` does, and look at the result.

Run: ``.venv/bin/python examples/explore_api.py``. It writes no recording (``record=None``);
pass ``record="run.rrd"`` to get one.
"""

from tslp_core.bandit import EvaluationProtocol
from tslp_core.explore import explore

result = explore(
    "random-urdfs/990",
    pose=0,
    policies=["greedy", "tslp-5", "ucb1:S=5", "oracle"],
    n_sets=3,
    n_runs=5,
    protocol=EvaluationProtocol(steps=200),
    seed=1,
)

print(f"{result.model.name}, pose {result.placed.pose_index}: M = {result.report.summary()['prior_mismatch']['mean']:.3f}")
for name in result.report.results:
    stats = result.report.stats(name)
    outcome = result.outcome(name)
    print(f"{name:10s} score {stats.mean:6.2f} +- {stats.ci_high - stats.mean:5.2f}   "
          f"settled on arms with mean true p {outcome.settled_truth.mean():.2f}")

# Every array is there for your own analysis: q and p of the first arm set, and TSLP's curves.
first = result.report.arm_sets[0]
curves = result.report.results["tslp-5"][0].curves  # (runs, 21 evaluations)
print("best arm by prior:", first.prior.argmax(), "by truth:", first.truth.argmax())
print("TSLP(S=5) mean learning curve:", curves.mean(axis=0).round(2))
