"""The plugin manager: loads entry points one by one and builds the registry of components.

pluggy's ``load_setuptools_entrypoints`` stops at the first plugin that fails to import; here
each entry point of the ``tslp`` group is imported and registered on its own, so that a broken
plugin is reported by name (with its error) and the rest still load. Setting the environment
variable ``TSLP_DISABLE_PLUGIN_AUTOLOAD`` to a non-empty value skips every entry point that does
not belong to the ``tslp`` distribution itself; ``TSLP_DISABLE_PLUGINS=name,name`` skips the
plugins of those entry-point names (any plugin, tslp's own included).
"""

from __future__ import annotations

import difflib
import os
import traceback
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from importlib.metadata import EntryPoint, entry_points
from typing import Any

import pluggy

from tslp_core import hookspecs
from tslp_core.errors import PluginError, PluginWarning, TslpError
from tslp_core.specs import SPEC_KINDS, ComponentSpec, OptionSpec

ENTRY_POINT_GROUP = "tslp"
FIRST_PARTY_DISTRIBUTION = "tslp"
DISABLE_AUTOLOAD_ENV = "TSLP_DISABLE_PLUGIN_AUTOLOAD"
DISABLE_PLUGINS_ENV = "TSLP_DISABLE_PLUGINS"

_REGISTRATION_HOOKS = {
    "policy": "tslp_register_policies",
    "gripper": "tslp_register_grippers",
    "sampler": "tslp_register_samplers",
    "prior": "tslp_register_priors",
    "oracle": "tslp_register_oracles",
    "object-source": "tslp_register_object_sources",
}


@dataclass(frozen=True)
class PluginInfo:
    """One plugin as ``tslp plugins`` shows it."""

    name: str
    distribution: str
    version: str
    status: str  # "loaded", "broken" or "disabled"
    error: str = ""
    traceback: str = ""
    hooks: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()  # problems that leave the plugin loaded (a misspelt hook name)

    @property
    def first_party(self) -> bool:
        return self.distribution == FIRST_PARTY_DISTRIBUTION


