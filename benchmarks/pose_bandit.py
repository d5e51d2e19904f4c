"""Seconds for one object pose under the paper's protocol, against drawing every Beta sample.

One pose is the 7 policies of Table I (``PAPER_POLICIES``), each one unit of 10 arm sets x 10
runs (R = 100 runs, K = 100 arms), 500 learning steps, 51 evaluations of 100 actions: the work of
`tslp explore` once the arms are scored. The arm sets come from an arm file (default
``examples/arms/demo.npz``). Goal: <= 2 s on one core.

The baseline, measured in the same run, is raw ``numpy.random.Generator.beta`` drawing the Beta
samples that Thompson sampling calls for under this protocol, on the same shapes and the same
prior parameters (one draw per arm per learning step, one per arm per evaluation action), for
the 5 Thompson-sampling policies of the pose. Evaluation draws are timed on ``--raw-evals``
evaluations and scaled to 51, so that the baseline stays short. ``raw_ratio`` > 1 means the
pose costs less than drawing those samples alone.

Medians over ``--repeats`` (after one untimed warm-up). Last line: ``pose_bandit key=value ...``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from tslp_core.bandit import EvaluationProtocol, RolloutUnit, run_unit
from tslp_core.experiment import PAPER_POLICIES
from tslp_core.posterior import beta_prior
from timing import median_seconds

RUNS = 10
TS_STRENGTHS = {"ts-uniform": 0.0, "tslp-5": 5.0, "tslp-10": 10.0, "tslp-50": 50.0, "tslp-100": 100.0}
"""The Thompson-sampling policies of PAPER_POLICIES and their prior strengths S."""


def run_pose(q: np.ndarray, p: np.ndarray, protocol: EvaluationProtocol, seed: int) -> None:
    for name in PAPER_POLICIES:
        run_unit(RolloutUnit(name, q, p), RUNS, protocol, seed)


def draw_protocol_betas(q: np.ndarray, protocol: EvaluationProtocol, evals: int, rng: np.random.Generator) -> None:
    """Every learning-step draw and ``evals`` evaluations' draws of the TS policies, all arms."""
    prior = np.repeat(q, RUNS, axis=0)
    for strength in TS_STRENGTHS.values():
        alpha, beta = beta_prior(prior, strength)
        for _ in range(protocol.steps):
            rng.beta(alpha, beta)
        for _ in range(evals):
            rng.beta(alpha[:, None, :], beta[:, None, :], size=(len(alpha), protocol.eval_samples, alpha.shape[1]))


def raw_beta_seconds(q: np.ndarray, protocol: EvaluationProtocol, raw_evals: int, repeats: int,
                     rng: np.random.Generator) -> float:
    """The baseline: the learning-step draws in full, the evaluation draws timed on ``raw_evals``
    evaluations and scaled to all of them."""
    n_evals = len(protocol.eval_steps)
    steps_s = median_seconds(lambda: draw_protocol_betas(q, protocol, 0, rng), repeats)
    with_evals_s = median_seconds(lambda: draw_protocol_betas(q, protocol, raw_evals, rng), repeats)
    return steps_s + (with_evals_s - steps_s) * n_evals / raw_evals


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--arms", type=Path, default=Path(__file__).parent.parent / "examples/arms/demo.npz")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--raw-evals", type=int, default=3, help="evaluations the raw baseline draws (scaled to 51)")
    args = parser.parse_args()

    arms = np.load(args.arms)
    q, p = np.atleast_2d(arms["q"]), np.atleast_2d(arms["p"])
    protocol = EvaluationProtocol()
    n_evals = len(protocol.eval_steps)
    seeds = iter(range(10**6))
    pose_s = median_seconds(lambda: run_pose(q, p, protocol, next(seeds)), args.repeats)
    raw_s = raw_beta_seconds(q, protocol, args.raw_evals, args.repeats, np.random.default_rng(0))
    print(
        f"pose_bandit sets={len(q)} K={q.shape[1]} R={len(q) * RUNS} policies={len(PAPER_POLICIES)} "
        f"steps={protocol.steps} evals={n_evals} pose_s={pose_s:.2f} raw_beta_s={raw_s:.2f} "
        f"raw_ratio={raw_s / pose_s:.1f}"
    )


if __name__ == "__main__":
    main()
