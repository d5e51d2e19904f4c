"""The benchmark's figures as PNG files: Fig. 3a (M over poses), Fig. 3b (score against M) and
mean learning curves (Fig. 4 style). matplotlib draws them (headless, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tslp_core.benchmark.report import MISMATCH_BIN_WIDTH, BenchmarkReport

FIGURES = {
    "mismatch": "fig3a_mismatch_histogram.png",
    "score_vs_mismatch": "fig3b_score_vs_mismatch.png",
    "curves": "learning_curves.png",
}
MIN_POSES_PER_BIN = 3
"""Fig. 3b leaves out bins with fewer poses than this: their mean says little."""


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_figures(report: BenchmarkReport, folder: str | Path) -> dict[str, Path]:
    """Draw every figure into ``folder``; returns name -> path of those drawn: none without a
    done pose, and no Fig. 3 where no pose has a defined M (a constant prior, say)."""
    if not report.pose_summaries:
        return {}
    folder = Path(folder)
    plt = _pyplot()
    paths = {name: folder / file for name, file in FIGURES.items()}
    title = f"{report.config.objects}: {len(report.pose_summaries)} poses"
    _draw_curves(report, paths["curves"], title, plt)
    m = report.pose_mismatch
    if not m.size:
        return {"curves": paths["curves"]}

    figure, axes = plt.subplots(figsize=(7, 4))
    axes.hist(m, bins=np.arange(0.0, 1.0 + MISMATCH_BIN_WIDTH, MISMATCH_BIN_WIDTH / 2), color="#4c72b0")
    axes.axvline(m.mean(), color="black", linestyle="--", label=f"mean {m.mean():.3f}")
    axes.set(xlabel="prior mismatch M = (1 - Kendall tau_b(q, p)) / 2", ylabel="poses", xlim=(0, max(0.7, m.max() + 0.05)),
             title=f"Fig. 3a - {title}")
    axes.legend()
    _save(figure, paths["mismatch"], plt)

    figure, axes = plt.subplots(figsize=(7, 4.5))
    kept = [b for b in report.by_mismatch if b.poses >= MIN_POSES_PER_BIN]
    centres = np.array([(b.low + b.high) / 2 for b in kept])
    dodge = MISMATCH_BIN_WIDTH * 0.5 / max(len(report.policies), 1)  # side by side within a bin
    for i, policy in enumerate(report.policies):
        means = np.array([b.means[policy] for b in kept])
        half = np.array([b.ci_half[policy] for b in kept])
        offset = (i - (len(report.policies) - 1) / 2) * dodge
        axes.errorbar(centres + offset, means, yerr=half, marker="o", markersize=4, capsize=2, label=policy)
    axes.set(xlabel=f"prior mismatch M (bins of {MISMATCH_BIN_WIDTH}, >= {MIN_POSES_PER_BIN} poses; 95 % CI over poses)",
             ylabel="score (scaled reward, max 100)", ylim=(0, 100), title=f"Fig. 3b - {title}")
    axes.legend(fontsize=8, loc="lower left", ncol=2)
    _save(figure, paths["score_vs_mismatch"], plt)

    return paths


def _draw_curves(report: BenchmarkReport, path: Path, title: str, plt) -> None:
    figure, axes = plt.subplots(figsize=(7, 4.5))
    for policy, curve in report.curves.items():
        axes.plot(report.eval_steps, 100 * curve, label=policy)
    axes.set(xlabel="learning step", ylabel="mean true p of the policy's actions (%)", ylim=(0, 100),
             title=f"Mean learning curves - {title}")
    axes.legend(fontsize=8, loc="lower right", ncol=2)
    _save(figure, path, plt)


def _save(figure, path: Path, plt) -> None:
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
