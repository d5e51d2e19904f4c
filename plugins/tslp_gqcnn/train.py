"""Training and evaluation of the GQ-CNN on a dataset directory (see dataset.py).

The loss is binary cross-entropy against the soft label p itself rather than against p > 0.5
(Dex-Net's classification target), because the prior is used as a calibrated probability: its
Beta pseudo-counts are S*q and S*(1-q). Validation is on the objects that the dataset's hash
split put in "val", never on other grasps of training objects; training stops when the
validation loss has not improved for ``patience`` epochs, and the weights kept are those of the
best epoch.

Augmentation (valid for a parallel jaw, whose two fingers are alike): gqcnn's ``symmetrize``,
i.e. the crop turned by 180 degrees (both axes flipped: the same grasp with the fingers
swapped) with probability 1/2, and mirrored across the jaw axis (rows flipped: the grasp on the
mirror image of the object, which resists the mirrored wrenches just as well) with probability
1/2; plus Gaussian depth noise of ``noise_std`` metres on every crop pixel.
"""

from __future__ import annotations

from collections.abc import Callable

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from tslp_core import __version__
from tslp_core.errors import InputError
from tslp_core.progress import progress_bar
from tslp_gqcnn.dataset import GraspDataset, load_split
from tslp_gqcnn.metrics import Metrics, log_loss, score_predictions
from tslp_gqcnn.network import GQCNN, parameter_count, predict
from tslp_gqcnn.checkpoint import load_model, save_model

THREADS = 2


@dataclass(frozen=True)
class TrainReport:
    """What a training run did: per-epoch mean losses, the best epoch (whose weights were saved)
    and the validation metrics of those weights."""

    out_path: str
    epochs_run: int
    best_epoch: int
    best_val_loss: float
    train_losses: tuple[float, ...]
    val_losses: tuple[float, ...]
    stopped_early: bool
    n_train: int
    n_val: int
    n_params: int
    seconds: float
    val_metrics: Metrics


def train(
    dataset_dir: str | os.PathLike[str],
    out_path: str | os.PathLike[str],
    *,
    epochs: int = 30,
    batch_size: int = 128,
    lr: float = 1e-3,
    seed: int = 0,
    patience: int = 5,
    noise_std: float = 0.001,
    progress: bool = True,
    on_epoch: Callable[[int, float, float], None] | None = None,
) -> TrainReport:
    """Train a GQ-CNN on the shards in ``dataset_dir`` and save the best weights to ``out_path``.

    Deterministic for a given seed (one ``torch.Generator`` draws the initial weights, the batch
    order and the augmentation; torch runs on THREADS threads). ``on_epoch(epoch, train_loss,
    val_loss)`` is called after every epoch, for logs where no progress bar shows.
    """
    if epochs < 1 or batch_size < 1 or patience < 1:
        raise InputError(f"epochs, batch size and patience must be >= 1, got {epochs}, {batch_size}, {patience}")
    if not (math.isfinite(lr) and lr > 0):
        raise InputError(f"learning rate must be a positive number, got {lr!r}")
    started = time.perf_counter()
    train_set, val_set = load_split(dataset_dir, "train"), load_split(dataset_dir, "val")
    for data in (train_set, val_set):
        if not len(data):
            raise InputError(
                f"dataset {str(dataset_dir)!r} has no {data.split} samples (the split is by object): "
                "generate data for more objects"
            )
    torch.set_num_threads(THREADS)
    generator = torch.Generator().manual_seed(seed)
    model = GQCNN(crop_size=train_set.crop.size)
    model.reset_parameters(generator)
    model.set_normalisation(*_statistics(train_set))
    optimiser = torch.optim.Adam(model.parameters(), lr=lr)
    loss_fn = torch.nn.BCEWithLogitsLoss()

    batches = math.ceil(len(train_set) / batch_size)
    metadata = {
        "dataset": str(Path(dataset_dir).resolve()), "tslp_version": __version__, "seed": seed, "lr": lr,
        "batch_size": batch_size, "n_train": len(train_set), "n_val": len(val_set), "n_params": parameter_count(model),
    }
    train_losses: list[float] = []
    val_losses: list[float] = []
    best_loss, best_epoch = math.inf, 0
    bar = progress_bar(epochs * batches, "batch", enabled=progress)
    for epoch in range(1, epochs + 1):
        model.train()
        order = torch.randperm(len(train_set), generator=generator).numpy()
        total = 0.0
        for start in range(0, len(order), batch_size):
            index = np.sort(order[start : start + batch_size])
            crops = _augment(torch.from_numpy(train_set.crops[index].astype(np.float32)), noise_std, generator)
            depths = torch.from_numpy(train_set.depths[index])
            labels = torch.from_numpy(train_set.p[index])
            loss = loss_fn(model(crops, depths), labels)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            total += loss.item() * len(index)
            bar.update(1)
        train_losses.append(total / len(train_set))
        val_losses.append(log_loss(predict(model, val_set.crops, val_set.depths), val_set.p))
        bar.set_postfix(epoch=epoch, train=f"{train_losses[-1]:.4f}", val=f"{val_losses[-1]:.4f}")
        if on_epoch is not None:
            on_epoch(epoch, train_losses[-1], val_losses[-1])
        if val_losses[-1] < best_loss:
            best_loss, best_epoch = val_losses[-1], epoch
            save_model(model, out_path, train_set.crop, {**metadata, "epoch": epoch, "val_loss": best_loss})
        elif epoch - best_epoch >= patience:
            break
    bar.close()
    best, _, _ = load_model(out_path)
    return TrainReport(
        out_path=str(out_path),
        epochs_run=len(train_losses),
        best_epoch=best_epoch,
        best_val_loss=best_loss,
        train_losses=tuple(train_losses),
        val_losses=tuple(val_losses),
        stopped_early=len(train_losses) < epochs,
        n_train=len(train_set),
        n_val=len(val_set),
        n_params=parameter_count(model),
        seconds=time.perf_counter() - started,
        val_metrics=score_predictions(predict(best, val_set.crops, val_set.depths), val_set.p),
    )


