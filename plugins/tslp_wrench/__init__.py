"""First-party quality oracle: Dex-Net's robust wrench resistance for parallel-jaw grasps."""

from __future__ import annotations

from tslp_core import hookimpl
from tslp_core.specs import OracleSpec


@hookimpl
def tslp_register_oracles() -> list[OracleSpec]:
    return [
        OracleSpec(
            "wrench", "tslp_wrench.oracle:RobustWrenchOracle",
            "robust wrench resistance (Dex-Net): share of jittered grasps whose contacts hold the object up",
        ),
    ]
