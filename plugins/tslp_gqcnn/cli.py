"""``tslp prior``: train the GQ-CNN on a dataset directory and evaluate a weights file.

torch is imported inside the commands, so that ``tslp --help`` stays fast.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import click


@click.group("prior")
def prior_group() -> None:
    """Train and evaluate the GQ-CNN prior on simulated grasp datasets."""


@prior_group.command("train")
@click.argument("dataset_dir", type=click.Path(file_okay=False))
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False),
              help="Weights file to write (the best epoch's weights).")
@click.option("--epochs", type=click.IntRange(min=1), default=30, show_default=True, help="Most epochs to train.")
@click.option("--batch-size", type=click.IntRange(min=1), default=128, show_default=True, help="Grasps per step.")
@click.option("--lr", type=click.FloatRange(min=0, min_open=True), default=1e-3, show_default=True,
              help="Adam learning rate.")
@click.option("--patience", type=click.IntRange(min=1), default=5, show_default=True,
              help="Stop after this many epochs without a better validation loss.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of the initial weights, batch order and augmentation.")
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
def train_command(dataset_dir: str, out_path: str, epochs: int, batch_size: int, lr: float, patience: int,
                  seed: int, as_json: bool) -> None:
    """Train a GQ-CNN on the shards in DATASET_DIR (its "train" objects; early stopping on its
    "val" objects) and save the weights of the best epoch to --out."""
    from tslp_gqcnn.metrics import format_metrics
    from tslp_gqcnn.train import train

    report = train(dataset_dir, out_path, epochs=epochs, batch_size=batch_size, lr=lr, seed=seed,
                   patience=patience, progress=not as_json)
    if as_json:
        click.echo(json.dumps(asdict(report), indent=2))
        return
    size_kb = Path(out_path).stat().st_size / 1024
    click.echo(
        f"trained on {report.n_train} grasps, validated on {report.n_val} (held-out objects); "
        f"{report.n_params} parameters"
    )
    click.echo(
        f"epochs: {report.epochs_run}{' (early stop)' if report.stopped_early else ''}, best {report.best_epoch} "
        f"(val loss {report.best_val_loss:.4f}) in {report.seconds:.1f} s"
    )
    click.echo(f"weights: {out_path} ({size_kb:.0f} KiB)\n\nvalidation:")
    click.echo(format_metrics(report.val_metrics))


@prior_group.command("evaluate")
@click.argument("model", type=click.Path(dir_okay=False))
@click.option("--data", "dataset_dir", required=True, type=click.Path(file_okay=False),
              help="Dataset directory (shards written by the dataset writer).")
@click.option("--split", type=click.Choice(["all", "train", "val"]), default="all", show_default=True,
              help="Which objects of the dataset to evaluate on (val: those held out from training).")
@click.option("--json", "as_json", is_flag=True, help="Print the metrics as JSON.")
def evaluate_command(model: str, dataset_dir: str, split: str, as_json: bool) -> None:
    """Score the weights file MODEL on a dataset: accuracy at 0.5, ROC AUC, Brier score and a
    10-bin calibration table against the labels p."""
    from tslp_gqcnn.dataset import load_split
    from tslp_gqcnn.metrics import format_metrics
    from tslp_gqcnn.train import evaluate

    metrics = evaluate(model, load_split(dataset_dir, split))
    if as_json:
        click.echo(json.dumps({"model": model, "data": dataset_dir, "split": split, **metrics.to_dict()}, indent=2))
        return
    click.echo(f"model: {model}\ndata: {dataset_dir} (split: {split})")
    click.echo(format_metrics(metrics))
