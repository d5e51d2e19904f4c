"""Dex-Net 2.0's antipodal depth-image grasp sampler, vectorised over batches of pixel pairs.

Algorithm (Mahler et al., "Dex-Net 2.0", RSS 2017, and gqcnn's
``AntipodalDepthImageGraspSampler``; our own code): smooth the depth image, take edge pixels
where the depth gradient is steep, use the normalised gradient as the 2-D surface normal, then
draw pairs of edge pixels uniformly at random and keep those that are antipodal within the
friction cone, fit the gripper, sit far enough from the image border, leave the jaws a clear
path, and are distinct from the grasps kept before them. Drawing uniformly and rejecting gives
the same distribution as Dex-Net's exhaustive list of valid pairs sampled uniformly.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from tslp_core.errors import InputError
from tslp_core.protocols import Gripper
from tslp_core.types import FloatArray, ImageGrasps, Observation, ParallelJawGrasps

from tslp_antipodal.distinct import GraspMetric, greedy_distinct
from tslp_antipodal.edges import EdgeMap, find_edges, near_side_depth
from tslp_antipodal.params import AntipodalParams
from tslp_antipodal.presets import PRESETS

DEFAULT_FRICTION = 0.5


@dataclass(frozen=True)
class AntipodalPairs:
    """The contact pairs behind a sample of N image grasps.

    ``contacts`` (N, 2, 2): pixel (u, v) of the first and second contact; ``normals`` (N, 2, 2):
    their outward 2-D normals; ``surface_depth`` (N,): the smallest depth on the segment between
    the contacts, from which the grasp depth is offset; ``contact_width`` (N,): the contacts'
    distance in metres at that depth; ``image``: the grasps themselves.
    """

    contacts: FloatArray
    normals: FloatArray
    surface_depth: FloatArray
    contact_width: FloatArray
    image: ImageGrasps

    def __len__(self) -> int:
        return len(self.surface_depth)

    def contact_points(self, observation: Observation) -> FloatArray:
        """(N, 2, 3) world points where the sampler believes each contact is: the contact pixel
        at the observed depth of its nearer side (the surface the jaw closes on)."""
        pixels = self.contacts.reshape(-1, 2)
        depth = near_side_depth(observation.filled_depth, pixels, self.normals.reshape(-1, 2))
        return observation.deproject(pixels, depth).reshape(-1, 2, 3)


@dataclass
class _Tally:
    """How many drawn pairs passed each test in turn; it explains a shortfall to the user."""

    drawn: int = 0
    antipodal: int = 0
    inside: int = 0
    fitting: int = 0
    clear: int = 0


class _Kept:
    """The grasps accepted so far, one dict of arrays per batch, in draw order."""

    def __init__(self) -> None:
        self.parts: list[dict[str, FloatArray]] = []
        self.count = 0

    def add(self, part: dict[str, FloatArray]) -> None:
        self.parts.append(part)
        self.count += len(part["depth"])

    def joined(self, keys: tuple[str, ...]) -> dict[str, FloatArray]:
        """The given arrays of all kept grasps, concatenated (empty before the first)."""
        if not self.parts:
            return {"center": np.zeros((0, 2)), "axis": np.zeros((0, 2)), "depth": np.zeros(0)}
        return {key: np.concatenate([part[key] for part in self.parts]) for key in keys}


class AntipodalSampler:
    """Samples distinct antipodal parallel-jaw grasps from one depth image.

    ``AntipodalSampler(gripper, params, **overrides)``: the gripper gives ``max_opening`` and,
    where it has them, ``min_opening``, ``finger_radius`` and ``friction``; ``overrides`` replace
    single fields of ``params`` (see :class:`AntipodalParams`).

    The per-image work (smoothing, gradient, edges, normals) is done by :meth:`prepare`; pass its
    result to :meth:`sample` in place of the observation to reuse it across arm sets. Calling
    :meth:`sample` with the same observation object as the previous call reuses it as well.
    """

    def __init__(self, gripper: Gripper, params: AntipodalParams | None = None, **overrides: Any) -> None:
        params = params if params is not None else AntipodalParams()
        unknown = sorted(set(overrides) - {f.name for f in fields(AntipodalParams)})
        if unknown:
            names = ", ".join(f.name for f in fields(AntipodalParams))
            raise InputError(f"antipodal sampler has no parameter {', '.join(unknown)}; parameters: {names}")
        self.params = replace(params, **overrides) if overrides else params
        self.gripper = gripper
        self.max_opening, self.min_opening, self.finger_radius, self.friction = _gripper_geometry(gripper)
        if self.params.friction_coef is not None:
            self.friction = self.params.friction_coef
        self._last: EdgeMap | None = None

    def prepare(self, observation: Observation) -> EdgeMap:
        """Edge pixels and normals of ``observation``, to be passed to :meth:`sample` many times."""
        if self._last is None or self._last.observation is not observation:
            self._last = find_edges(observation, self.params)
        return self._last

    def sample(
        self, observation: Observation | EdgeMap, n: int, *, seed: int | np.random.SeedSequence
    ) -> ParallelJawGrasps:
        """``n`` distinct grasps, the same for the same seed; raises InputError when fewer exist."""
        edges = observation if isinstance(observation, EdgeMap) else self.prepare(observation)
        pairs = self.sample_pairs(edges, n, seed=seed)
        return to_world(pairs.image, edges.observation, self.max_opening)

    def sample_pairs(
        self, observation: Observation | EdgeMap, n: int, *, seed: int | np.random.SeedSequence
    ) -> AntipodalPairs:
        """Like :meth:`sample`, but in image space with the contacts that made each grasp."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError(f"number of grasps to sample must be a positive integer, got {n!r}")
        edges = observation if isinstance(observation, EdgeMap) else self.prepare(observation)
        rng = np.random.default_rng(seed)
        tally = _Tally()
        kept = _Kept()
        if len(edges) >= 2:
            while kept.count < n and tally.drawn < self.params.max_rejection_samples:
                size = min(self.params.batch_size, self.params.max_rejection_samples - tally.drawn)
                indices = rng.integers(0, len(edges), size=(size, 2))
                uniform = rng.random(size)
                tally.drawn += size
                candidates = self._screen(edges, indices, uniform, tally)
                if candidates is not None:
                    self._keep_distinct(candidates, kept, n)
        if kept.count < n:
            raise InputError(self._shortfall(n, kept.count, len(edges), tally))
        return self._pairs(kept)

    # -- one batch ---------------------------------------------------------------------------

    def _screen(
        self, edges: EdgeMap, indices: np.ndarray, uniform: FloatArray, tally: _Tally
    ) -> dict[str, FloatArray] | None:
        """The pairs of one batch that pass every test but distinctness, in draw order."""
        p = self.params
        intr = edges.observation.intrinsics
        p1, p2 = edges.pixels[indices[:, 0]], edges.pixels[indices[:, 1]]
        n1, n2 = edges.normals[indices[:, 0]], edges.normals[indices[:, 1]]
        delta = p2 - p1
        length = np.hypot(delta[:, 0], delta[:, 1])
        axis = delta / np.where(length > 0, length, 1.0)[:, None]
        cos_cone = math.cos(math.atan(self.friction))
        inward1, outward2 = -np.einsum("ij,ij->i", n1, axis), np.einsum("ij,ij->i", n2, axis)
        ok = (length > 0) & (inward1 > cos_cone) & (outward2 > cos_cone)
        tally.antipodal += int(ok.sum())
        center = 0.5 * (p1 + p2)
        margin = p.min_dist_from_boundary
        ok &= (center[:, 0] >= margin) & (center[:, 0] <= intr.width - 1 - margin)
        ok &= (center[:, 1] >= margin) & (center[:, 1] <= intr.height - 1 - margin)
        tally.inside += int(ok.sum())
        # metres per pixel along the axis, per metre of depth
        scale = np.hypot(axis[:, 0] / intr.fx, axis[:, 1] / intr.fy)
        ok &= length * scale * edges.depth_min <= self.max_opening
        ok &= length * scale * edges.depth_max >= self.min_opening
        keep = np.flatnonzero(ok)
        if keep.size == 0:
            return None
        p1, p2, n1, n2 = p1[keep], p2[keep], n1[keep], n2[keep]
        center, axis, length, scale, uniform = center[keep], axis[keep], length[keep], scale[keep], uniform[keep]

        # depth along the whole jaw line, one pixel apart, centred on the grasp centre
        reach = self.max_opening / 2 + self.finger_radius
        steps = math.ceil(reach * max(intr.fx, intr.fy) / edges.depth_min)
        t = np.arange(-steps, steps + 1, dtype=np.float64)
        line = _lookup(edges.depth, center[:, None, :] + t[None, :, None] * axis[:, None, :])
        reach_t = np.abs(t)[None, :]
        half = length / 2
        between = reach_t <= half[:, None]
        at_contacts = np.minimum(_lookup(edges.depth, p1), _lookup(edges.depth, p2))
        surface = np.minimum(np.where(between, line, np.inf).min(axis=1), at_contacts)
        width = length * scale * surface
        ok = (width >= self.min_opening) & (width <= self.max_opening)
        tally.fitting += int(ok.sum())
        if p.jaw_clearance:
            span = reach / (scale * surface)
            swept = (reach_t >= (half + p.contact_margin_px)[:, None]) & (reach_t <= span[:, None])
            ok &= ~(swept & (line <= (surface + p.min_depth_offset)[:, None])).any(axis=1)
        tally.clear += int(ok.sum())
        keep = np.flatnonzero(ok)
        if keep.size == 0:
            return None
        depth = surface[keep] + p.min_depth_offset + uniform[keep] * (p.max_depth_offset - p.min_depth_offset)
        return {
            "p1": p1[keep],
            "p2": p2[keep],
            "n1": n1[keep],
            "n2": n2[keep],
            "center": center[keep],
            "axis": axis[keep],
            "surface": surface[keep],
            "width": width[keep],
            "depth": depth,
            "scale": scale[keep],
        }

    def _keep_distinct(self, candidates: dict[str, FloatArray], kept: _Kept, n: int) -> None:
        """Add, in draw order, the candidates far enough from all kept grasps, up to ``n``."""
        metric = GraspMetric(self.params.min_grasp_dist, self.params.angle_dist_weight, self.params.depth_dist_weight)
        chunk = max(64, 4 * n)
        for start in range(0, len(candidates["depth"]), chunk):
            part = {key: value[start : start + chunk] for key, value in candidates.items()}
            chosen = greedy_distinct(part, kept.joined(("center", "axis", "depth")), metric)[: n - kept.count]
            if chosen.size:
                kept.add({key: value[chosen] for key, value in part.items()})
            if kept.count >= n:
                return

    # -- results -----------------------------------------------------------------------------

    def _pairs(self, kept: _Kept) -> AntipodalPairs:
        get = kept.joined(tuple(kept.parts[0]))
        axis = get["axis"]
        angle = np.mod(np.arctan2(axis[:, 1], axis[:, 0]) + np.pi / 2, np.pi) - np.pi / 2
        image = ImageGrasps(
            center=get["center"],
            angle=angle,
            depth=get["depth"],
            width=self.max_opening / (get["scale"] * get["depth"]),
        )
        return AntipodalPairs(
            contacts=np.stack([get["p1"], get["p2"]], axis=1),
            normals=np.stack([get["n1"], get["n2"]], axis=1),
            surface_depth=get["surface"],
            contact_width=get["width"],
            image=image,
        )

    def _shortfall(self, n: int, found: int, n_edges: int, tally: _Tally) -> str:
        p = self.params
        counts = (
            f"{n_edges} edge pixels; of {tally.drawn} pixel pairs drawn {tally.antipodal} antipodal within "
            f"mu={self.friction:g}, {tally.inside} of them centred >= {p.min_dist_from_boundary:g} px from the "
            f"border, {tally.fitting} of them {self.min_opening:g}-{self.max_opening:g} m wide, "
            f"{tally.clear} of them with clear jaw paths"
        )
        if n_edges < 2 or tally.antipodal == 0:
            hint = (
                f"to find more, lower depth_grad_thresh (now {p.depth_grad_thresh:g}), raise friction_coef, "
                "or use another object pose"
            )
        elif tally.inside == 0:
            hint = (
                f"to find more, lower min_dist_from_boundary (now {p.min_dist_from_boundary:g}) "
                "or put the object nearer the image centre"
            )
        elif tally.fitting == 0:
            narrow = f"narrower than {self.min_opening:g} m or " if self.min_opening > 0 else ""
            hint = (
                f"the object is {narrow}wider than the gripper opens ({self.max_opening:g} m) everywhere: "
                "use another object pose or another gripper"
            )
        elif tally.clear == 0:
            hint = (
                "a higher surface stands within the jaws' reach beside every contact: use another object pose, "
                f"or set jaw_clearance=false or lower min_depth_offset (now {p.min_depth_offset:g})"
            )
        else:
            hint = (
                f"to find more, lower min_grasp_dist (now {p.min_grasp_dist:g}), angle_dist_weight "
                f"(now {p.angle_dist_weight:g}) or depth_dist_weight (now {p.depth_dist_weight:g}), "
                f"raise max_rejection_samples (now {p.max_rejection_samples}), lower depth_grad_thresh "
                f"(now {p.depth_grad_thresh:g}), ask for fewer arms, or use another object pose"
            )
        return f"antipodal sampler found {found} distinct grasps of the {n} asked for ({counts}); {hint}"


