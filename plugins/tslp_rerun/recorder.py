"""One experiment's recording: what each event puts into the .rrd file.

The stream writes to the file from the first event on (rerun flushes every 200 ms or 1 MiB),
so an experiment that dies half-way still leaves a file that :func:`tslp_rerun.reader.read_recording`
reads; the footer (chunk manifest) is written when the experiment finishes. The blueprint is
sent once, with the first policy result, when every arm set is known (each gets its tab). It
does not name the ``step`` timeline: the viewer picks it by itself, while a blueprint that names
it makes the web viewer warn "Timeline "step" not found" as it loads. See :mod:`tslp_rerun.paths`
for the entity layout.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

import tslp_core
from tslp_core.bandit import RolloutResult
from tslp_core.errors import InputError
from tslp_core.metrics import interval_text, number_text, prior_mismatch, score_stats
from tslp_core.types import ArmSet, ExperimentInfo, Observation, PlacedObject
from tslp_rerun import blueprint, paths, whiskers
from tslp_rerun.colors import quality_colors, series_color
from tslp_rerun.framing import ImageFrame, image_frame, world_eye

APPLICATION_ID = "tslp"
WORLD_RADIUS = 0.0008  # metres: whisker line radius in the 3-D view
IMAGE_RADIUS = 1.0  # pixels: whisker line radius over a depth image without a frame
MARK_WIDTH = 2.5  # the best-arm marks are this many whiskers wide
BEST_P_COLOR = (255, 255, 255)
BEST_Q_COLOR = (20, 20, 20)
BEST_POSTERIOR_COLOR = (230, 60, 230)
OBJECT_COLOR = (170, 170, 190)
TABLE_COLOR = (205, 185, 150)
TABLE_MARGIN = 2.0  # table side in object extents

LEGEND = """\
**Whisker colours** run red (0), yellow (0.5), green (1):

