"""First-party grippers: Dex-Net's parallel jaws (ABB YuMi, Robotiq 85, Baxter)."""

from __future__ import annotations

from tslp_core import hookimpl
from tslp_core.specs import GripperSpec


@hookimpl
def tslp_register_grippers() -> list[GripperSpec]:
    return [
        GripperSpec(
            "yumi", "tslp_grippers.parallel_jaw:yumi",
            "ABB YuMi parallel jaw (Dex-Net): opening 0-0.05 m, 20 N per jaw",
        ),
        GripperSpec(
            "robotiq-85", "tslp_grippers.parallel_jaw:robotiq_85",
            "Robotiq 2F-85 parallel jaw (Dex-Net): opening 0-0.085 m, 235 N per jaw",
        ),
        GripperSpec(
            "baxter", "tslp_grippers.parallel_jaw:baxter",
            "Rethink Baxter parallel jaw (Dex-Net): opening 0.025-0.06 m, 30 N per jaw",
        ),
    ]
