"""The default blueprint: how the viewer lays a tslp recording out when the file is opened.

An "overview" tab with the mean learning curve of every policy (the paper's Fig. 4), the
summary and the event log; then one tab per arm set (the first :data:`MAX_ARM_SET_TABS`) with
the 3-D scene, the depth image with the whiskers coloured by prior q, by truth p and, per policy,
by the posterior mean as it evolves on the ``step`` timeline (the paper's Fig. 5), and that
set's learning curves. Arm sets beyond the tabs are in the entity tree under ``arm_sets/<i>``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import rerun.blueprint as rrb

from tslp_rerun import paths

MAX_ARM_SET_TABS = 10  # more tabs make the viewer slow to lay out; the data is there regardless


@dataclass(frozen=True)
class ArmSetLayout:
    """What was recorded for one arm set, so that its tab shows only views with data."""

    index: int
    world: bool  # an object, a camera or world whiskers
    image_arms: bool  # whiskers over the depth image (else posteriors are drawn in the world)
    world_arms: bool


def overview(policies: Sequence[str]) -> rrb.Container:
    curves = rrb.TimeSeriesView(
        origin=paths.POLICIES, name="learning curves (mean over arm sets and runs)",
        contents=[paths.mean_curve(p) for p in policies],
    )
    side = rrb.Vertical(
        rrb.TextDocumentView(origin=paths.SUMMARY, name="summary"),
        rrb.TextLogView(origin=paths.LOG, name="events"),
    )
    return rrb.Horizontal(curves, side, column_shares=[2, 1], name="overview")


def arm_set_tab(layout: ArmSetLayout, policies: Sequence[str]) -> rrb.Container:
    i = layout.index
    curves = rrb.TimeSeriesView(
        origin=paths.arm_set(i), name=f"set {i}: learning curves",
        contents=[paths.policy_curve(i, p) for p in policies],
    )
    arms = rrb.Tabs(
        rrb.BarChartView(origin=paths.prior_bars(i), name="prior q"),
        rrb.BarChartView(origin=paths.truth_bars(i), name="truth p"),
        *(rrb.BarChartView(origin=paths.policy_posterior(i, p), name=f"posterior {p}") for p in policies),
    )
    parts: list[rrb.Container | rrb.View] = []
    if layout.world:
        parts.append(
            rrb.Spatial3DView(
                origin=paths.world(i), name=f"set {i}: scene",
                # the truth whiskers lie on the prior ones: add them in the viewer to compare
                contents=["$origin/**", f"- {paths.arms_3d(i, 'truth')}", f"- {paths.world(i)}/arms/posterior/**"],
            )
        )
    if layout.image_arms:
        image = [paths.depth(i)]
        arms = rrb.Tabs(
            rrb.Spatial2DView(origin=paths.camera(i), name="prior q", contents=[*image, paths.arms_2d(i, "prior")]),
            rrb.Spatial2DView(origin=paths.camera(i), name="truth p", contents=[*image, paths.arms_2d(i, "truth")]),
            *(
                rrb.Spatial2DView(
                    origin=paths.camera(i), name=f"posterior {p}", contents=[*image, paths.posterior_arms_2d(i, p)]
                )
                for p in policies
            ),
        )
    elif layout.world_arms:
        arms = rrb.Tabs(
            *(
                rrb.Spatial3DView(
                    origin=paths.world(i), name=f"posterior {p}",
                    contents=[paths.object_mesh(i), paths.table(i), paths.posterior_arms_3d(i, p)],
                )
                for p in policies
            ),
            arms,
        )
    parts.extend([arms, curves])
    return rrb.Horizontal(*parts, name=f"arm set {i}")


def build(policies: Sequence[str], arm_sets: Sequence[ArmSetLayout] = ()) -> rrb.Blueprint:
    """The whole blueprint; without arm sets (at the start of an experiment) only the overview."""
    tabs = [overview(policies), *(arm_set_tab(layout, policies) for layout in arm_sets[:MAX_ARM_SET_TABS])]
    return rrb.Blueprint(
        rrb.Tabs(*tabs, name="tslp"),
        rrb.TimePanel(timeline=paths.STEP_TIMELINE),
        collapse_panels=False,
    )
