"""One report from benchmark folders that ran different policies on the same poses.

    python scripts/combine_benchmarks.py bench-paper bench-new --out combined

The folders must agree on everything but the policies (objects, poses, sensor, world,
components, counts, seed). A policy present in several folders must have the same scores in
each (the benchmark is deterministic, so this checks that), and is kept once. Writes Table I, the
scores by M and the figures to ``--out`` and prints them, then, per policy that is no fixed-S
TSLP: the paired difference to TSLP(S=5) over poses (mean and 95 % CI) and, per M bin with at
least 3 poses, the gap to the best fixed S of that bin.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pyarrow as pa

from tslp_core.benchmark.config import BenchmarkConfig
from tslp_core.benchmark.plots import MIN_POSES_PER_BIN, write_figures
from tslp_core.benchmark.report import BenchmarkReport, build_report
from tslp_core.benchmark.store import ResultStore
from tslp_core.metrics import score_stats

FIXED_STRENGTHS = {"ts-uniform": 0, "tslp-5": 5, "tslp-10": 10, "tslp-50": 50, "tslp-100": 100}


def combined(folders: list[str], only: list[str] | None = None) -> BenchmarkReport:
    """The report over every policy of ``folders`` (or those of ``only``, in that order)."""
    stores = [ResultStore(folder) for folder in folders]
    configs = [s.manifest()["config"] for s in stores]
    first = {k: v for k, v in configs[0].items() if k not in ("policies", "versions")}
    for folder, config in zip(folders[1:], configs[1:]):
        differs = [k for k, v in first.items() if config.get(k) != v]
        if differs:
            raise SystemExit(f"{folder} differs from {folders[0]} in {', '.join(differs)}: not the same benchmark")
    policies: list[str] = []
    parts = []
    for store, config in zip(stores, configs):
        runs = store.read("runs")
        for policy in config["policies"]:
            mine = runs.filter(pa.compute.equal(runs.column("policy"), policy)).sort_by([("object", "ascending"), ("pose", "ascending"), ("arm_set", "ascending"), ("run", "ascending")])
            if policy in policies:
                earlier = next(p for p in parts if p.column("policy")[0].as_py() == policy)
                if not np.array_equal(earlier.column("score").to_numpy(), mine.column("score").to_numpy()):
                    raise SystemExit(f"policy {policy!r} has different scores in {store.folder}: not the same benchmark")
                continue
            policies.append(policy)
            parts.append(mine)
    if only:
        missing = [p for p in only if p not in policies]
        if missing:
            raise SystemExit(f"no folder ran {', '.join(missing)}; they ran {', '.join(policies)}")
        parts = [parts[policies.index(p)] for p in only]
        policies = list(only)
    config = BenchmarkConfig.from_dict({**configs[0], "policies": policies})
    poses = stores[0].read("poses")
    return build_report(config, pa.concat_tables(parts), poses, len(poses), stores[0].read("arms"))


def comparisons(report: BenchmarkReport) -> list[str]:
    by_pose = {p: np.array([s.scores[p] for s in report.pose_summaries]) for p in report.policies}
    fixed = [p for p in FIXED_STRENGTHS if p in by_pose]
    new = [p for p in report.policies if p not in FIXED_STRENGTHS and p not in ("greedy", "oracle")]
    lines = ["| policy | mean - TSLP(S=5), paired over poses [95 % CI] | worst bin: gap to the best fixed S |",
             "| --- | ---: | --- |"]
    kept = [b for b in report.by_mismatch if b.poses >= MIN_POSES_PER_BIN]
    for policy in new:
        difference = score_stats(by_pose[policy] - by_pose["tslp-5"])
        gaps = [(b.means[policy] - max(b.means[f] for f in fixed), b) for b in kept]
        worst, where = min(gaps, key=lambda g: g[0])
        lines.append(f"| {policy} | {difference.mean:+.2f} [{difference.ci_low:+.2f}, {difference.ci_high:+.2f}] | "
                     f"{worst:+.2f} in [{where.low:.2f}, {where.high:.2f}) ({where.poses} poses) |")
    lines += ["", "best fixed S per M bin (>= 3 poses) and every other policy's gap to it:", "",
              "| M | poses | best fixed S | " + " | ".join(new) + " |", "| --- | ---: | --- |" + " ---: |" * len(new)]
    for b in kept:
        best = max(fixed, key=lambda f: b.means[f])
        cells = [f"{b.means[p] - b.means[best]:+.1f}" for p in new]
        lines.append(f"| [{b.low:.2f}, {b.high:.2f}) | {b.poses} | {best} ({b.means[best]:.1f}) | " + " | ".join(cells) + " |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+")
    parser.add_argument("--out", required=True, type=Path)
    parser.add_argument("--policies", help="comma-separated policies to report, in this order (default: all)")
    args = parser.parse_args()
    report = combined(args.folders, args.policies.split(",") if args.policies else None)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "table1.md").write_text(report.markdown())
    write_figures(report, args.out)
    print(report.table_one_markdown())
    print()
    print(report.by_mismatch_markdown())
    print()
    print("\n".join(comparisons(report)))


if __name__ == "__main__":
    main()
