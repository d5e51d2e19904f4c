"""A benchmark's recording: the report of many poses, not their rollouts.

Entity layout (``<policy>`` escaped as one path part):

- ``summary``: TextDocument, the report (Table I, score by prior mismatch, skipped poses)
- ``policies/<policy>/curve``: Scalars on ``step``, the mean learning curve over every run
- ``mismatch/histogram``: BarChart over M, poses per bin of width 0.025 (Fig. 3a)
- ``by_mismatch/<policy>``: BarChart over M, mean score per bin of width 0.05 that holds poses (Fig. 3b)
- ``poses/mismatch``: BarChart, M of every done pose, poses ordered by M
- ``poses/score/<policy>``: BarChart, the policy's mean score on every pose, same order
- ``poses/table``: TextDocument, one line per pose (object, pose, M, scores), same order
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from tslp_core.benchmark.report import BenchmarkReport
from tslp_core.types import ExperimentInfo
from tslp_rerun import paths
from tslp_rerun.recorder import APPLICATION_ID, log_curve, send_properties

HISTOGRAM_BIN = 0.025


def record_benchmark(experiment: ExperimentInfo, report: BenchmarkReport, path: Path) -> None:
    """Write the whole recording at once, from the finished report; the blueprint goes last,
    once the ``step`` timeline it names exists (as in an experiment's recording)."""
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=experiment.run_id)
    rec.save(path)
    send_properties(rec, experiment)
    rec.log(paths.SUMMARY, rr.TextDocument(report.markdown(), media_type=rr.MediaType.MARKDOWN), static=True)
    for position, (policy, curve) in enumerate(report.curves.items()):
        log_curve(rec, paths.mean_curve(policy), policy, position, report.eval_steps, 100 * np.asarray(curve, float))

    poses = sorted(report.pose_summaries, key=lambda p: (np.nan_to_num(p.mismatch, nan=2.0), p.object, p.pose))
    m = report.pose_mismatch
    counts, edges = np.histogram(m, bins=np.arange(0.0, 1.0 + HISTOGRAM_BIN, HISTOGRAM_BIN))
    shown = slice(0, int(np.flatnonzero(counts).max()) + 2 if counts.any() else 1)  # up to the last full bin
    rec.log(paths.MISMATCH_HISTOGRAM, rr.BarChart(
        counts[shown].astype(np.int64), abscissa=(edges[:-1] + HISTOGRAM_BIN / 2)[shown],
        widths=np.full(len(counts[shown]), HISTOGRAM_BIN * 0.9), color=(76, 114, 176)), static=True)
    rec.log(paths.POSE_MISMATCH, rr.BarChart(np.array([p.mismatch for p in poses], np.float32)), static=True)
    for policy in report.policies:
        rec.log(paths.pose_score(policy), rr.BarChart(np.array([p.scores[policy] for p in poses], np.float32)), static=True)
        rec.log(paths.bin_score(policy), rr.BarChart(
            np.array([b.means[policy] for b in report.by_mismatch], np.float32),
            abscissa=np.array([(b.low + b.high) / 2 for b in report.by_mismatch]),
            widths=np.array([(b.high - b.low) * 0.9 for b in report.by_mismatch], np.float32)), static=True)
    rec.log(paths.POSE_TABLE, rr.TextDocument(_pose_table(report, poses), media_type=rr.MediaType.MARKDOWN), static=True)
    rec.send_blueprint(_blueprint(report), make_active=True, make_default=True)
    rec.flush()
    rec.disconnect()


def _pose_table(report: BenchmarkReport, poses) -> str:
    lines = [
        "Poses ordered by prior mismatch M; bar i of the pose charts is line i here.",
        "",
        "| # | object | pose | M | " + " | ".join(report.policies) + " |",
        "| ---: | --- | ---: | ---: |" + " ---: |" * len(report.policies),
    ]
    for i, p in enumerate(poses):
        scores = " | ".join(f"{p.scores[name]:.1f}" for name in report.policies)
        lines.append(f"| {i} | {p.object} | {p.pose} | {p.mismatch:.3f} | {scores} |")
    return "\n".join(lines)


def _blueprint(report: BenchmarkReport) -> rrb.Blueprint:
    bins = ", ".join(f"[{b.low:.2f}, {b.high:.2f})" for b in report.by_mismatch)
    overview = rrb.Horizontal(
        rrb.TimeSeriesView(
            origin=paths.POLICIES, name="mean learning curves: mean true p of the actions (%)",
            axis_y=rrb.ScalarAxis(range=(0.0, 100.0)),
            plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightBottom),  # below the curves' ends
        ),
        rrb.TextDocumentView(origin=paths.SUMMARY, name="report"),
        column_shares=[3, 2], name="overview",
    )
    mismatch = rrb.Horizontal(
        rrb.BarChartView(origin=paths.MISMATCH_HISTOGRAM, name=f"poses against prior mismatch M, bins of {HISTOGRAM_BIN} (Fig. 3a)"),
        rrb.Tabs(*(rrb.BarChartView(origin=paths.bin_score(p), name=p) for p in report.policies),
                 name=f"mean score per M bin: {bins}"),
        name="prior mismatch",
    )
    per_pose = rrb.Horizontal(
        rrb.Tabs(
            rrb.BarChartView(origin=paths.POSE_MISMATCH, name="M per pose (poses ordered by M)"),
            *(rrb.BarChartView(origin=paths.pose_score(p), name=p) for p in report.policies),  # short tab names
        ),
        rrb.TextDocumentView(origin=paths.POSE_TABLE, name="poses"),
        name="poses",
    )
    return rrb.Blueprint(rrb.Tabs(overview, mismatch, per_pose, name="tslp benchmark"),
                         rrb.TimePanel(), collapse_panels=False)  # naming the step timeline warns while loading