def evaluate(model_path: str | os.PathLike[str], data: GraspDataset) -> Metrics:
    """Metrics of the model in ``model_path`` on ``data`` (accuracy, AUC, Brier, calibration)."""
    model, crop, _ = load_model(model_path)
    if crop != data.crop:
        raise InputError(
            f"model {str(model_path)!r} takes {crop.window} px crops resampled to {crop.size}, the dataset holds "
            f"{data.crop.window} -> {data.crop.size}: evaluate on a dataset made with the model's crop"
        )
    if not len(data):
        raise InputError(f"no {data.split} samples to evaluate on: choose another split or dataset")
    torch.set_num_threads(THREADS)
    return score_predictions(predict(model, data.crops, data.depths), data.p)


def _statistics(data: GraspDataset, chunk: int = 4096) -> tuple[float, float, float, float]:
    """Mean and standard deviation of all crop pixels and of the grasp depths (float64 sums
    over float16 chunks)."""
    total = total_sq = 0.0
    for start in range(0, len(data), chunk):
        block = data.crops[start : start + chunk].astype(np.float64)
        total += float(block.sum())
        total_sq += float(np.square(block).sum())
    count = data.crops.size
    crop_mean = total / count
    crop_std = math.sqrt(max(total_sq / count - crop_mean**2, 0.0))
    depths = data.depths.astype(np.float64)
    return crop_mean, crop_std, float(depths.mean()), float(depths.std())


def _augment(crops: torch.Tensor, noise_std: float, generator: torch.Generator) -> torch.Tensor:
    n = len(crops)
    turn = (torch.rand(n, generator=generator) < 0.5)[:, None, None, None]
    mirror = (torch.rand(n, generator=generator) < 0.5)[:, None, None, None]
    crops = torch.where(turn, crops.flip(2, 3), crops)
    crops = torch.where(mirror, crops.flip(2), crops)
    if noise_std > 0:
        crops = crops + noise_std * torch.randn(crops.shape, generator=generator)
    return crops

