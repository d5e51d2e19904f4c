"""The GQ-CNN: Dex-Net 4.0's parallel-jaw architecture, resized for 32 x 32 crops on a CPU.

Dex-Net 4.0 (gqcnn ``cfg/train_dex-net_4.0_pj.yaml``) on 96 x 96 crops: an image stream of four
convolutions, 16 filters each, of 9, 5, 5 and 5 px with 2 x 2 max-pooling after the second and
the fourth, then fc3 (128); a pose stream pc1 (16) on the grasp depth; fc4 (128) on both; fc5.
Here the layers, filter counts and filter sizes are Dex-Net 4.0's; padding is "same" rather than
"valid" (valid 9-5-5-5 filters leave 1 px of a 32 px crop) and conv1_1 has stride 2: on this
machine's two cores the 32 x 32 x 16 activation maps of a stride-1 conv1_1 made 1000 grasps take
215 ms instead of 42 ms (memory-bound, not compute-bound). fc5 gives one logit (sigmoid ->
P(success)) instead of two softmax scores. With 32 x 32 crops: 72,177 parameters (conv 20,560,
fc3 32,896, pc1 32, fc4 18,560, fc5 129), 0.3 MB of float32 weights.

Normalisation is part of the module: the crop and depth means and standard deviations of the
training set are buffers, so they are saved and loaded with the weights.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

ARCHITECTURE = "tslp-gqcnn-4.0-cpu"
FILTERS = 16
FC_SIZE = 128
POSE_SIZE = 16
# Grasps per forward pass when scoring: a chunk's activations (128 x 16 x 16 x 16 floats, 2 MB)
# stay in cache. On this 2-core machine 1000 grasps took 42 ms in chunks of 128, 57 ms of 256,
# 60 ms of 1024.
CHUNK = 128


class GQCNN(nn.Module):
    """P(success) logit of a grasp from its crop (N, 1, S, S) and its depth (N, 1), both in
    metres (the crop relative to the grasp depth); S must be a multiple of 8."""

    def __init__(self, crop_size: int = 32) -> None:
        super().__init__()
        if crop_size < 8 or crop_size % 8:
            raise ValueError(f"GQCNN crop size must be a positive multiple of 8, got {crop_size}")
        self.crop_size = crop_size
        self.conv1_1 = nn.Conv2d(1, FILTERS, 9, stride=2, padding=4)
        self.conv1_2 = nn.Conv2d(FILTERS, FILTERS, 5, padding=2)
        self.conv2_1 = nn.Conv2d(FILTERS, FILTERS, 5, padding=2)
        self.conv2_2 = nn.Conv2d(FILTERS, FILTERS, 5, padding=2)
        self.pool = nn.MaxPool2d(2)
        self.fc3 = nn.Linear(FILTERS * (crop_size // 8) ** 2, FC_SIZE)
        self.pc1 = nn.Linear(1, POSE_SIZE)
        self.fc4 = nn.Linear(FC_SIZE + POSE_SIZE, FC_SIZE)
        self.fc5 = nn.Linear(FC_SIZE, 1)
        for name in ("crop_mean", "depth_mean"):
            self.register_buffer(name, torch.zeros(()))
        for name in ("crop_std", "depth_std"):
            self.register_buffer(name, torch.ones(()))

    def set_normalisation(self, crop_mean: float, crop_std: float, depth_mean: float, depth_std: float) -> None:
        """Store the training set's statistics (standard deviations floored at 1e-6)."""
        self.crop_mean.fill_(crop_mean)
        self.crop_std.fill_(max(crop_std, 1e-6))
        self.depth_mean.fill_(depth_mean)
        self.depth_std.fill_(max(depth_std, 1e-6))

    def reset_parameters(self, generator: torch.Generator) -> None:
        """He-uniform weights and zero biases drawn from ``generator`` alone (no global RNG)."""
        for layer in (self.conv1_1, self.conv1_2, self.conv2_1, self.conv2_2, self.fc3, self.pc1, self.fc4, self.fc5):
            nn.init.kaiming_uniform_(layer.weight, nonlinearity="relu", generator=generator)
            nn.init.zeros_(layer.bias)

    def forward(self, crops: torch.Tensor, depths: torch.Tensor) -> torch.Tensor:
        x = (crops - self.crop_mean) / self.crop_std
        x = torch.relu(self.conv1_1(x))
        x = self.pool(torch.relu(self.conv1_2(x)))
        x = torch.relu(self.conv2_1(x))
        x = self.pool(torch.relu(self.conv2_2(x)))
        x = torch.relu(self.fc3(x.flatten(1)))
        pose = torch.relu(self.pc1((depths - self.depth_mean) / self.depth_std))
        x = torch.relu(self.fc4(torch.cat([x, pose], dim=1)))
        return self.fc5(x).squeeze(1)


def parameter_count(model: nn.Module) -> int:
    """Trainable parameters of ``model``."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def predict(model: GQCNN, crops: np.ndarray, depths: np.ndarray, *, chunk: int = CHUNK) -> np.ndarray:
    """P(success) (N,) float64 for crops (N, 1, S, S) and depths (N, 1), in chunks of ``chunk``
    grasps under ``torch.no_grad()``."""
    out = np.empty(len(depths), dtype=np.float64)
    was_training = model.training
    model.eval()
    with torch.no_grad():
        for start in range(0, len(depths), chunk):
            images = torch.from_numpy(np.asarray(crops[start : start + chunk], dtype=np.float32))
            z = torch.from_numpy(np.asarray(depths[start : start + chunk], dtype=np.float32))
            out[start : start + chunk] = torch.sigmoid(model(images, z)).double().numpy()
    model.train(was_training)
    return out
