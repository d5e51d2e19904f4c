"""Build components from the references users type (``"tslp-5"``, ``"ts:S=20"``)."""

from __future__ import annotations

from typing import Any

from tslp_core.errors import PluginError
from tslp_core.plugins import Registry, get_registry
from tslp_core.protocols import Policy, missing_members
from tslp_core.specs import ComponentSpec, PolicySpec, parse_reference


def resolve(kind: str, reference: str, registry: Registry | None = None) -> tuple[ComponentSpec, dict[str, Any]]:
    """The spec a reference names, with the parameters it sets; unknown names list the choices."""
    name, params = parse_reference(reference)
    spec = (registry or get_registry()).get(kind, name)
    return spec, params


def build(kind: str, reference: str, *args: Any, registry: Registry | None = None) -> Any:
    """Build the component a reference names; ``args`` go first to the factory (a gripper)."""
    spec, params = resolve(kind, reference, registry)
    return spec.build(*args, **params)


def build_policy(reference: str, registry: Registry | None = None) -> tuple[Policy, PolicySpec]:
    """A fresh policy for a reference, with its spec (which says whether it may see the truth).

    :raises PluginError: the object built lacks a method of the Policy protocol (said before any
        step runs, naming the policy and its plugin).
    """
    spec, params = resolve("policy", reference, registry)
    policy = spec.build(**params)
    missing = missing_members(policy, Policy)
    if missing:
        raise PluginError(
            f"policy {reference!r} of plugin {spec.plugin!r} has no {', '.join(missing)}: a policy needs "
            f"{', '.join(missing_members(object(), Policy))} (see tslp_core.protocols.Policy)"
        )
    return policy, spec  # type: ignore[return-value]  # kind "policy" holds PolicySpecs
