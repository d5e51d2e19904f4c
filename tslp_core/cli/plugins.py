"""``tslp plugins``: one view of the registry, as a table or JSON."""

from __future__ import annotations

import json

import click

from tslp_core import hookspecs
from tslp_core.cli.base import cli, registry
from tslp_core.plugins import DISABLE_AUTOLOAD_ENV, Registry
from tslp_core.specs import ComponentSpec, OptionSpec


@cli.command()
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
@click.option("-v", "--verbose", is_flag=True,
              help="Show every component's parameters (name:key=value) and the traceback of broken plugins.")
@click.option("--hooks", "show_hooks", is_flag=True, help="Show which plugin implements which hook.")
def plugins(as_json: bool, verbose: bool, show_hooks: bool) -> None:
    """List the plugins, the components they register and the options they take.

    Disable plugins by entry-point name with TSLP_DISABLE_PLUGINS=name,name; every third-party
    plugin with TSLP_DISABLE_PLUGIN_AUTOLOAD=1.
    """
    if show_hooks:
        _echo_hooks(registry, as_json)
        return
    components = [
        {
            "kind": kind,
            "name": spec.name,
            "plugin": spec.plugin,
            "help": spec.help,
            "parameters": _parameters(spec),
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
            "warnings": list(p.warnings),
            "options": [_option_info(spec) for spec in registry.options.get(p.name, {}).values()],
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
    for row, component in zip(rows, components):
        click.echo(f"{row[0]:<{widths[0]}}  {row[1]:<{widths[1]}}  {row[2]:<{widths[2]}}  {row[3]}")
        if verbose and isinstance(component["parameters"], str):
            click.echo(f"{'':<{widths[0] + 2}}parameters {component['parameters']}")
        elif verbose:
            for parameter in component["parameters"]:
                declared = f"{parameter['name']}: {parameter['type']} = {parameter['default']!r}"
                click.echo(f"{'':<{widths[0] + 2}}  {declared}  {parameter['help']}".rstrip())
    with_options = [p for p in plugin_rows if p["options"]]
    if with_options:
        click.echo("\nplugin options (--plugin-option PLUGIN.NAME=VALUE):")
        for p in with_options:
            for option in p["options"]:
                declared = f"{p['name']}.{option['name']}: {option['type']} = {option['default']!r}"
                click.echo(f"  {declared}  {option['help']}")
    for p in registry.plugins:
        if p.status == "loaded":
            continue
        click.echo(f"\n{p.status}: {p.name} ({p.distribution} {p.version}): {p.error}")
        if verbose and p.traceback:
            click.echo(p.traceback.rstrip())
    if any(DISABLE_AUTOLOAD_ENV in p.error for p in registry.plugins if p.status == "disabled"):
        click.echo(f"\n(third-party plugins are disabled because {DISABLE_AUTOLOAD_ENV} is set)")


def _option_info(spec: OptionSpec) -> dict:
    kind = spec.value_type
    return {"name": spec.name, "type": kind.__name__ if kind else "any", "default": spec.default, "help": spec.help}


def _echo_hooks(registry: Registry, as_json: bool) -> None:
    """Every hook, in the order tslp calls them, with the plugins that implement it."""
    pm = registry.plugin_manager
    names = [name for name in vars(hookspecs) if name.startswith("tslp_") and getattr(pm.hook, name, None)]
    table = {name: [impl.plugin_name for impl in getattr(pm.hook, name).get_hookimpls()] for name in names}
    if as_json:
        click.echo(json.dumps(table, indent=2))
        return
    width = max(map(len, table))
    for name, implementers in table.items():
        click.echo(f"{name:<{width}}  {', '.join(implementers) or '-'}")


def _parameters(spec: ComponentSpec) -> list[dict] | str:
    """A component's parameters, or why they cannot be listed (its factory fails to import)."""
    try:
        return spec.parameter_info()
    except Exception as exc:  # listing must not fail on one plugin's import error
        return f"unavailable: {type(exc).__name__}: {exc}"
