"""Speed of the vectorised rollout engine, as ratios against baselines measured in the same run.

(a) Beta throughput: the Beta draws the full protocol calls for under Thompson sampling (K arms,
    R runs, 500 steps, 51 evaluations x 100 actions: one draw per arm per action), per second of
    the engine, divided by the throughput of raw ``numpy.random.Generator.beta`` drawing all of
    them on the same array shapes. 1.0 means the engine costs no more than drawing every sample.
    The engine's evaluations and learning steps draw fewer samples than that, exactly
    (:mod:`tslp_core.beta_argmax`), so the ratio can exceed 1. Goal: >= 0.8. One pose of the
    paper's protocol, all 7 policies, is timed by `benchmarks/pose_bandit.py`.
(b) Speed-up over a per-run scalar Python loop written the way SMPyBandits writes its policies
    (one posterior object per arm, an index computed arm by arm, random tie-breaking with
    ``choice``), same protocol. The loop runs a few runs and its time is scaled to R runs.
    Goal: >= 30.

Medians over ``--repeats``. Last line: ``bandit_engine key=value ...``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from tslp_core.bandit import EvaluationProtocol, RolloutUnit, run_unit


class ScalarBeta:
    """One arm's Beta posterior, sampled one scalar at a time."""

    def __init__(self, a: float, b: float, rng: np.random.Generator) -> None:
        self.a, self.b, self.rng = a, b, rng

    def sample(self) -> float:
        return self.rng.beta(self.a, self.b)

    def update(self, reward: float) -> None:
        self.a += reward
        self.b += 1.0 - reward


class ScalarThompson:
    """Thompson sampling for one run, computing its index arm by arm."""

    def __init__(self, q: np.ndarray, strength: float, rng: np.random.Generator) -> None:
        q = np.clip(q, 0.01, 0.99)
        self.rng = rng
        self.posterior = [ScalarBeta(strength * x, strength * (1 - x), rng) for x in q]
        self.index = np.zeros(len(q))

    def compute_index(self, arm: int) -> float:
        return self.posterior[arm].sample()

    def choice(self) -> int:
        for arm in range(len(self.posterior)):
            self.index[arm] = self.compute_index(arm)
        return int(self.rng.choice(np.nonzero(self.index == np.max(self.index))[0]))

    def get_reward(self, arm: int, reward: float) -> None:
        self.posterior[arm].update(reward)


def scalar_rollout(q: np.ndarray, p: np.ndarray, strength: float, protocol: EvaluationProtocol,
                   rng: np.random.Generator) -> float:
    policy = ScalarThompson(q, strength, rng)
    total = 0.0
    for t in range(protocol.steps + 1):
        if t % protocol.eval_every == 0:
            total += sum(p[policy.choice()] for _ in range(protocol.eval_samples)) / protocol.eval_samples
        if t == protocol.steps:
            break
        arm = policy.choice()
        policy.get_reward(arm, float(rng.random() < p[arm]))
    return total * protocol.scale


RAW_DRAWS_PER_CHUNK = 1_000_000
"""Evaluation draws for the raw baseline are made (R, chunk, K) at a time to bound memory."""


def raw_beta_seconds(alpha: np.ndarray, beta: np.ndarray, protocol: EvaluationProtocol,
                     chunk: int, rng: np.random.Generator) -> float:
    """Time drawing every Beta sample the protocol calls for, with numpy, on the engine's shapes."""
    runs, arms = alpha.shape
    start = time.perf_counter()
    for _ in range(protocol.steps):
        rng.beta(alpha, beta)
    a3, b3 = alpha[:, None, :], beta[:, None, :]
    for _ in protocol.eval_steps:
        for first in range(0, protocol.eval_samples, chunk):
            rng.beta(a3, b3, size=(runs, min(chunk, protocol.eval_samples - first), arms))
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--arms", type=int, default=100)
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--strength", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--loop-runs", type=int, default=3, help="runs of the scalar loop (scaled to --runs)")
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    p = rng.uniform(0.0, 0.9, args.arms)
    q = np.clip(p + rng.normal(0.0, 0.25, args.arms), 0.0, 1.0)
    protocol = EvaluationProtocol(steps=args.steps)
    unit = RolloutUnit(f"ts:S={args.strength}", q, p)
    draws = args.runs * args.arms * (protocol.steps + len(protocol.eval_steps) * protocol.eval_samples)

    chunk = max(1, min(protocol.eval_samples, RAW_DRAWS_PER_CHUNK // (args.runs * args.arms)))
    alpha = np.repeat((args.strength * np.clip(q, 0.01, 0.99))[None, :], args.runs, axis=0)
    beta = np.repeat((args.strength * (1 - np.clip(q, 0.01, 0.99)))[None, :], args.runs, axis=0)

    engine, raw, loop = [], [], []
    for repeat in range(args.repeats):
        start = time.perf_counter()
        run_unit(unit, args.runs, protocol, repeat)
        engine.append(time.perf_counter() - start)
        raw.append(raw_beta_seconds(alpha, beta, protocol, chunk, np.random.default_rng(repeat)))
        loop_rng = np.random.default_rng(100 + repeat)
        start = time.perf_counter()
        for _ in range(args.loop_runs):
            scalar_rollout(q, p, args.strength, protocol, loop_rng)
        loop.append((time.perf_counter() - start) / args.loop_runs * args.runs)
        print(f"repeat {repeat}: engine {engine[-1]:.2f} s, raw beta {raw[-1]:.2f} s, "
              f"scalar loop {loop[-1]:.1f} s (scaled to {args.runs} runs)")

    engine_s, raw_s, loop_s = (statistics.median(x) for x in (engine, raw, loop))
    print(
        f"bandit_engine K={args.arms} R={args.runs} steps={protocol.steps} evals={len(protocol.eval_steps)} "
        f"engine_s={engine_s:.2f} protocol_beta_per_s={draws / engine_s:.3e} raw_beta_per_s={draws / raw_s:.3e} "
        f"beta_throughput_ratio={raw_s / engine_s:.3f} scalar_loop_s={loop_s:.1f} speedup={loop_s / engine_s:.1f}"
    )


if __name__ == "__main__":
    main()
