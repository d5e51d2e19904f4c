"""Write ``demo.npz``: 10 synthetic arm sets of K = 100 whose prior is a noisy view of the truth.

The truth p mixes many poor grasps with a few good ones (as robust-quality oracles give), and the
prior q is p seen through logit-space noise, which gives a prior mismatch M of about 0.35, inside
the range of the paper's objects (0.16 to 0.64). Run ``python examples/arms/make_demo_arms.py`` to regenerate.
"""

from pathlib import Path

import numpy as np
from scipy.special import expit, logit

from tslp_core.armfile import save_arm_file
from tslp_core.metrics import prior_mismatch


def make(seed: int = 2026, n_sets: int = 10, k: int = 100, noise: float = 4.0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    good = rng.random((n_sets, k)) < 0.2
    p = np.where(good, rng.beta(8, 2, (n_sets, k)), rng.beta(1, 6, (n_sets, k)))
    q = expit(logit(np.clip(p, 1e-3, 1 - 1e-3)) + rng.normal(0.0, noise, (n_sets, k)))
    return q, p


if __name__ == "__main__":
    q, p = make()
    out = Path(__file__).with_name("demo.npz")
    save_arm_file(out, q, p)
    print(f"wrote {out}: M = {prior_mismatch(q, p).mean():.3f}")
