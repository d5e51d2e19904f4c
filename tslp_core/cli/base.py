"""The ``tslp`` group and what every command shares: error handling and registry-backed options.

Plugins are loaded once, when this module is imported, so that option choices (policies,
samplers, priors, oracles) come from the registry: a third-party policy shows up in ``--help``
and is accepted.
"""

from __future__ import annotations

from typing import Any

import click

from tslp_core import __version__
from tslp_core.errors import TslpError
from tslp_core.experiment import PAPER_POLICIES
from tslp_core.options import sensor_option, world_option
from tslp_core.plugins import get_registry
from tslp_core.specs import is_parameter, parse_plugin_option, parse_reference, split_references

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
        try:
            parts = split_references(str(value))
        except TslpError as exc:
            self.fail(str(exc), param, ctx)
        references = tuple(part for part in parts if part)
        if not references:
            self.fail(f"give at least one {self.kind}", param, ctx)
        if len(references) != len(parts):
            self.fail(f"{value!r} has an empty {self.kind} between commas; remove the extra comma", param, ctx)
        for reference in references:
            if is_parameter(reference):
                self.fail(f"parameter {reference!r} comes before any {self.kind}: write {self.kind}:{reference}",
                          param, ctx)
            try:
                registry.get(self.kind, parse_reference(reference)[0])
            except TslpError as exc:
                self.fail(str(exc), param, ctx)
        return references


class ComponentChoice(ComponentList):
    """One component reference (``name`` or ``name:key=value``) checked against the registry."""

    def __init__(self, kind: str) -> None:
        super().__init__(kind)
        self.name = kind

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> str:
        references = super().convert(value, param, ctx)
        if len(references) != 1:
            self.fail(f"give one {self.kind}, not {len(references)}", param, ctx)
        return references[0]

    def get_metavar(self, param: click.Parameter, ctx: click.Context | None = None) -> str:
        return "[" + "|".join(registry.names(self.kind)) + "]"


def choices_help(kind: str) -> str:
    return "Choices: " + ", ".join(registry.names(kind)) + "."


@click.group(cls=TslpGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="tslp")
def cli() -> None:
    """tslp: grasp exploration with learned priors (Thompson sampling whose Beta prior comes
    from a grasp-quality network).

    Third-party plugins are loaded from the 'tslp' entry-point group; set
    TSLP_DISABLE_PLUGIN_AUTOLOAD=1 to load only tslp's own, or TSLP_DISABLE_PLUGINS=NAME,NAME
    to leave out the plugins of those names (see `tslp plugins`).
    """
    for plugin in registry.plugins:
        who = f"plugin {plugin.name!r} ({plugin.distribution} {plugin.version})"
        if plugin.status == "broken":
            click.echo(f"tslp: warning: {who} is broken: {plugin.error}", err=True)
        for warning in plugin.warnings:
            click.echo(f"tslp: warning: {who} {warning}", err=True)


def component_options(func: Any) -> Any:
    """The options that choose the simulated world: sensor, physics, hand, sampler, prior,
    oracle and arm counts."""
    options = [
        sensor_option,
        world_option,
        click.option("--gripper", type=ComponentChoice("gripper"), default="yumi", show_default=True,
                     help="The hand (name or name:key=value)."),
        click.option("--sampler", type=ComponentChoice("sampler"), default="antipodal", show_default=True,
                     help="Proposes the arms on the depth image (e.g. antipodal:friction_coef=0.4)."),
        click.option("--prior", type=ComponentChoice("prior"), default="gqcnn", show_default=True,
                     help="Gives q, the prior of every arm (e.g. gqcnn:model_path=my.pt)."),
        click.option("--oracle", type=ComponentChoice("oracle"), default="wrench", show_default=True,
                     help="Gives p, the hidden truth (e.g. wrench:translation_sigma=0.005)."),
        click.option("--arms", type=click.IntRange(min=2), default=100, show_default=True,
                     help="Grasps (arms) per arm set."),
        click.option("--arm-sets", type=click.IntRange(min=1), default=10, show_default=True,
                     help="Independently sampled arm sets."),
    ]
    for option in reversed(options):
        func = option(func)
    return func


def _joined(ctx: click.Context, param: click.Parameter, value: tuple[tuple[str, ...], ...]) -> tuple[str, ...]:
    """Every repeat of a list option, in order (``--policies greedy --policies tslp-5``)."""
    return tuple(reference for references in value for reference in references)


def _plugin_options(ctx: click.Context, param: click.Parameter, value: tuple[str, ...]) -> dict[str, dict[str, Any]]:
    """``--plugin-option PLUGIN.NAME=VALUE`` repeats as ``{plugin: {name: value}}``, checked
    against the options the plugins declare (a usage error before any work)."""
    given: dict[str, dict[str, Any]] = {}
    try:
        for text in value:
            plugin, name, setting = parse_plugin_option(text)
            given.setdefault(plugin, {})[name] = setting
        registry.resolve_options(given)
    except TslpError as exc:
        raise click.BadParameter(str(exc), ctx, param) from None
    return given


def protocol_options(func: Any) -> Any:
    """The options shared by every command that runs the evaluation protocol."""
    options = [
        click.option(
            "--policies", type=ComponentList("policy"), multiple=True, default=[",".join(PAPER_POLICIES)],
            show_default=True, callback=_joined,
            help="Comma-separated policies, each with any parameters as name:key=value,key=value "
            "(e.g. ts:S=20,epsilon-greedy:epsilon=0.1,S=5; quote values holding ',' or ':'); may be repeated. "
            + choices_help("policy"),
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
        click.option("--plugin-option", "plugin_options", metavar="PLUGIN.NAME=VALUE", multiple=True,
                     callback=_plugin_options,
                     help="An option of a plugin's event hooks; may be repeated (tslp plugins -v lists them)."),
    ]
    for option in reversed(options):
        func = option(func)
    return func
