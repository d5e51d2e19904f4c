"""GQ-CNN prior: a grasp-quality network trained on tslp's own simulated data.

Registers the prior "gqcnn" and the command group ``tslp prior`` (train, evaluate). Nothing
here imports torch; it is imported when a GQCNNPrior is built or a command runs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from tslp_core import hookimpl
from tslp_core.specs import PriorSpec

if TYPE_CHECKING:
    import click


@hookimpl
def tslp_register_priors() -> list[PriorSpec]:
    return [
        PriorSpec(
            "gqcnn", "tslp_gqcnn.prior:GQCNNPrior",
            "GQ-CNN (Dex-Net 4.0 shape) on a 32x32 depth crop and the grasp depth; parallel-jaw grasps",
        )
    ]


@hookimpl
def tslp_register_commands(cli: click.Group) -> None:
    from tslp_gqcnn.cli import prior_group

    cli.add_command(prior_group)
