"""The ``tslp`` command line.

Plugins are loaded once, when this module is imported, so that option choices (policies, and
later samplers, priors, oracles) come from the registry: a third-party policy shows up in
``--help`` and is accepted. Plugins may add commands through ``tslp_register_commands``, called
as this module's last act.
"""

from __future__ import annotations

import json
import sys
from typing import Any

import click

from tslp_core import __version__
from tslp_core.armfile import load_arm_file
from tslp_core.bandit import EvaluationProtocol
from tslp_core.errors import TslpError
from tslp_core.experiment import BanditReport, run_experiment
from tslp_core.plugins import DISABLE_AUTOLOAD_ENV, get_registry
from tslp_core.specs import parse_reference

PAPER_POLICIES = ("greedy", "ts-uniform", "tslp-5", "tslp-10", "tslp-50", "tslp-100", "oracle")

registry = get_registry()


class TslpGroup(click.Group):
    """Turns a :class:`TslpError` into a one-line ``Error: ...`` and exit status 2."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except TslpError as exc:
            error = click.ClickException(str(exc))
            error.exit_code = 2
            raise error from None


class ComponentList(click.ParamType):
    """A comma-separated list of component references (``name`` or ``name:key=value``), checked
    against the registry so an unknown name is a usage error that lists the choices."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self.name = f"{kind}[,{kind}...]"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> tuple[str, ...]:
        if isinstance(value, tuple):
            return value
        references = tuple(part.strip() for part in str(value).split(",") if part.strip())
        if not references:
            self.fail(f"give at least one {self.kind}", param, ctx)
        for reference in references:
            try:
                registry.get(self.kind, parse_reference(reference)[0])
            except TslpError as exc:
                self.fail(str(exc), param, ctx)
        return references


def choices_help(kind: str) -> str:
    return "Choices: " + ", ".join(registry.names(kind)) + "."


@click.group(cls=TslpGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="tslp")
def cli() -> None:
    """tslp: grasp exploration with learned priors (Thompson sampling whose Beta prior comes
    from a grasp-quality network).

    Third-party plugins are loaded from the 'tslp' entry-point group; set
    TSLP_DISABLE_PLUGIN_AUTOLOAD=1 to load only tslp's own.
    """
    for plugin in registry.broken:
        click.echo(
            f"tslp: warning: plugin {plugin.name!r} ({plugin.distribution} {plugin.version}) is broken: "
            f"{plugin.error}",
            err=True,
        )


@cli.command()
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
@click.option("-v", "--verbose", is_flag=True, help="Show the traceback of broken plugins.")
def plugins(as_json: bool, verbose: bool) -> None:
    """List the plugins and the components they register."""
    components = [
        {
            "kind": kind,
            "name": spec.name,
            "plugin": spec.plugin,
            "help": spec.help,
        }
        for kind in registry.components
        for spec in (registry.components[kind][n] for n in registry.names(kind))
    ]
    plugin_rows = [
        {
            "name": p.name,
            "distribution": p.distribution,
            "version": p.version,
            "status": p.status,
            "error": p.error,
            "hooks": list(p.hooks),
        }
        for p in registry.plugins
    ]
    if as_json:
        click.echo(json.dumps({"plugins": plugin_rows, "components": components}, indent=2))
        return
    dist_of = {p.name: f"{p.distribution} {p.version}" for p in registry.plugins}
    rows = [(c["kind"], c["name"], f"{c['plugin']} ({dist_of.get(c['plugin'], '')})", c["help"]) for c in components]
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(("kind", "name", "plugin"))]
    click.echo(f"{'kind':<{widths[0]}}  {'name':<{widths[1]}}  {'plugin':<{widths[2]}}  help")
    for row in rows:
        click.echo(f"{row[0]:<{widths[0]}}  {row[1]:<{widths[1]}}  {row[2]:<{widths[2]}}  {row[3]}")
    for p in registry.plugins:
        if p.status == "loaded":
            continue
        click.echo(f"\n{p.status}: {p.name} ({p.distribution} {p.version}): {p.error}")
        if verbose and p.traceback:
            click.echo(p.traceback.rstrip())
    if any(p.status == "disabled" for p in registry.plugins):
        click.echo(f"\n(third-party plugins are disabled because {DISABLE_AUTOLOAD_ENV} is set)")


