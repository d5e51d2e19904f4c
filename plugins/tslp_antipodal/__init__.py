"""tslp plugin: Dex-Net 2.0's antipodal depth-image grasp sampler for parallel-jaw grippers.

Registration imports nothing heavy; the sampler lives in :mod:`tslp_antipodal.sampler`.
"""

from __future__ import annotations

from tslp_core import hookimpl
from tslp_core.specs import SamplerSpec


@hookimpl
def tslp_register_samplers() -> list[SamplerSpec]:
    """The "antipodal" sampler; its factory takes the gripper first, then AntipodalParams fields."""
    return [
        SamplerSpec(
            name="antipodal",
            factory="tslp_antipodal.sampler:make_sampler",
            help="Dex-Net 2.0 antipodal pairs of depth-image edges within the friction cone, for parallel jaws",
        )
    ]
