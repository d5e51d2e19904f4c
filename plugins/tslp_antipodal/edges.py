"""Per-observation work of the antipodal sampler: smoothing, gradients, edge pixels, normals.

It depends only on the image and the edge parameters, so it is done once per observation and
shared by every set of arms sampled from it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter

from tslp_core.errors import InputError
from tslp_core.types import FloatArray, IntArray, Observation

from tslp_antipodal.params import AntipodalParams

# Neighbour offsets (du, dv) across an edge for gradient directions quantised to 0, 45, 90, 135 deg.
_ACROSS = np.array([[1, 0], [1, 1], [0, 1], [-1, 1]])


@dataclass(frozen=True)
class EdgeMap:
    """The edges of one observation.

    ``depth`` is the raw depth in float64; ``pixels`` (E, 2) the (u, v) positions of the edge
    pixels in row-major order (sub-pixel where the edges are thinned); ``normals`` (E, 2) the
    unit 2-D surface normals at them, pointing towards increasing depth, i.e. out of the nearer
    surface; ``depth_min`` / ``depth_max`` bound the depth image. Build it with
    :meth:`AntipodalSampler.prepare` of the sampler that will use it (it depends on its params).
    """

    observation: Observation
    depth: FloatArray
    pixels: FloatArray
    normals: FloatArray
    depth_min: float
    depth_max: float

    def __len__(self) -> int:
        return len(self.pixels)


def find_edges(observation: Observation, params: AntipodalParams) -> EdgeMap:
    """Smooth the depth, threshold its gradient magnitude and (optionally) thin the edges."""
    depth = _checked_depth(observation)
    smooth = gaussian_filter(depth, sigma=params.depth_grad_sigma) if params.depth_grad_sigma > 0 else depth
    grad_v, grad_u = np.gradient(smooth)
    magnitude = np.hypot(grad_u, grad_v)
    rows, cols = np.nonzero(magnitude > params.depth_grad_thresh)
    pixels = np.stack([cols, rows], axis=1).astype(np.float64)
    if params.thin_edges:
        peak, shift = _ridge(magnitude, grad_u, grad_v, rows, cols)
        rows, cols, pixels = rows[peak], cols[peak], pixels[peak] + shift[peak]
    normals = np.stack([grad_u[rows, cols], grad_v[rows, cols]], axis=1) / magnitude[rows, cols, None]
    return EdgeMap(
        observation=observation,
        depth=depth,
        pixels=pixels,
        normals=normals,
        depth_min=float(depth.min()),
        depth_max=float(depth.max()),
    )


def _ridge(
    magnitude: FloatArray, grad_u: FloatArray, grad_v: FloatArray, rows: IntArray, cols: IntArray
) -> tuple[np.ndarray, FloatArray]:
    """Non-maximum suppression at the given pixels, and the sub-pixel shift of each peak.

    A pixel is kept where its gradient magnitude peaks across the edge (>= behind, > ahead, so a
    two-pixel plateau keeps exactly one). The shift, along the across-edge step, is the vertex
    of the parabola through the three magnitudes, which puts a depth step between two pixels
    half-way between them, so contact widths are not biased by a pixel.
    """
    direction = np.mod(np.arctan2(grad_v[rows, cols], grad_u[rows, cols]), np.pi)
    sector = np.round(direction / (np.pi / 4)).astype(np.intp) % 4
    step = _ACROSS[sector]
    padded = np.pad(magnitude, 1)
    here = magnitude[rows, cols]
    ahead = padded[rows + 1 + step[:, 1], cols + 1 + step[:, 0]]
    behind = padded[rows + 1 - step[:, 1], cols + 1 - step[:, 0]]
    peak = (here >= behind) & (here > ahead)
    curvature = behind - 2.0 * here + ahead
    offset = np.where(curvature < 0, 0.5 * (behind - ahead) / np.where(curvature < 0, curvature, -1.0), 0.0)
    return peak, np.clip(offset, -0.5, 0.5)[:, None] * step


def _checked_depth(observation: Observation) -> FloatArray:
    depth = np.asarray(observation.depth, dtype=np.float64)
    intr = observation.intrinsics
    if depth.shape != (intr.height, intr.width):
        raise InputError(
            f"depth image has shape {depth.shape} but the camera is {intr.width}x{intr.height}: "
            f"give a depth image of shape ({intr.height}, {intr.width})"
        )
    bad = ~np.isfinite(depth) | (depth <= 0)
    if bad.any():
        raise InputError(
            f"depth image has {int(bad.sum())} pixels that are not positive finite depths: "
            "the antipodal sampler needs a complete depth image (fill or inpaint holes first)"
        )
    return depth
