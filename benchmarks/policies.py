"""The engine's speed with each policy beyond TSLP, as ratios against TSLP(S=5) measured in the
same run: one unit of the paper's protocol (K arms, R runs, 500 steps, 51 evaluations x 100
actions) on a synthetic arm set with grasp features.

A ratio of 2.0 means the policy's unit takes twice as long as TSLP's. Medians over ``--repeats``.
Last line: ``policies key=value ...`` (seconds per unit, and ratios).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from tslp_core.bandit import EvaluationProtocol, RolloutUnit, run_unit

BASELINE = "tslp-5"
POLICIES = ("tslp-mix", "tslp-eb", "ttts", "tslp-kernel")


def synthetic_arms(n_arms: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q, p (K,) and (K, 7) features: centres within a few millimetres, axes in the table plane."""
    rng = np.random.default_rng(seed)
    p = rng.uniform(0.0, 0.9, n_arms)
    q = np.clip(p + rng.normal(0.0, 0.25, n_arms), 0.0, 1.0)
    angle = rng.uniform(0.0, np.pi, n_arms)
    features = np.concatenate([rng.normal(0.0, 0.005, (n_arms, 3)),
                               np.stack([np.cos(angle), np.sin(angle), np.zeros(n_arms)], axis=1),
                               np.full((n_arms, 1), 0.05)], axis=1)
    return q, p, features


def unit_seconds(policy: str, q: np.ndarray, p: np.ndarray, features: np.ndarray, runs: int,
                 protocol: EvaluationProtocol, seed: int) -> float:
    unit = RolloutUnit(policy, q, p, features=features[None])
    start = time.perf_counter()
    run_unit(unit, runs, protocol, seed)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--arms", type=int, default=100)
    parser.add_argument("--runs", type=int, default=100, help="R: the benchmark's 10 arm sets x 10 runs")
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    q, p, features = synthetic_arms(args.arms)
    protocol = EvaluationProtocol(steps=args.steps)
    times: dict[str, list[float]] = {name: [] for name in (BASELINE, *POLICIES)}
    for repeat in range(args.repeats):
        for name in times:  # interleaved, so that the machine's noise hits every policy alike
            times[name].append(unit_seconds(name, q, p, features, args.runs, protocol, repeat))
    base = statistics.median(times[BASELINE])
    print(f"one unit: K={args.arms}, R={args.runs}, {args.steps} steps; median of {args.repeats}")
    fields = [f"{BASELINE}_s={base:.3f}"]
    for name in POLICIES:
        seconds = statistics.median(times[name])
        print(f"{name:12s} {seconds:7.3f} s   {seconds / base:5.2f} x {BASELINE}")
        key = name.replace("-", "_")
        fields += [f"{key}_s={seconds:.3f}", f"{key}_ratio={seconds / base:.2f}"]
    print("policies " + " ".join(fields))


if __name__ == "__main__":
    main()
