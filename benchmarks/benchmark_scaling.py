"""Speed and scale of ``tslp benchmark``, as ratios against baselines measured in the same run.

(a) The bandit part of one pose under the full protocol (7 Table I policies x 10 arm sets x 10
    runs, 500 steps, 51 evaluations of 100 actions) on one core, in seconds (median over poses of
    each pose's median), and as a ratio to drawing with plain ``Generator.beta`` every Beta
    variate that protocol calls for on the five Thompson-sampling policies (``pose_bandit.py``'s
    baseline, same run). Arm sets are real: test-split poses, antipodal grasps, GQ-CNN q and
    wrench p. Goal: <= 2 s.
(b) Throughput of whole poses (render, arm sets, prior, oracle, bandit; no cache) in poses per
    second with 1 and 2 local workers and with Ray on this machine (2 CPUs). Ray's cluster start
    is timed apart (paid once per benchmark); worker start-up is inside every figure. Goal: Ray
    within 15 % of local at 2 workers.
(c) The projected wall time of the paper's 3000 poses on a 32-core Ray cluster: the mean
    seconds a pose takes inside its worker (1-worker run) x 3000 / 32, divided by Ray's
    efficiency relative to the local pool at 2 workers (capped at 1). Start-up costs (imports,
    pose listing, reports: a few seconds per benchmark) are left out. Goal: <= 10 minutes.

Last line: ``benchmark_scaling key=value ...``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import numpy as np

from tslp_core import benchmark
from tslp_core.bandit import EvaluationProtocol
from tslp_core.prior_eval import score_pose
from tslp_core.sweep import pose_tasks
from pose_bandit import raw_beta_seconds, run_pose
from timing import median_seconds


def real_arm_sets(n_poses: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(q, p) of shape (10, 100) on ``n_poses`` test poses drawn with ``seed``."""
    tasks, _ = pose_tasks("random-urdfs:test")
    picks = np.random.default_rng(seed).choice(len(tasks), n_poses, replace=False)
    scored = [score_pose(tasks[i], gripper="yumi", sampler="antipodal", prior="gqcnn", oracle="wrench",
                         n_sets=10, n_arms=100, seed=0) for i in picks]
    return [(s.prior, s.truth) for s in scored if not s.error]


def throughput(n_poses: int, **options) -> tuple[float, float]:
    """Poses per second of a fresh benchmark of ``n_poses`` test poses, and the mean seconds a
    pose took inside its worker (the marginal cost of one more pose)."""
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        results = benchmark.run("random-urdfs:test", out=os.path.join(folder, "out"), poses=n_poses,
                                use_cache=False, record=False, **options)
        rate = n_poses / (time.perf_counter() - start)
        return rate, float(np.mean(results.poses.column("seconds").to_numpy()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bandit-poses", type=int, default=3, help="real poses timed in (a)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--throughput-poses", type=int, default=12, help="poses per throughput run in (b)")
    parser.add_argument("--cluster-cores", type=int, default=32)
    parser.add_argument("--paper-poses", type=int, default=3000)
    args = parser.parse_args()

    protocol = EvaluationProtocol()
    arm_sets = real_arm_sets(args.bandit_poses, seed=1)
    bandit = [median_seconds(lambda: run_pose(q, p, protocol, 0), args.repeats) for q, p in arm_sets]
    raw = statistics.median(
        raw_beta_seconds(q, protocol, 3, args.repeats, np.random.default_rng(0)) for q, _ in arm_sets
    )
    bandit_s = statistics.median(bandit)
    print(f"(a) one pose, 7 policies x 10 sets x 10 runs: median over {len(bandit)} poses {bandit_s:.2f} s "
          f"(per pose: {', '.join(f'{b:.2f}' for b in bandit)}); raw Beta draws of the same protocol {raw:.2f} s")

    local1, pose_s = throughput(args.throughput_poses, workers=1)
    local2, _ = throughput(args.throughput_poses, workers=2)
    import ray

    start = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, logging_level="WARNING", log_to_driver=False)
    ray_start = time.perf_counter() - start
    try:
        ray2, _ = throughput(args.throughput_poses, workers=2, backend="ray")
    finally:
        ray.shutdown()
    print(f"(b) poses/s: local 1 worker {local1:.3f}, local 2 workers {local2:.3f}, Ray 2 CPUs {ray2:.3f} "
          f"(Ray cluster start {ray_start:.1f} s, not included)")

    efficiency = min(1.0, ray2 / local2)
    projected_min = args.paper_poses * pose_s / args.cluster_cores / efficiency / 60
    print(f"(c) {pose_s:.2f} core-s per pose inside a worker (1/throughput of 1 worker, start-up included: "
          f"{1 / local1:.2f} s) -> {args.paper_poses} poses on {args.cluster_cores} cores at Ray's efficiency "
          f"{efficiency:.2f}: {projected_min:.1f} min")
    print(
        f"benchmark_scaling pose_bandit_s={bandit_s:.3f} raw_beta_s={raw:.3f} raw_over_engine={raw / bandit_s:.2f} "
        f"poses_per_s_local1={local1:.3f} poses_per_s_local2={local2:.3f} poses_per_s_ray2={ray2:.3f} "
        f"ray_over_local2={ray2 / local2:.3f} core_s_per_pose={pose_s:.2f} "
        f"projected_{args.paper_poses}_poses_{args.cluster_cores}_cores_min={projected_min:.1f}"
    )


if __name__ == "__main__":
    main()
