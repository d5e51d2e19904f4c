"""Speed of the GQ-CNN prior, against a per-grasp loop measured in the same run.

(a) Batched: ``GQCNNPrior.score`` on ``--grasps`` grasps (default 1000) on one observation, i.e.
    the crops of all grasps in one sampling call and one forward pass in chunks. Goal: <= 0.2 s
    for 1000 grasps. Its two parts (crops, forward pass) are timed on their own as well.
(b) Per-grasp loop: the image prepared once (low-pass, padding), then for each grasp its crop
    alone and the network on it alone (the same functions, called once per grasp), as a scorer
    without batching would do. The loop runs ``--loop-grasps`` grasps and its time is scaled to
    ``--grasps``.

The observation is an analytic box on the table (tslp_gqcnn.synthetic) seen by the default
camera. The weights are the shipped ones when they exist, otherwise a randomly initialised
network (same architecture, same cost; the output says which). Medians over ``--repeats``.
Last line: ``prior key=value ...``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import torch

from tslp_gqcnn.crops import CropSpec, crop_prepared, extract_crops, prepare_image
from tslp_gqcnn.network import GQCNN, parameter_count, predict
from tslp_gqcnn.prior import GQCNNPrior, default_weights_path
from tslp_gqcnn.synthetic import box_grasps, box_observation, random_box
from tslp_gqcnn.checkpoint import save_model
from timing import median_seconds



def random_weights(directory: Path) -> Path:
    model = GQCNN()
    model.reset_parameters(torch.Generator().manual_seed(0))
    return save_model(model, directory / "random.pt", CropSpec(), {"note": "random initialisation"})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grasps", type=int, default=1000)
    parser.add_argument("--loop-grasps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    torch.set_num_threads(2)
    rng = np.random.default_rng(args.seed)
    box = random_box(rng)
    observation = box_observation(box)
    grasps, _ = box_grasps(box, observation, args.grasps, rng)

    with tempfile.TemporaryDirectory() as tmp:
        shipped = default_weights_path().is_file()
        path = default_weights_path() if shipped else random_weights(Path(tmp))
        prior = GQCNNPrior(path)
    weights = "shipped" if shipped else "random-init"

    batched = median_seconds(lambda: prior.score(observation, grasps), args.repeats)
    crops = extract_crops(observation, grasps, prior.crop)
    crop_s = median_seconds(lambda: extract_crops(observation, grasps, prior.crop), args.repeats)
    forward_s = median_seconds(lambda: predict(prior.model, crops.images, crops.depths, chunk=prior.chunk), args.repeats)

    n_loop = min(args.loop_grasps, args.grasps)
    singles = [
        type(grasps)(center=grasps.center[i : i + 1], angle=grasps.angle[i : i + 1],
                     depth=grasps.depth[i : i + 1], width=grasps.width[i : i + 1])
        for i in range(n_loop)
    ]

    def loop() -> np.ndarray:
        q = np.empty(n_loop)
        prepared = prepare_image(observation, prior.crop)
        for i, single in enumerate(singles):
            one = crop_prepared(prepared, single)
            q[i] = predict(prior.model, one.images, one.depths)[0]
        return q

    loop_s = median_seconds(loop, max(1, args.repeats // 2)) * args.grasps / n_loop
    # Both paths compute the same numbers: the loop is the same computation, unbatched.
    max_diff = float(np.abs(prior.score(observation, grasps)[:n_loop] - loop()).max())

    print(f"GQ-CNN prior, {args.grasps} grasps on one {observation.depth.shape[1]}x{observation.depth.shape[0]} "
          f"observation, crop {prior.crop.window} px -> {prior.crop.size}x{prior.crop.size}, "
          f"{parameter_count(prior.model)} parameters, weights: {weights}"
          + ("" if shipped else f" (no shipped weights at {default_weights_path()})"))
    print(f"batched score:       {batched * 1e3:8.1f} ms  (crops {crop_s * 1e3:.1f} ms + forward {forward_s * 1e3:.1f} ms, "
          f"chunk {prior.chunk})   goal <= 200 ms")
    print(f"per-grasp loop:      {loop_s * 1e3:8.1f} ms  ({n_loop} grasps timed, scaled to {args.grasps})")
    print(f"speed-up:            {loop_s / batched:8.1f} x   (max |q_batched - q_loop| = {max_diff:.1e})")
    print(
        f"prior grasps={args.grasps} batched_s={batched:.4f} crops_s={crop_s:.4f} forward_s={forward_s:.4f} "
        f"loop_s={loop_s:.4f} speedup={loop_s / batched:.1f} goal_s=0.2 pass={batched <= 0.2} weights={weights}"
    )


if __name__ == "__main__":
    main()
