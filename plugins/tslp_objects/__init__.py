"""First-party object sources: pybullet's random_urdfs dataset and any mesh file.

Registration imports nothing heavy: the factories are lazy ``"module:attribute"`` references.
"""

from __future__ import annotations

from tslp_core import hookimpl
from tslp_core.specs import ObjectSourceSpec


@hookimpl
def tslp_register_object_sources() -> list[ObjectSourceSpec]:
    return [
        ObjectSourceSpec(
            name="random-urdfs",
            factory="tslp_objects.random_urdfs:RandomUrdfs",
            help="pybullet's 1000 random_urdfs objects (splits train: 900, test: ids ending in 0), "
            "rescaled the Dex-Net way to a 4 cm smallest dimension",
        ),
        ObjectSourceSpec(
            name="mesh",
            factory="tslp_objects.mesh_file:MeshFiles",
            help="any mesh file (.obj .stl .ply .off .glb), given by path; scale converts its units to metres",
        ),
    ]
