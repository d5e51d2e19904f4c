"""``tslp explore``: the whole method on one object pose, with a recording of the experiment."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path
from typing import Any

import click

from tslp_core.bandit import EvaluationProtocol
from tslp_core.cli.base import cli, component_options, protocol_options
from tslp_core.cli.world import source_params
from tslp_core.errors import InputError
from tslp_core.explore import DEFAULT_OBJECT, ExploreResult, explore
from tslp_core.metrics import number_text


def default_recording(object_ref: str, pose: int, seed: int) -> Path:
    """``tslp-<object>-pose<N>-seed<S>.rrd`` in the current folder, or, when a recording of that
    name is there already, the first free ``...-seed<S>-2.rrd``, ``-3`` ...: a rerun never
    replaces an earlier result."""
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "-", Path(object_ref).stem if "/" not in object_ref else object_ref)
    base = f"tslp-{stem.strip('-')}-pose{pose}-seed{seed}"
    path, number = Path(f"{base}.rrd"), 1
    while path.exists():
        number += 1
        path = Path(f"{base}-{number}.rrd")
    return path


def recording_path(out: Path | None, force: bool, object_ref: str, pose: int, seed: int) -> Path:
    """``--out`` as given (an existing file only with ``--force``), else a free default name."""
    if out is None:
        return default_recording(object_ref, pose, seed)
    if out.is_file() and not force:
        raise InputError(f"{out} exists; pass --force to replace it, or give --out another name")
    return out


def format_explore(result: ExploreResult) -> str:
    """Per policy: score (mean +- 95 % CI), the arm it settled on and its true p; then M."""
    report = result.report
    config = report.experiment.config
    lines = [
        f"object {result.model.name}, pose {result.placed.pose_index} (probability {result.placed.pose_probability:.3f}); "
        f"{config['arm_sets']} arm sets x {config['arms']} arms, {config['runs']} runs each, {config['steps']} steps",
        f"prior mismatch M = {report.mismatch_text()}, from Kendall tau-b between prior q and truth p; "
        f"best true p in set 0: {report.arm_sets[0].truth.max():.2f}",
        "",
    ]
    width = max(len("policy"), *(len(p) for p in report.results))
    lines.append(f"{'policy':<{width}}  {'score':>6}  {'95% CI':>8}  {'settled p':>9}  set 0: arm (share of runs, true p)")
    for name in report.results:
        stats = report.stats(name)
        outcome = result.outcome(name)
        lines.append(
            f"{name:<{width}}  {stats.mean:6.2f}  {_plus_minus((stats.ci_high - stats.ci_low) / 2)}  "
            f"{outcome.settled_truth.mean():9.2f}  arm {outcome.modal_arm:3d} ({outcome.modal_share:4.0%}, "
            f"p = {outcome.modal_truth:.2f})"
        )
    lines.append("")
    lines.append("score: the paper's scaled reward (100 = every evaluation action succeeds with p = 1; the oracle")
    lines.append("scores 100 x the best arm's p); settled p: mean true p of the arm each run ends up believing best.")
    if result.recording is not None:
        lines.append(f"recording: {result.recording}   open it with: rerun {shlex.quote(str(result.recording))}")
    return "\n".join(lines)


def _plus_minus(half: float) -> str:
    """``+-  1.58`` for the CI's half-width, or ``undefined`` (one rollout), in one column width."""
    text = number_text(half, "6.2f")
    return f"{'+-' + text if text != 'undefined' else text:>8}"


@cli.command(name="explore")
@click.option("--object", "object_ref", default=DEFAULT_OBJECT, show_default=True,
              help="SOURCE/ID (see `tslp objects`) or a mesh file.")
@click.option("--pose", type=click.IntRange(min=0), default=0, show_default=True,
              help="Stable pose index (0 = most probable; see `tslp observe OBJECT`).")
@click.option("--scale", type=float, default=None, help="Mesh files: factor from file units to metres.")
@component_options
@click.option("--out", type=click.Path(path_type=Path), default=None,
              help="Recording file (.rrd); default tslp-<object>-pose<N>-seed<S>.rrd here (numbered -2, -3 ... "
                   "if taken).")
@click.option("--no-record", is_flag=True, help="Write no recording.")
@click.option("--force", is_flag=True, help="Replace the --out recording if it exists (refused otherwise).")
@protocol_options
def explore_command(object_ref: str, pose: int, scale: float | None, sensor: str, world: str, gripper: str,
                    sampler: str, prior: str, oracle: str, arms: int, arm_sets: int, out: Path | None, no_record: bool, force: bool,
                    policies: tuple[str, ...], runs: int, steps: int, eval_every: int, eval_samples: int,
                    seed: int, workers: int, as_json: bool, plugin_options: dict[str, dict[str, Any]]) -> None:
    """Explore one object pose: sample grasps on its depth image, score them with the prior
    model and the hidden oracle, and let every policy learn by trying them.

    Prints per policy the score (mean +- 95 % CI), the arm it settled on and its true p, and the
    prior mismatch M; writes a rerun recording of the whole experiment.
    """
    record = None if no_record else recording_path(out, force, object_ref, pose, seed)
    result = explore(
        object_ref, pose=pose, sensor=sensor, world=world, gripper=gripper, sampler=sampler, prior=prior, oracle=oracle, policies=policies,
        n_arms=arms, n_sets=arm_sets, n_runs=runs, seed=seed, record=record, workers=workers,
        protocol=EvaluationProtocol(steps=steps, eval_every=eval_every, eval_samples=eval_samples),
        progress=not as_json, object_params=source_params(object_ref, scale), plugin_options=plugin_options,
    )
    click.echo(json.dumps(result.summary(), indent=2) if as_json else format_explore(result))
