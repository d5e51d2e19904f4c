"""``tslp bandit``: the evaluation protocol on arm sets given as arrays."""

from __future__ import annotations

import json
from typing import Any

import click

from tslp_core.armfile import load_arm_file
from tslp_core.bandit import EvaluationProtocol
from tslp_core.cli.base import cli, protocol_options
from tslp_core.experiment import BanditReport, run_experiment
from tslp_core.metrics import interval_text, number_text


def format_report(report: BanditReport) -> str:
    """The paper's Table I for one experiment: mean +- std and the 95 % CI per policy, and M."""
    config = report.experiment.config
    n_evals = len(range(0, config["steps"] + 1, config["eval_every"]))
    lines = [
        f"arm sets: {len(report.arm_sets)} x K={report.arm_sets[0].prior.shape[0]}   runs per set: {config['runs']}   "
        f"steps: {config['steps']} ({n_evals} evaluations x {config['eval_samples']} actions)   seed: {report.experiment.seed}",
        f"prior mismatch M: {report.mismatch_text()}",
        "",
    ]
    width = max(len("policy"), *(len(p) for p in report.results))
    lines.append(f"{'policy':<{width}}  {'score':>7}  {'std':>9}  {'95% CI':>17}  {'n':>5}")
    for name in report.results:
        s = report.stats(name)
        lines.append(
            f"{name:<{width}}  {s.mean:7.2f}  {number_text(s.std, '6.2f'):>9}  {interval_text(s.ci_low, s.ci_high, '6.2f'):>17}  {s.n:5d}"
        )
    return "\n".join(lines)


@cli.command()
@click.argument("arms", type=click.Path(dir_okay=False))
@protocol_options
def bandit(arms: str, policies: tuple[str, ...], runs: int, steps: int, eval_every: int,
           eval_samples: int, seed: int, workers: int, as_json: bool,
           plugin_options: dict[str, dict[str, Any]]) -> None:
    """Run the evaluation protocol on arm sets stored as arrays.

    ARMS is an .npz file with arrays q (prior) and p (truth) of shape (n_sets, K), values in
    [0, 1], and optionally features (n_sets, K, F), the arms' grasp features (centre, axis,
    opening) that tslp-kernel needs. Prints the paper's Table I: per policy the score out of 100 (mean, std, 95 % CI
    over n_sets x runs rollouts) and the prior mismatch M.
    """
    arm_sets = load_arm_file(arms)
    protocol = EvaluationProtocol(steps=steps, eval_every=eval_every, eval_samples=eval_samples)
    report = run_experiment(
        arm_sets, policies, n_runs=runs, protocol=protocol, seed=seed, workers=workers,
        command="bandit", config={"arms": str(arms)}, plugin_options=plugin_options,
    )
    click.echo(json.dumps(report.summary(), indent=2) if as_json else format_report(report))