def make_sampler(gripper: Gripper, preset: str | None = None, **params: Any) -> AntipodalSampler:
    """The registered factory of sampler "antipodal": the gripper, optionally a ``preset``
    (``dexnet-2.0`` or ``dexnet-4.0``: gqcnn's settings, :mod:`tslp_antipodal.presets`), then any
    AntipodalParams field by keyword, which wins over the preset (the signature lists them, so
    the registry can offer and check them). :class:`~tslp_antipodal.params.AntipodalParams`
    gives each value's source and reasons.

    :param preset: "dexnet-2.0" or "dexnet-4.0": gqcnn's settings for every value not given
    :param depth_grad_sigma: sigma in pixels of the smoothing before the depth gradient
    :param depth_grad_thresh: depth gradient in m/px above which a pixel is an edge
    :param table_clearance: a contact's surface must stand this many metres above the table
    :param thin_edges: keep one-pixel edges (non-maximum suppression across the edge)
    :param friction_coef: friction coefficient of the antipodal test (None: the gripper's)
    :param min_dist_from_boundary: pixels between a grasp centre and the image border
    :param min_grasp_dist: two grasps closer than this (pixels, with the weights below) are one
    :param angle_dist_weight: pixels per radian of axis angle in the grasp distance
    :param depth_dist_weight: pixels per metre of grasp depth in the grasp distance
    :param jaw_clearance: reject a jaw that would meet a higher surface before its contact
    :param contact_margin_px: pixels next to a contact left out of the jaw clearance test
    :param min_depth_offset: least grasp depth below the highest point between the contacts (m)
    :param max_depth_offset: largest grasp depth below that point (m)
    :param max_rejection_samples: pixel pairs drawn in all before giving up
    :param batch_size: pairs drawn and tested at once (same seed and batch size: same grasps)
    """
    if preset is None:
        return AntipodalSampler(gripper, **params)
    if preset not in PRESETS:
        raise InputError(f"antipodal sampler has no preset {preset!r}; presets: {', '.join(PRESETS)}")
    return AntipodalSampler(gripper, **{**PRESETS[preset], **params})