def protocol_options(func: Any) -> Any:
    """The options shared by every command that runs the evaluation protocol."""
    options = [
        click.option(
            "--policies", type=ComponentList("policy"), default=",".join(PAPER_POLICIES), show_default=True,
            help="Comma-separated policies; parameters as name:key=value (e.g. ts:S=20). " + choices_help("policy"),
        ),
        click.option("--runs", type=click.IntRange(min=1), default=10, show_default=True,
                     help="Independent runs of each policy on each arm set."),
        click.option("--steps", type=click.IntRange(min=1), default=500, show_default=True,
                     help="Learning steps (grasp attempts) per run."),
        click.option("--eval-every", type=click.IntRange(min=1), default=10, show_default=True,
                     help="Evaluate the policy every this many steps, starting at step 0."),
        click.option("--eval-samples", type=click.IntRange(min=1), default=100, show_default=True,
                     help="Actions drawn, without learning, at each evaluation."),
        click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
                     help="Seed of every random stream; the same seed gives the same numbers."),
        click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True,
                     help="Processes to run the (arm set, policy) units in; results do not depend on it."),
        click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON."),
    ]
    for option in reversed(options):
        func = option(func)
    return func


def format_report(report: BanditReport) -> str:
    """The paper's Table I for one experiment: mean +- std and the 95 % CI per policy, and M."""
    config = report.experiment.config
    n_evals = len(range(0, config["steps"] + 1, config["eval_every"]))
    mismatch = report.summary()["prior_mismatch"]["mean"]
    lines = [
        f"arm sets: {len(report.arm_sets)} x K={report.arm_sets[0].prior.shape[0]}   runs per set: {config['runs']}   "
        f"steps: {config['steps']} ({n_evals} evaluations x {config['eval_samples']} actions)   seed: {report.experiment.seed}",
        "prior mismatch M: " + ("undefined (constant q or p)" if mismatch is None else f"{mismatch:.3f}")
        + f" (mean over {len(report.arm_sets)} arm sets)",
        "",
    ]
    width = max(len("policy"), *(len(p) for p in report.results))
    lines.append(f"{'policy':<{width}}  {'score':>7}  {'std':>6}  {'95% CI':>17}  {'n':>5}")
    for name in report.results:
        s = report.stats(name)
        lines.append(
            f"{name:<{width}}  {s.mean:7.2f}  {s.std:6.2f}  [{s.ci_low:6.2f}, {s.ci_high:6.2f}]  {s.n:5d}"
        )
    return "\n".join(lines)


@cli.command()
@click.argument("arms", type=click.Path(dir_okay=False))
@protocol_options
def bandit(arms: str, policies: tuple[str, ...], runs: int, steps: int, eval_every: int,
           eval_samples: int, seed: int, workers: int, as_json: bool) -> None:
    """Run the evaluation protocol on arm sets stored as arrays.

    ARMS is an .npz file with arrays q (prior) and p (truth) of shape (n_sets, K), values in
    [0, 1]. Prints the paper's Table I: per policy the score out of 100 (mean, std, 95 % CI
    over n_sets x runs rollouts) and the prior mismatch M.
    """
    arm_sets = load_arm_file(arms)
    protocol = EvaluationProtocol(steps=steps, eval_every=eval_every, eval_samples=eval_samples)
    report = run_experiment(
        arm_sets, policies, n_runs=runs, protocol=protocol, seed=seed, workers=workers,
        command="bandit", config={"arms": str(arms)},
    )
    click.echo(json.dumps(report.summary(), indent=2) if as_json else format_report(report))


registry.hook.tslp_register_commands(cli=cli)


def main() -> None:
    """Console-script entry point."""
    cli.main(prog_name="tslp")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
