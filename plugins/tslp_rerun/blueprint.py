"""The default blueprint: how the viewer lays a tslp recording out when the file is opened.

An "overview" tab with the mean learning curve of every policy (the paper's Fig. 4), the
summary and the event log; then one tab per arm set ("set 0", ... the first
:data:`MAX_ARM_SET_TABS`) with the depth image framed on the object and its whiskers coloured
by prior q, by truth p and, per policy, by the posterior mean as it evolves on the ``step``
timeline (the paper's Fig. 5), a colour legend, the 3-D scene seen from near the object, bar
charts of q, p and the posteriors, and that set's learning curves. Arm sets beyond the tabs are
in the entity tree under ``arm_sets/<i>``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import rerun.blueprint as rrb

from tslp_core.errors import InputError

from tslp_rerun import paths
from tslp_rerun.framing import Eye, ImageFrame

MAX_ARM_SET_TABS = 10  # more tabs make the viewer slow to lay out; the data is there regardless
CURVE_AXIS = rrb.ScalarAxis(range=(0.0, 1.0))  # mean true p: a fixed 0-1 axis compares tabs
CURVE_LEGEND = rrb.PlotLegend(corner="RightBottom")  # curves rise from the left: the corner stays clear


@dataclass(frozen=True)
class ArmSetLayout:
    """What was recorded for one arm set, so that its tab shows only views with data, framed on
    the object (``frame`` for the 2-D views, ``eye`` for the 3-D one, where known)."""

    index: int
    world: bool  # an object, a camera or world whiskers
    image_arms: bool  # whiskers over the depth image (else posteriors are drawn in the world)
    world_arms: bool
    frame: ImageFrame | None = None
    eye: Eye | None = None


def layout_values(layout: ArmSetLayout) -> dict[str, Any]:
    """The layout as recording values (``layout_*`` on ``arm_sets/<i>``), from which
    :func:`layout_from_values` rebuilds it: a script can then re-create the blueprint, for example
    with another tab active (``scripts/screenshot_recording.py``)."""
    values: dict[str, Any] = {
        "layout_flags": np.array([layout.world, layout.image_arms, layout.world_arms], dtype=bool),
    }
    if layout.frame is not None:
        f = layout.frame
        values["layout_frame"] = np.array([*f.u_range, *f.v_range, *f.depth_range, f.radius], dtype=float)
    if layout.eye is not None:
        values["layout_eye"] = np.array([*layout.eye.position, *layout.eye.look_target], dtype=float)
    return values


def layout_from_values(index: int, flags: Sequence[bool], frame: Sequence[float] | None,
                       eye: Sequence[float] | None) -> ArmSetLayout:
    """The layout :func:`layout_values` recorded for arm set ``index``."""
    return ArmSetLayout(
        index, *(bool(x) for x in flags),
        frame=None if frame is None else ImageFrame((frame[0], frame[1]), (frame[2], frame[3]), (frame[4], frame[5]), frame[6]),
        eye=None if eye is None else Eye(tuple(eye[:3]), tuple(eye[3:6])),
    )


def overview(policies: Sequence[str]) -> rrb.Container:
    curves = rrb.TimeSeriesView(
        origin=paths.POLICIES, name="learning curves (mean over arm sets and runs)",
        contents=[paths.mean_curve(p) for p in policies], axis_y=CURVE_AXIS, plot_legend=CURVE_LEGEND,
    )
    side = rrb.Vertical(
        rrb.TextDocumentView(origin=paths.SUMMARY, name="summary"),
        rrb.TextLogView(origin=paths.LOG, name="events"),
    )
    return rrb.Horizontal(curves, side, column_shares=[2, 1], name="overview")


def _image_view(layout: ArmSetLayout, name: str, arms: Sequence[str]) -> rrb.View:
    """The depth image with some whiskers, framed on the object."""
    i = layout.index
    bounds = None
    if layout.frame is not None:
        bounds = rrb.VisualBounds2D(x_range=layout.frame.u_range, y_range=layout.frame.v_range)
    return rrb.Spatial2DView(origin=paths.camera(i), name=name, contents=[paths.depth(i), *arms], visual_bounds=bounds)


def _scene_view(layout: ArmSetLayout, name: str, contents: Sequence[str]) -> rrb.View:
    eye = None
    if layout.eye is not None:
        eye = rrb.EyeControls3D(position=layout.eye.position, look_target=layout.eye.look_target, eye_up=(0.0, 0.0, 1.0))
    return rrb.Spatial3DView(origin=paths.world(layout.index), name=name, contents=list(contents), eye_controls=eye)


def arm_set_tab(layout: ArmSetLayout, policies: Sequence[str]) -> rrb.Container:
    i = layout.index
    curves = rrb.TimeSeriesView(
        origin=paths.arm_set(i), name="learning curves",
        contents=[paths.policy_curve(i, p) for p in policies], axis_y=CURVE_AXIS, plot_legend=CURVE_LEGEND,
    )
    bars = rrb.Tabs(
        rrb.BarChartView(origin=paths.prior_bars(i), name="q"),
        rrb.BarChartView(origin=paths.truth_bars(i), name="p"),
        *(rrb.BarChartView(origin=paths.policy_posterior(i, p), name=p) for p in policies),
    )
    columns: list[rrb.Container | rrb.View] = []
    if layout.image_arms:
        marks = paths.best_arms_2d(i)
        images = rrb.Tabs(
            _image_view(layout, "q", [paths.arms_2d(i, "prior"), marks]),
            _image_view(layout, "p", [paths.arms_2d(i, "truth"), marks]),
            *(_image_view(layout, p, [paths.posterior_arms_2d(i, p), paths.posterior_best_2d(i, p)]) for p in policies),
        )
        columns.append(rrb.Vertical(images, rrb.TextDocumentView(origin=paths.legend(i), name="legend"),
                                    row_shares=[4, 1]))
    elif layout.world_arms:
        columns.append(rrb.Tabs(*(
            _scene_view(layout, p, [paths.object_mesh(i), paths.table(i), paths.posterior_arms_3d(i, p)])
            for p in policies
        )))
    if layout.world:
        # the truth whiskers lie on the prior ones (add them in the viewer to compare); the
        # depth image's back-projected cloud would hide the object under a sheet of points
        scene = _scene_view(layout, "scene", [
            "$origin/**", f"- {paths.arms_3d(i, 'truth')}", f"- {paths.world(i)}/arms/posterior/**",
            f"- {paths.depth(i)}", f"- {paths.depth(i)}/**",
        ])
        columns.append(rrb.Vertical(scene, bars, row_shares=[3, 2]))
    else:
        columns.append(bars)
    columns.append(curves)
    return rrb.Horizontal(*columns, name=f"set {i}")


def build(policies: Sequence[str], arm_sets: Sequence[ArmSetLayout] = (), active_tab: str | None = None) -> rrb.Blueprint:
    """The whole blueprint; without arm sets only the overview. ``active_tab`` ("overview",
    "set 0", ...) is the tab shown first (the overview by default)."""
    tabs = [overview(policies), *(arm_set_tab(layout, policies) for layout in arm_sets[:MAX_ARM_SET_TABS])]
    names = [tab.name for tab in tabs]
    if active_tab is not None and active_tab not in names:
        raise InputError(f"the recording has no tab {active_tab!r}; its tabs: {', '.join(names)}")
    return rrb.Blueprint(
        rrb.Tabs(*tabs, name="tslp", active_tab=None if active_tab is None else names.index(active_tab)),  # rerun matches views by name, containers by position
        rrb.TimePanel(),  # the viewer picks the step timeline itself: naming it warns "not found" while loading
        collapse_panels=False,
    )