@dataclass
class Registry:
    """All components registered by the loaded plugins, by kind and name."""

    plugin_manager: pluggy.PluginManager
    plugins: list[PluginInfo]
    components: dict[str, dict[str, ComponentSpec]] = field(default_factory=dict)
    options: dict[str, dict[str, OptionSpec]] = field(default_factory=dict)  # plugin -> name -> spec
    silenced: set[str] = field(default_factory=set)  # plugins whose event hook raised

    @property
    def hook(self) -> Any:
        """The hook relay, for firing event hooks: ``registry.hook.tslp_experiment_started(...)``."""
        return self.plugin_manager.hook

    def names(self, kind: str) -> list[str]:
        """The registered names of one kind, sorted."""
        return sorted(self.components.get(kind, {}))

    def get(self, kind: str, name: str) -> ComponentSpec:
        """The spec of ``kind`` called ``name``; an unknown name lists the choices."""
        specs = self.components.get(kind, {})
        key = name.strip().lower()
        if key in specs:
            return specs[key]
        choices = ", ".join(sorted(specs)) or "none registered"
        close = difflib.get_close_matches(key, list(specs), n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise PluginError(f"unknown {kind} {name!r}; choices: {choices}.{hint}")

    def resolve_options(self, given: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, dict[str, Any]]:
        """Every declared plugin option, by plugin and name: the given value (converted to its
        type) or the default. An unknown plugin or name is a one-line PluginError listing the
        choices, raised before any work."""
        given = given or {}
        for plugin, values in given.items():
            if plugin not in self.options:
                with_options = ", ".join(sorted(self.options)) or "none"
                raise PluginError(f"plugin {plugin!r} declares no options; plugins with options: {with_options}")
            unknown = sorted(set(values) - set(self.options[plugin]))
            if unknown:
                close = difflib.get_close_matches(unknown[0], list(self.options[plugin]), n=1)
                hint = f" Did you mean {plugin}.{close[0]}?" if close else ""
                raise PluginError(
                    f"plugin {plugin!r} has no option {unknown[0]!r}; its options: "
                    f"{', '.join(sorted(self.options[plugin]))}.{hint}"
                )
        return {
            plugin: {
                name: spec.convert(given[plugin][name], plugin) if name in given.get(plugin, {}) else spec.default
                for name, spec in specs.items()
            }
            for plugin, specs in self.options.items()
        }

    def versions(self) -> dict[str, str]:
        """Loaded plugin name -> "distribution version", for recording with every experiment."""
        return {p.name: f"{p.distribution} {p.version}" for p in self.plugins if p.status == "loaded"}

    @property
    def broken(self) -> list[PluginInfo]:
        return [p for p in self.plugins if p.status == "broken"]

    def notify(self, hook_name: str, **kwargs: Any) -> None:
        """Fire the event hook ``hook_name`` on every plugin, one at a time.

        An event hook observes; its bug must not end the experiment it observes. A plugin whose
        hook raises is reported in one :class:`~tslp_core.errors.PluginWarning` line (the plugin,
        the hook, the error) and hears no further events from this registry; the experiment, its
        results and the other plugins go on. A :class:`~tslp_core.errors.TslpError` is the
        plugin telling the user that their input is wrong (a recording path that cannot be
        written): it stops the run, as any input error does.
        """
        for impl in getattr(self.plugin_manager.hook, hook_name).get_hookimpls():
            if impl.plugin_name in self.silenced:
                continue
            try:
                impl.function(**{name: kwargs[name] for name in impl.argnames})
            except TslpError:
                raise
            except Exception as exc:  # an observer's bug must not lose the results
                self.silenced.add(impl.plugin_name)
                warnings.warn(PluginWarning(
                    f"plugin {impl.plugin_name!r} failed in {hook_name} ({_one_line(exc)}); it hears no more "
                    "events in this run, and the run goes on"
                ), stacklevel=2)


def _one_line(exc: BaseException) -> str:
    message = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {message}" if message else type(exc).__name__


def _distribution(ep: EntryPoint) -> tuple[str, str]:
    dist = getattr(ep, "dist", None)
    if dist is None:
        return "unknown", "unknown"
    return dist.metadata["Name"] or "unknown", dist.version or "unknown"


def _new_manager() -> pluggy.PluginManager:
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    return pm


def _load_entry_points(
    pm: pluggy.PluginManager, eps: Iterable[EntryPoint], autoload: bool, disabled: frozenset[str] = frozenset()
) -> list[PluginInfo]:
    """Import and register each entry point on its own; tslp's own come first, so that a third
    party can never take a name (of a plugin or of a component) away from them. Entry points
    named in ``disabled`` are not imported."""
    infos = []
    owners: dict[str, str] = {}  # plugin name -> its distribution
    for ep in sorted(eps, key=lambda e: (_distribution(e)[0] != FIRST_PARTY_DISTRIBUTION, e.name)):
        dist, version = _distribution(ep)
        if not autoload and dist != FIRST_PARTY_DISTRIBUTION:
            infos.append(PluginInfo(ep.name, dist, version, "disabled", f"{DISABLE_AUTOLOAD_ENV} is set"))
            continue
        if ep.name in disabled:
            infos.append(PluginInfo(ep.name, dist, version, "disabled", f"{DISABLE_PLUGINS_ENV} names it"))
            continue
        if ep.name in owners:
            infos.append(PluginInfo(
                ep.name, dist, version, "broken",
                f"its entry point name {ep.name!r} is already the name of a plugin of {owners[ep.name]}; "
                "rename the entry point in its pyproject.toml",
            ))
            continue
        try:
            plugin = ep.load()
            pm.register(plugin, name=ep.name)
        except Exception as exc:  # a plugin's own bug must not take the others down
            infos.append(PluginInfo(ep.name, dist, version, "broken", _one_line(exc), traceback.format_exc()))
            continue
        owners[ep.name] = dist
        infos.append(_loaded(pm, plugin, ep.name, dist, version))
    return infos


def _loaded(pm: pluggy.PluginManager, plugin: object, name: str, dist: str, version: str) -> PluginInfo:
    """A registered plugin's info: the hooks it implements, and a warning for each function
    marked as a hook that no hook spec names (a misspelling would otherwise be silently ignored)."""
    callers = pm.get_hookcallers(plugin) or ()
    known = sorted(h.name for h in callers if h.has_spec())
    warnings = []
    for caller in sorted((h for h in callers if not h.has_spec()), key=lambda h: h.name):
        close = difflib.get_close_matches(caller.name, _hook_names(pm), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else f"; tslp's hooks are listed in {hookspecs.__name__}"
        warnings.append(f"implements {caller.name!r}, which is not a tslp hook, so it is never called{hint}")
    return PluginInfo(name, dist, version, "loaded", hooks=tuple(known), warnings=tuple(warnings))


def _hook_names(pm: pluggy.PluginManager) -> list[str]:
    return [name for name in dir(pm.hook) if name.startswith("tslp_") and getattr(pm.hook, name).has_spec()]


def _collect_components(
    pm: pluggy.PluginManager, infos: list[PluginInfo]
) -> tuple[dict[str, dict[str, ComponentSpec]], dict[str, dict[str, OptionSpec]]]:
    """Call each plugin's registration hooks on its own, so a failure is pinned on that plugin:
    its components by kind and name, and its options by plugin and name.

    A plugin whose hook raises, returns something other than specs, or registers a name another
    plugin already has (tslp's own plugins register first) is marked broken and unregistered,
    its components and options removed: the others keep working."""
    by_name = {info.name: i for i, info in enumerate(infos) if info.status == "loaded"}
    components: dict[str, dict[str, ComponentSpec]] = {kind: {} for kind in _REGISTRATION_HOOKS}
    options: dict[str, dict[str, OptionSpec]] = {}

    def mark_broken(plugin_name: str, error: str, trace: str = "") -> None:
        info = infos[by_name[plugin_name]]
        infos[by_name[plugin_name]] = PluginInfo(
            info.name, info.distribution, info.version, "broken", error, trace, warnings=info.warnings
        )
        pm.unregister(name=plugin_name)
        options.pop(plugin_name, None)
        for table in components.values():
            for name in [n for n, s in table.items() if s.plugin == plugin_name]:
                del table[name]

    for kind, hook_name in _REGISTRATION_HOOKS.items():
        spec_class = SPEC_KINDS[kind]
        impls = getattr(pm.hook, hook_name).get_hookimpls()
        for impl in sorted(impls, key=lambda i: not infos[by_name[i.plugin_name]].first_party):
            plugin_name = impl.plugin_name
            try:
                specs = list(impl.function() or ())
                for spec in specs:
                    if not isinstance(spec, spec_class):
                        raise PluginError(f"{hook_name} returned {type(spec).__name__}, expected {spec_class.__name__}")
            except Exception as exc:
                mark_broken(plugin_name, f"{hook_name} failed: {_one_line(exc)}", traceback.format_exc())
                continue
            taken = [spec for spec in specs if spec.name in components[kind]]
            if taken:
                owner = components[kind][taken[0].name].plugin
                mark_broken(
                    plugin_name,
                    f"it registers {kind} {taken[0].name!r}, a name plugin {owner!r} already registered; "
                    f"rename the {kind} in plugin {plugin_name!r} (its components are unavailable until then)",
                )
                continue
            for spec in specs:
                components[kind][spec.name] = _with_plugin(spec, plugin_name)

    for impl in pm.hook.tslp_register_options.get_hookimpls():
        try:
            declared = list(impl.function() or ())
            for spec in declared:
                if not isinstance(spec, OptionSpec):
                    raise PluginError(f"tslp_register_options returned {type(spec).__name__}, expected OptionSpec")
            names = [spec.name for spec in declared]
            if len(set(names)) != len(names):
                raise PluginError(f"option {next(n for n in names if names.count(n) > 1)!r} is declared twice")
        except Exception as exc:
            mark_broken(impl.plugin_name, f"tslp_register_options failed: {_one_line(exc)}", traceback.format_exc())
            continue
        if declared:
            options[impl.plugin_name] = {spec.name: spec for spec in declared}
    return components, options


def _with_plugin(spec: ComponentSpec, plugin_name: str) -> ComponentSpec:
    object.__setattr__(spec, "plugin", plugin_name)
    return spec


def build_registry(
    eps: Iterable[EntryPoint] | None = None,
    *,
    extra_plugins: Iterable[tuple[str, object]] = (),
    autoload: bool | None = None,
    disabled: Iterable[str] | None = None,
) -> Registry:
    """Load the plugins and collect their components.

    :param eps: entry points to load; by default those of the ``tslp`` group.
    :param extra_plugins: (name, module-or-object) pairs registered directly, for tests.
    :param autoload: load third-party entry points; by default unless the environment variable
        ``TSLP_DISABLE_PLUGIN_AUTOLOAD`` is set.
    :param disabled: entry-point names not to load; by default those in the comma-separated
        environment variable ``TSLP_DISABLE_PLUGINS``.
    """
    if autoload is None:
        autoload = not os.environ.get(DISABLE_AUTOLOAD_ENV)
    if disabled is None:
        disabled = os.environ.get(DISABLE_PLUGINS_ENV, "").split(",")
    disabled = frozenset(name.strip() for name in disabled if name.strip())
    if eps is None:
        eps = entry_points(group=ENTRY_POINT_GROUP)
    pm = _new_manager()
    infos = _load_entry_points(pm, eps, autoload, disabled)
    for name, plugin in extra_plugins:
        pm.register(plugin, name=name)
        infos.append(_loaded(pm, plugin, name, "local", ""))
    components, options = _collect_components(pm, infos)
    return Registry(pm, infos, components, options)


@lru_cache(maxsize=1)
def get_registry() -> Registry:
    """The process-wide registry, built on first use."""
    return build_registry()