- tab **q**: the prior q of each arm (the grasp network's estimate);
- tab **p**: the truth p (the oracle's success probability, hidden from the policies);
- a policy's tab: its posterior mean at the step in the time bar.

Marks: **white** the best arm by p, **black** the arm of highest q (greedy's choice),
**magenta** the arm the policy ends up believing best. Hover a whisker for its arm, q and p (on a
policy's tab also its posterior mean and mean pull count at that step)."""


@dataclass
class _ArmSetState:
    """What later events of one arm set need: where its posterior whiskers go."""

    layout: blueprint.ArmSetLayout
    posterior_strips: np.ndarray | None  # (K, P, 2 or 3), drawn in image or world space
    posterior_radius: float
    labels: list[str]  # "k: q=.. p=.." of every arm


class ExperimentRecorder:
    """Writes one experiment, event by event, to one .rrd file."""

    def __init__(self, experiment: ExperimentInfo, path: Path) -> None:
        self.experiment = experiment
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=experiment.run_id)
        if not self.rec.is_enabled():
            raise InputError(
                f"cannot record to {str(path)!r}: rerun is switched off by the environment variable "
                f"RERUN={os.environ.get('RERUN', '')!r}; unset it, or run without a recording"
            )
        self.rec.save(path)
        self.blueprint_sent = False
        self.sets: dict[int, _ArmSetState] = {}
        self.curves: dict[str, list[np.ndarray]] = {name: [] for name in experiment.policies}
        self.eval_steps: np.ndarray | None = None
        send_properties(self.rec, experiment)
        self._event(0, f"experiment {experiment.experiment_id} started: tslp {experiment.command}, seed "
                       f"{experiment.seed}, policies {', '.join(experiment.policies)}")

    # -- events ----------------------------------------------------------------------------------

    def arms_sampled(self, arm_set: ArmSet) -> None:
        i = arm_set.index
        prior = np.asarray(arm_set.prior, dtype=float)
        truth = np.asarray(arm_set.truth, dtype=float)
        mismatch = float(prior_mismatch(prior, truth)[0])
        grasps = arm_set.grasps
        self._static(paths.arm_set(i), rr.AnyValues(
            index=i, n_arms=len(prior), mismatch=mismatch, grasp_kind=grasps.kind if grasps is not None else "",
        ))
        self._static(paths.prior_bars(i), rr.BarChart(prior.astype(np.float32), color=(70, 130, 180)))
        self._static(paths.truth_bars(i), rr.BarChart(truth.astype(np.float32), color=(60, 160, 90)))

        world = arm_set.placed is not None or arm_set.observation is not None or grasps is not None
        if world:
            self._static(paths.world(i), rr.ViewCoordinates.RIGHT_HAND_Z_UP)
        labels = whiskers.labels(prior, truth)
        world_strips = whiskers.world_strips(grasps) if grasps is not None else None
        image_strips = whiskers.image_strips(grasps) if grasps is not None and arm_set.observation is not None else None
        frame = None if arm_set.observation is None else image_frame(arm_set.observation, image_strips)
        if arm_set.placed is not None:
            self._log_object(i, arm_set.placed)
        if arm_set.observation is not None:
            self._log_camera(i, arm_set.observation, frame)
        if world_strips is not None:
            for name, values in (("prior", prior), ("truth", truth)):
                self._static(paths.arms_3d(i, name), rr.LineStrips3D(
                    world_strips, colors=quality_colors(values), labels=labels, radii=WORLD_RADIUS, show_labels=False,
                ))
        radius = IMAGE_RADIUS if frame is None else frame.radius
        if image_strips is not None:
            for name, values in (("prior", prior), ("truth", truth)):
                self._static(paths.arms_2d(i, name), rr.LineStrips2D(
                    image_strips, colors=quality_colors(values), labels=labels, radii=radius, show_labels=False,
                ))
            best_p, best_q = int(truth.argmax()), int(prior.argmax())
            self._static(paths.best_arms_2d(i), rr.LineStrips2D(
                image_strips[[best_p, best_q]], colors=[BEST_P_COLOR, BEST_Q_COLOR], radii=MARK_WIDTH * radius,
                labels=[f"best p: {labels[best_p]}", f"highest q: {labels[best_q]}"], show_labels=False,
            ))
            self._static(paths.legend(i), rr.TextDocument(LEGEND, media_type=rr.MediaType.MARKDOWN))
        layout = blueprint.ArmSetLayout(
            index=i, world=world, image_arms=image_strips is not None, world_arms=world_strips is not None,
            frame=frame, eye=None if arm_set.placed is None else world_eye(arm_set.placed),
        )
        strips, radius = (image_strips, radius) if image_strips is not None else (world_strips, WORLD_RADIUS)
        self.sets[i] = _ArmSetState(layout, strips, radius, labels)
        self._static(paths.arm_set(i), rr.AnyValues(**blueprint.layout_values(layout)))
        mismatch_text = "undefined (constant q or p)" if not np.isfinite(mismatch) else f"{mismatch:.3f}"
        self._event(0, f"arm set {i}: {len(prior)} arms, max q {prior.max():.2f}, max p {truth.max():.2f}, "
                       f"prior mismatch M {mismatch_text}"
                       + ("" if arm_set.placed is None else f", object {arm_set.placed.name} pose {arm_set.placed.pose_index}"))

    def policy_evaluated(self, arm_set: ArmSet, policy: str, result: RolloutResult) -> None:
        self._send_blueprint()
        i = arm_set.index
        steps = np.asarray(result.eval_steps, dtype=np.int64)
        self.eval_steps = steps
        curve = np.asarray(result.curves, dtype=float).mean(axis=0)
        self.curves[policy].append(curve)
        self._curve(paths.policy_curve(i, policy), policy, steps, curve)
        stats = score_stats(result.scores)
        self._static(paths.policy(i, policy), rr.AnyValues(**{f"score_{k}": v for k, v in stats.as_dict().items()}))
        if result.history is not None:
            means = np.asarray(result.history, dtype=np.float32).mean(axis=1)
            self._posterior(i, policy, steps, means, mean_pulls(result.pulls, steps, means.shape[1]))
        self._event(int(steps[-1]), f"{policy} on arm set {i}: score {stats.mean:.2f} +- {stats.std:.2f} "
                                    f"over {stats.n} runs")

    def finish(self, summary: dict[str, Any]) -> None:
        """Log the mean curves and the summary, send the full blueprint and close the file."""
        last_step = 0
        if self.eval_steps is not None:
            last_step = int(self.eval_steps[-1])
            for name, curves in self.curves.items():
                if curves:
                    self._curve(paths.mean_curve(name), name, self.eval_steps, np.mean(curves, axis=0))
        self._static(paths.SUMMARY, rr.TextDocument(summary_markdown(summary), media_type=rr.MediaType.MARKDOWN))
        self.rec.send_property(paths.PROPERTY_SUMMARY, rr.AnyValues(**summary_values(summary)))
        self._send_blueprint()
        self._event(last_step, f"experiment {self.experiment.experiment_id} finished")
        self.close()

    def _send_blueprint(self) -> None:
        """The one blueprint of the recording, once every arm set is known (see the module doc)."""
        if self.blueprint_sent:
            return
        layouts = [self.sets[i].layout for i in sorted(self.sets)]
        self.rec.send_blueprint(blueprint.build(self.experiment.policies, layouts), make_active=True, make_default=True)
        self.blueprint_sent = True

    def close(self) -> None:
        """Flush everything to the file and write its footer."""
        self.rec.flush()
        self.rec.disconnect()

    # -- pieces ----------------------------------------------------------------------------------

    def _log_object(self, i: int, placed: PlacedObject) -> None:
        mesh = placed.mesh
        self._static(paths.object_mesh(i), rr.Mesh3D(
            vertex_positions=np.asarray(mesh.vertices, dtype=np.float32),
            triangle_indices=np.asarray(mesh.faces, dtype=np.uint32),
            vertex_normals=np.asarray(mesh.vertex_normals, dtype=np.float32),
            albedo_factor=OBJECT_COLOR,
        ))
        pose = placed.metadata.get("object_to_world")
        self._static(paths.object_mesh(i), rr.AnyValues(
            name=placed.name,
            pose_index=int(placed.pose_index),
            pose_probability=float(placed.pose_probability),
            mass=float(placed.mass),
            center_of_mass=np.asarray(placed.center_of_mass, dtype=float),
            object_to_world=None if pose is None else np.asarray(pose, dtype=float).ravel(),
        ))
        corners = table_corners(placed)
        self._static(paths.table(i), rr.Mesh3D(
            vertex_positions=corners.astype(np.float32),
            triangle_indices=np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32),
            vertex_normals=np.tile(np.array([0.0, 0.0, 1.0], dtype=np.float32), (4, 1)),
            albedo_factor=TABLE_COLOR,
        ))

    def _log_camera(self, i: int, observation: Observation, frame: ImageFrame | None) -> None:
        pose = np.asarray(observation.camera_pose, dtype=float)
        intr = observation.intrinsics
        self._static(paths.camera(i), rr.Transform3D(translation=pose[:3, 3], mat3x3=pose[:3, :3]))
        self._static(paths.camera(i), rr.Pinhole(
            image_from_camera=intr.matrix, resolution=[intr.width, intr.height], camera_xyz=rr.ViewCoordinates.RDF,
            image_plane_distance=0.1,
        ))
        self._static(paths.depth(i), rr.DepthImage(
            np.asarray(observation.depth, dtype=np.float32), meter=1.0,
            depth_range=None if frame is None else frame.depth_range,  # the object's depths, not the table's
        ))

    def _posterior(self, i: int, policy: str, steps: np.ndarray, means: np.ndarray, pulls: np.ndarray) -> None:
        """The posterior mean of every arm at every evaluation, (E, K): bars always, and whisker
        colours and hover labels (with the mean pull count ``pulls`` (E, K)) where the arms are
        drawn, and a mark on the arm finally believed best."""
        entity = paths.policy_posterior(i, policy)
        for step, row in zip(steps.tolist(), means):  # one bar chart per evaluation, E in all
            self.rec.set_time(paths.STEP_TIMELINE, sequence=step)
            self.rec.log(entity, rr.BarChart(row, color=(150, 110, 190)), strict=True)
        state = self.sets.get(i)
        if state is None or state.posterior_strips is None:
            return
        strips = state.posterior_strips
        n_arms = len(strips)
        entity = paths.posterior_arms_2d(i, policy) if state.layout.image_arms else paths.posterior_arms_3d(i, policy)
        archetype = rr.LineStrips2D if strips.shape[-1] == 2 else rr.LineStrips3D
        self._static(entity, archetype(strips, radii=state.posterior_radius, show_labels=False))
        colors = quality_colors(means).reshape(-1, 3)
        labels = [f"{state.labels[k]} posterior={m:.2f} pulls={c:.1f}"
                  for row, counts in zip(means.tolist(), pulls.tolist()) for k, (m, c) in enumerate(zip(row, counts))]
        self.rec.send_columns(
            entity,
            indexes=[rr.TimeColumn(paths.STEP_TIMELINE, sequence=steps)],
            columns=archetype.columns(colors=colors, labels=labels).partition([n_arms] * len(steps)),
            strict=True,
        )
        if state.layout.image_arms:
            best = int(means[-1].argmax())
            self._static(paths.posterior_best_2d(i, policy), rr.LineStrips2D(
                strips[[best]], colors=[BEST_POSTERIOR_COLOR], radii=MARK_WIDTH * state.posterior_radius,
                labels=[f"finally believed best: {state.labels[best]}"], show_labels=False,
            ))

    def _curve(self, entity: str, policy: str, steps: np.ndarray, values: np.ndarray) -> None:
        log_curve(self.rec, entity, policy, self.experiment.policies.index(policy), steps, values)

    def _event(self, step: int, text: str) -> None:
        """One line of the event log, at wall-clock time and at a learning step (0 before any
        learning, the last step once a policy has learned)."""
        self.rec.set_time(paths.STEP_TIMELINE, sequence=step)
        self.rec.log(paths.LOG, rr.TextLog(text, level=rr.TextLogLevel.INFO), strict=True)

    def _static(self, entity: str, archetype: Any) -> None:
        self.rec.log(entity, archetype, static=True, strict=True)


def table_corners(placed: PlacedObject) -> np.ndarray:
    """(4, 3) corners of the table patch drawn under the object: a square :data:`TABLE_MARGIN`
    object sizes wide, so that the 3-D view's default framing stays on the object."""
    bounds = np.asarray(placed.mesh.bounds, dtype=float)
    center = bounds.mean(axis=0)
    half = TABLE_MARGIN * float((bounds[1] - bounds[0])[:2].max()) / 2
    square = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * half + center[:2]
    return np.column_stack([square, np.full(4, placed.table_z)])


def mean_pulls(pulls: np.ndarray, steps: np.ndarray, n_arms: int) -> np.ndarray:
    """(E, K): how often each arm had been pulled before each evaluation step, mean over runs;
    ``pulls`` (R, T) holds the arm pulled at every learning step of every run."""
    counts = np.zeros((len(pulls), len(pulls[0]) + 1, n_arms))
    rows, t = np.meshgrid(np.arange(len(pulls)), np.arange(1, len(pulls[0]) + 1), indexing="ij")
    counts[rows, t, pulls] = 1.0
    return np.cumsum(counts, axis=1)[:, steps].mean(axis=0)


def summary_markdown(summary: dict[str, Any]) -> str:
    """The summary as the paper's Table I, in Markdown."""
    mismatch = summary.get("prior_mismatch", {}).get("mean")
    lines = [
        f"# tslp experiment {summary.get('experiment_id', '')}",
        "",
        f"{summary.get('n_arm_sets', '?')} arm sets x K = {summary.get('n_arms', '?')} arms, seed {summary.get('seed', '?')}",
        "",
        "prior mismatch M: " + ("undefined (constant q or p)" if mismatch is None else f"{mismatch:.3f}"),
        "",
        "| policy | score | std | 95 % CI | n |",
        "|---|---:|---:|---|---:|",
    ]
    for name, s in summary.get("policies", {}).items():
        lines.append(f"| {name} | {s['mean']:.2f} | {number_text(s['std'])} | {interval_text(s['ci_low'], s['ci_high'])} | {s['n']} |")
    return "\n".join(lines)


def summary_values(summary: dict[str, Any]) -> dict[str, Any]:
    """The summary as recording-property columns: the JSON itself, and the scores as arrays so
    that a dataframe query can read them without parsing."""
    policies = summary.get("policies", {})
    names = list(policies)
    mismatch = summary.get("prior_mismatch", {})
    per_set = [np.nan if m is None else m for m in mismatch.get("per_set", [])]
    return {
        "json": json.dumps(summary, sort_keys=True, default=str),
        "policies": names,
        "score_mean": np.array([policies[n]["mean"] for n in names], dtype=float),
        "score_std": np.array([policies[n]["std"] for n in names], dtype=float),
        "score_n": np.array([policies[n]["n"] for n in names], dtype=np.int64),
        "mismatch_mean": np.nan if mismatch.get("mean") is None else float(mismatch["mean"]),
        "mismatch_per_set": np.array(per_set, dtype=float),
    }


def send_properties(rec: rr.RecordingStream, info: ExperimentInfo) -> None:
    """The recording's name and its ``experiment`` and ``plugins`` properties."""
    rec.send_recording_name(f"tslp {info.command} {info.experiment_id}")
    rec.send_property(paths.PROPERTY_EXPERIMENT, rr.AnyValues(
        experiment_id=info.experiment_id,
        run_id=info.run_id,
        command=info.command,
        seed=info.seed,
        policies=list(info.policies),
        config=json.dumps(info.config, sort_keys=True, default=str),
        tslp_version=tslp_core.__version__,
        rerun_sdk_version=rr.__version__,
    ))
    names = sorted(info.plugins)
    rec.send_property(paths.PROPERTY_PLUGINS, rr.AnyValues(
        names=names, versions=[info.plugins[n] for n in names]
    ))


def log_curve(rec: rr.RecordingStream, entity: str, policy: str, position: int, steps: np.ndarray,
              values: np.ndarray) -> None:
    """A learning curve on the ``step`` timeline, in the colour of the policy's ``position``."""
    rec.log(entity, rr.SeriesLines(names=policy, colors=series_color(position), widths=2.0), static=True, strict=True)
    rec.send_columns(
        entity,
        indexes=[rr.TimeColumn(paths.STEP_TIMELINE, sequence=steps)],
        columns=rr.Scalars.columns(scalars=values),
        strict=True,
    )