make_sampler.__signature__ = inspect.Signature(  # type: ignore[attr-defined]
    [
        inspect.Parameter("gripper", inspect.Parameter.POSITIONAL_OR_KEYWORD),
        inspect.Parameter("preset", inspect.Parameter.KEYWORD_ONLY, default=None),
    ]
    + [inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY, default=f.default) for f in fields(AntipodalParams)]
)


def to_world(image: ImageGrasps, observation: Observation, opening: float) -> ParallelJawGrasps:
    """Image grasps -> world grasps: centre deprojected at the grasp depth, axis from the image
    angle through the camera rotation, approach along the optical axis, jaws fully open."""
    intr = observation.intrinsics
    rotation = np.asarray(observation.camera_pose, dtype=np.float64)[:3, :3]
    center = observation.deproject(image.center, image.depth)
    direction = np.stack(
        [np.cos(image.angle) / intr.fx, np.sin(image.angle) / intr.fy, np.zeros(len(image))], axis=1
    )
    axis = (direction / np.linalg.norm(direction, axis=1, keepdims=True)) @ rotation.T
    approach = np.tile(rotation[:, 2], (len(image), 1))
    return ParallelJawGrasps(
        center=center, axis=axis, approach=approach, opening=np.full(len(image), float(opening)), image=image
    )


