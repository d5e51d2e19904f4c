"""The one colormap of a recording: grasp quality in [0, 1] from red (0) through yellow to green (1).

The same map colours the prior q, the truth p and the posterior means, so a whisker's colour
can be compared across views: a posterior that has learned the truth looks like the truth.
"""

from __future__ import annotations

import numpy as np

from tslp_core.types import FloatArray

# ColorBrewer RdYlGn end points and middle (Cynthia Brewer, colorbrewer2.org).
_STOPS = np.array([0.0, 0.5, 1.0])
_RGB = np.array([[215, 48, 39], [255, 255, 191], [26, 152, 80]], dtype=float)

# Series colours of the learning curves, one per policy in the order the user named them.
_PALETTE = np.array(
    [
        [31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40], [148, 103, 189],
        [140, 86, 75], [227, 119, 194], [127, 127, 127], [188, 189, 34], [23, 190, 207],
    ],
    dtype=np.uint8,
)  # matplotlib's "tab10"


def quality_colors(values: FloatArray) -> np.ndarray:
    """Values of any shape in [0, 1] (clipped; NaN shows grey) -> uint8 RGB, shape (..., 3)."""
    values = np.asarray(values, dtype=float)
    clipped = np.clip(np.nan_to_num(values, nan=0.5), 0.0, 1.0)
    rgb = np.stack([np.interp(clipped, _STOPS, _RGB[:, c]) for c in range(3)], axis=-1)
    rgb[np.isnan(values)] = 128.0
    return np.rint(rgb).astype(np.uint8)


def series_color(position: int) -> np.ndarray:
    """The curve colour of the policy at ``position`` in the experiment's list."""
    return _PALETTE[position % len(_PALETTE)]
