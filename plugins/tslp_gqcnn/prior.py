"""The GQ-CNN as a :class:`~tslp_core.protocols.PriorModel`: crops for all grasps in one
sampling call, then one forward pass in chunks. torch is imported when a prior is built, not
when this module is."""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

import numpy as np

from tslp_core.types import FloatArray, ImageGrasps, Observation, ParallelJawGrasps
from tslp_gqcnn.crops import extract_crops, image_grasps


def default_weights_path() -> Path:
    """The weights shipped in the package: ``tslp_gqcnn/weights/gqcnn.pt``."""
    return Path(str(resources.files("tslp_gqcnn").joinpath("weights", "gqcnn.pt")))


class GQCNNPrior:
    """P(success) of parallel-jaw grasps from a trained GQ-CNN.

    :param model_path: a checkpoint written by `tslp prior train`; None means the shipped weights
    :param chunk: grasps sent through the network at a time (memory against speed)
    """

    def __init__(self, model_path: str | os.PathLike[str] | None = None, *, chunk: int = 128) -> None:
        from tslp_gqcnn.checkpoint import load_model  # imports torch

        self.model_path = Path(model_path) if model_path is not None else default_weights_path()
        self.model, self.crop, self.metadata = load_model(self.model_path)
        self.chunk = int(chunk)

    def score(self, observation: Observation, grasps: ParallelJawGrasps | ImageGrasps) -> FloatArray:
        """P(success) in [0, 1] of each grasp: shape (N,)."""
        from tslp_gqcnn.network import predict

        crops = extract_crops(observation, image_grasps(observation, grasps), self.crop)
        if not len(crops):
            return np.zeros(0)
        return predict(self.model, crops.images, crops.depths, chunk=self.chunk)