def _lookup(depth: FloatArray, points: FloatArray) -> FloatArray:
    """Depth at the nearest pixel to each (u, v) point, clamped to the image."""
    height, width = depth.shape
    cols = np.clip(np.rint(points[..., 0]).astype(np.intp), 0, width - 1)
    rows = np.clip(np.rint(points[..., 1]).astype(np.intp), 0, height - 1)
    return depth[rows, cols]


def _gripper_geometry(gripper: Gripper) -> tuple[float, float, float, float]:
    """(max_opening, min_opening, finger_radius, friction) of a parallel-jaw gripper, checked."""
    name = getattr(gripper, "name", type(gripper).__name__)
    kind = getattr(gripper, "kind", "parallel-jaw")
    if kind != "parallel-jaw":
        raise InputError(
            f"the antipodal sampler needs a parallel-jaw gripper, but {name!r} is {kind!r}: "
            "choose a parallel-jaw gripper or another sampler"
        )
    try:
        max_opening = float(gripper.max_opening)
        min_opening = float(getattr(gripper, "min_opening", 0.0))
        finger_radius = float(getattr(gripper, "finger_radius", 0.0))
        friction = float(getattr(gripper, "friction", DEFAULT_FRICTION))
    except (TypeError, ValueError, AttributeError) as exc:
        raise InputError(f"gripper {name!r} has no usable opening, finger radius or friction ({exc})") from None
    if not (0 <= min_opening < max_opening) or finger_radius < 0 or friction <= 0:
        raise InputError(
            f"gripper {name!r} has min_opening={min_opening}, max_opening={max_opening}, "
            f"finger_radius={finger_radius}, friction={friction}: "
            "need 0 <= min_opening < max_opening, finger_radius >= 0 and friction > 0"
        )
    return max_opening, min_opening, finger_radius, friction
