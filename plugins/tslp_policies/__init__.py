"""First-party bandit policies: TS/TSLP, greedy, UCB1, Bayes-UCB, epsilon-greedy, the oracle, and
policies that need no hand-tuned S or share rewards between grasps (tslp-mix, tslp-eb, ttts,
tslp-kernel).

Generic policies take parameters (``ts:S=20``, ``ucb1:S=5``, ``epsilon-greedy:epsilon=0.05``);
the paper's presets are registered by name.
"""

from __future__ import annotations

from tslp_core import hookimpl
from tslp_core.specs import PolicySpec

_TS = "tslp_policies.thompson:ThompsonSampling"


@hookimpl
def tslp_register_policies() -> list[PolicySpec]:
    generic = [
        PolicySpec("ts", _TS, "Thompson sampling with a Beta prior of strength S from the prior model (S=0: uniform)"),
        PolicySpec("ucb1", "tslp_policies.index:UCB1", "UCB1, optionally seeded with S pseudo-pulls at the prior q"),
        PolicySpec("bayes-ucb", "tslp_policies.index:BayesUCB", "Bayes-UCB: the 1-1/(t+1) quantile of the Beta posterior"),
        PolicySpec(
            "epsilon-greedy", "tslp_policies.index:EpsilonGreedy",
            "best posterior mean, or a random arm with probability epsilon",
        ),
    ]
    beyond = [
        PolicySpec("tslp-mix", "tslp_policies.mixture:MixtureThompsonSampling",
                   "TSLP with a mixture prior over S: exact Bayesian inference over the prior strength"),
        PolicySpec("tslp-eb", "tslp_policies.empirical_bayes:EmpiricalBayesThompsonSampling",
                   "TSLP whose S is re-estimated by empirical Bayes (marginal likelihood) as rewards arrive"),
        PolicySpec("ttts", "tslp_policies.top_two:TopTwoThompsonSampling",
                   "Top-Two Thompson sampling with the learned prior: identifies the best arm"),
        PolicySpec("tslp-kernel", "tslp_policies.kernel:KernelThompsonSampling",
                   "TSLP sharing pseudo-counts between nearby grasps (needs the arms' grasp features)"),
    ]
    presets = [
        PolicySpec("greedy", "tslp_policies.index:Greedy", "always the arm with the highest prior q (never learns)"),
        PolicySpec("ts-uniform", _TS, "Thompson sampling from the uniform prior Beta(1, 1)", defaults={"S": 0}),
        *(
            PolicySpec(f"tslp-{s}", _TS, f"TSLP: Thompson sampling with prior strength S={s}", defaults={"S": s})
            for s in (5, 10, 50, 100)
        ),
        PolicySpec(
            "oracle", "tslp_policies.index:GroundTruthOracle",
            "always the arm with the highest true p (upper bound; sees the hidden truth)", uses_truth=True,
        ),
    ]
    return generic + beyond + presets
