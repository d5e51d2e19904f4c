"""From what a user types to a scene: object references, sources and splits.

``random-urdfs/007`` names one object of a source, ``random-urdfs:test`` a split of it, and a
path ending in a mesh extension a mesh file (read by the ``mesh`` source).
"""

from __future__ import annotations

from typing import Any

from tslp_core.objects import ObjectModel, ObjectSource, parse_object_id
from tslp_core.plugins import Registry, get_registry


def object_source(name: str, registry: Registry | None = None, **params: Any) -> ObjectSource:
    """Build the object source registered as ``name``; unknown names list the choices."""
    return (registry or get_registry()).get("object-source", name).build(**params)


def load_object(reference: str, registry: Registry | None = None, **params: Any) -> ObjectModel:
    """Load the object a reference names (``SOURCE/ID`` or a mesh file path)."""
    source_name, object_id = parse_object_id(reference)
    return object_source(source_name, registry, **params).load(object_id)


def list_objects(selection: str, registry: Registry | None = None) -> list[str]:
    """The ids of ``SOURCE`` or of ``SOURCE:SPLIT`` (for example ``random-urdfs:test``)."""
    source_name, _, split = selection.partition(":")
    return object_source(source_name, registry).list_objects(split or None)
