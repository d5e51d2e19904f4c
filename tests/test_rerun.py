"""The rerun recorder: experiments written to .rrd through the event hooks, and read back."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import click
import numpy as np
import pytest
import trimesh
from click.testing import CliRunner

from tslp_core.bandit import EvaluationProtocol, RolloutUnit, run_unit
from tslp_core.errors import InputError
from tslp_core.experiment import run_experiment
from tslp_core.plugins import build_registry
from tslp_core.types import (
    ArmSet,
    CameraIntrinsics,
    ExperimentInfo,
    ImageGrasps,
    Observation,
    ParallelJawGrasps,
    PlacedObject,
)

import tslp_rerun

import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from tslp_rerun import blueprint, paths
from tslp_core.cli import cli
from tslp_rerun.cli import inspect
from tslp_rerun.colors import quality_colors
from tslp_rerun.framing import image_frame, world_eye
from tslp_rerun.reader import read_recording
from tslp_rerun.recorder import mean_pulls, table_corners
from tslp_rerun.whiskers import image_strips, world_strips

POLICIES = ["greedy", "ts-uniform", "tslp-5", "tslp-10", "tslp-50", "tslp-100", "oracle"]
BOX = np.array([0.06, 0.04, 0.03])  # x, y, z extents in metres
CAMERA_HEIGHT = 0.8
RERUN_CLI = Path(sys.executable).with_name("rerun")


def camera_pose(yaw: float) -> np.ndarray:
    """The overhead camera (rotation diag(1, -1, -1)), turned by ``yaw`` about the vertical."""
    c, s = np.cos(yaw), np.sin(yaw)
    pose = np.eye(4)
    pose[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.diag([1.0, -1.0, -1.0])
    pose[2, 3] = CAMERA_HEIGHT
    return pose


def box_observation(pose: np.ndarray, noise: float = 0.0, seed: int = 0) -> Observation:
    """The exact depth image of a box standing on the table under the camera (+ optional noise)."""
    intr = CameraIntrinsics.phoxi_s_half()
    v, u = np.mgrid[0 : intr.height, 0 : intr.width] + 0.5
    rays = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones_like(u)], axis=-1)
    top = CAMERA_HEIGHT - BOX[2]  # the optical axis is vertical, so depth = height above the plane
    hit = (rays * top) @ pose[:3, :3].T + pose[:3, 3]
    inside = (np.abs(hit[..., 0]) < BOX[0] / 2) & (np.abs(hit[..., 1]) < BOX[1] / 2)
    depth = np.where(inside, top, CAMERA_HEIGHT)
    depth = depth + np.random.default_rng(seed).normal(0, noise, depth.shape) if noise else depth
    return Observation(depth.astype(np.float32), intr, pose)


def box_arm_set(index: int, n_arms: int, seed: int, *, yaw: float = 0.0, image: bool = True,
                scene: bool = True, noise: float = 0.0) -> ArmSet:
    """K top-down grasps across a box, in the image and in the world, with q and p."""
    rng = np.random.default_rng(seed)
    pose = camera_pose(yaw)
    observation = box_observation(pose, noise, seed)
    intr = observation.intrinsics
    top = CAMERA_HEIGHT - BOX[2]
    angle = rng.uniform(-np.pi / 2, np.pi / 2, n_arms)
    pixels = np.column_stack([intr.cx + rng.uniform(-15, 15, n_arms), intr.cy + rng.uniform(-15, 15, n_arms)])
    depth = np.full(n_arms, top + 0.01)
    width = np.full(n_arms, 0.05 * intr.fx / top)
    grasp_image = ImageGrasps(pixels, angle, depth, width)
    axis_camera = np.column_stack([np.cos(angle), np.sin(angle), np.zeros(n_arms)])
    grasps = ParallelJawGrasps(
        center=observation.deproject(pixels, depth),
        axis=axis_camera @ pose[:3, :3].T,
        approach=np.tile(pose[:3, 2], (n_arms, 1)),
        opening=np.full(n_arms, 0.05),
        image=grasp_image if image else None,
    )
    mesh = trimesh.creation.box(extents=BOX)
    mesh.apply_translation([0, 0, BOX[2] / 2])
    placed = PlacedObject("box", mesh, 0.12, np.array([0, 0, BOX[2] / 2]), pose_index=2, pose_probability=0.4)
    truth = rng.uniform(0.0, 0.8, n_arms)
    prior = np.clip(truth + rng.normal(0, 0.2, n_arms), 0, 1)
    return ArmSet(index, prior, truth, grasps, observation if scene else None, placed if scene else None)


def array_arm_sets(n_sets: int, n_arms: int, seed: int) -> list[ArmSet]:
    rng = np.random.default_rng(seed)
    return [ArmSet(i, rng.uniform(0, 1, n_arms), rng.uniform(0, 1, n_arms)) for i in range(n_sets)]


@pytest.fixture(scope="module")
def registry():
    registry = build_registry()
    assert registry.plugin_manager.get_plugin("rerun") is tslp_rerun  # registered by its entry point
    return registry


@pytest.fixture(scope="module")
def recorded(tmp_path_factory, registry):
    """One experiment under the paper's protocol (500 steps, 51 evaluations): a box seen by the
    camera, then the same box with the camera turned 90 degrees, then arms with only world
    geometry (no observation, no object)."""
    home = tmp_path_factory.mktemp("home")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HOME", str(home))
        path = tmp_path_factory.mktemp("rec") / "x.rrd"
        sets = [box_arm_set(0, 12, 1), box_arm_set(1, 12, 2, yaw=np.pi / 2), box_arm_set(2, 12, 3, image=False, scene=False)]
        report = run_experiment(sets, POLICIES, n_runs=2, seed=5, registry=registry, keep_history=True,
                                config={"record": str(path)})
    return report, read_recording(path), path


def test_properties_name_the_experiment_its_seed_and_plugins(recorded, registry):
    report, summary, path = recorded
    assert summary.finished
    assert summary.application_id == "tslp"
    assert summary.experiment_id == report.experiment.experiment_id
    assert summary.recording_id == summary.run_id == report.experiment.run_id != summary.experiment_id
    assert (summary.command, summary.seed) == ("bandit", 5)
    assert summary.config == report.experiment.config
    assert summary.config["record"] == str(path)
    assert summary.plugins == registry.versions()
    assert summary.plugins["policies"].startswith("tslp ")
    assert "rerun" in summary.plugins
    assert summary.versions["rerun_sdk_version"] == rr.__version__
    assert summary.policies == tuple(POLICIES)


def test_scene_is_recorded_per_arm_set(recorded):
    report, summary, _ = recorded
    assert [s.index for s in summary.arm_sets] == [0, 1, 2]
    for arm_set, info in zip(report.arm_sets[:2], summary.arm_sets[:2]):
        assert info.depth_shape == (386, 516)
        np.testing.assert_allclose(info.camera_pose, arm_set.observation.camera_pose, atol=1e-6)
        assert (info.object.name, info.object.pose_index, info.object.mass) == ("box", 2, 0.12)
        assert info.object.pose_probability == pytest.approx(0.4)
        assert (info.object.n_vertices, info.object.n_triangles) == (8, 12)
        assert info.grasp_kind == "parallel-jaw" and info.n_arms == 12
    world_only = summary.arm_sets[2]
    assert world_only.object is None and world_only.depth_shape is None and world_only.camera_pose is None


def test_every_whisker_entity_has_one_strip_per_arm(recorded):
    _, summary, _ = recorded
    image_set = {"world/arms/prior", "world/arms/truth", "world/camera/depth/arms_prior", "world/camera/depth/arms_truth"}
    image_set |= {f"world/camera/depth/posterior/{p}" for p in POLICIES}
    marks = {"world/camera/depth/best": 2} | {f"world/camera/depth/posterior_best/{p}": 1 for p in POLICIES}
    for info in summary.arm_sets[:2]:
        assert info.whiskers == {name: 12 for name in image_set}
        assert info.marks == marks  # the best arm by p and by q, and each policy's final choice
    world_set = {"world/arms/prior", "world/arms/truth"} | {f"world/arms/posterior/{p}" for p in POLICIES}
    assert summary.arm_sets[2].whiskers == {name: 12 for name in world_set}


def test_curves_have_one_point_per_evaluation_and_the_mean_over_runs(recorded):
    report, summary, _ = recorded
    eval_steps = EvaluationProtocol().eval_steps
    assert len(eval_steps) == 51
    for name in POLICIES:
        for i, result in enumerate(report.results[name]):
            curve = summary.arm_sets[i].curves[name]
            np.testing.assert_array_equal(curve.steps, eval_steps)
            np.testing.assert_allclose(curve.values, result.curves.mean(axis=0))
            assert summary.arm_sets[i].posterior_evaluations[name] == 51
            assert summary.arm_sets[i].posterior_whisker_steps[name] == 51
            assert summary.arm_sets[i].scores[name]["mean"] == pytest.approx(result.scores.mean())
        mean = np.mean([r.curves.mean(axis=0) for r in report.results[name]], axis=0)
        np.testing.assert_allclose(summary.curves[name].values, mean)


def test_final_scores_and_mismatch_match_the_summary(recorded):
    report, summary, _ = recorded
    expected = report.summary()
    assert summary.scores == expected["policies"]
    assert summary.mismatch == pytest.approx(expected["prior_mismatch"]["mean"])
    for info, m in zip(summary.arm_sets, expected["prior_mismatch"]["per_set"]):
        assert info.mismatch == pytest.approx(m)


def test_posterior_whisker_colours_are_the_mean_posterior_at_each_step(recorded):
    """Read the colours with rerun's reader directly, not through ours."""
    report, _, path = recorded
    entity = "/" + paths.posterior_arms_2d(1, "tslp-5")
    [chunk] = [c for c in RrdReader(path).stream().to_chunks() if c.entity_path == entity and not c.is_static]
    batch = chunk.to_record_batch()
    steps = batch.column("step").to_numpy()
    colours = np.array(batch.column("LineStrips2D:colors").to_pylist(), dtype=np.uint32)  # (E, K) as 0xRRGGBBAA
    expected_rgb = quality_colors(report.results["tslp-5"][1].history.mean(axis=1))  # (E, K, 3)
    order = np.argsort(steps)
    rgb = np.stack([(colours >> 24) & 255, (colours >> 16) & 255, (colours >> 8) & 255], axis=-1)[order]
    np.testing.assert_array_equal(rgb, expected_rgb)
    assert not np.array_equal(rgb[0], rgb[-1])  # the posterior moved while learning


def test_blueprint_lays_out_scene_image_and_curves(recorded):
    _, _, path = recorded
    reader = RrdReader(path)
    views = set()
    for store in reader.blueprints():
        for chunk in reader.stream(store=store).to_chunks():
            batch = chunk.to_record_batch()
            if "ViewBlueprint:class_identifier" in batch.schema.names:
                views.add((batch.column("ViewBlueprint:class_identifier")[0].as_py()[0],
                           batch.column("ViewBlueprint:space_origin")[0].as_py()[0]))
    assert ("3D", "arm_sets/0/world") in views
    assert ("2D", "arm_sets/1/world/camera") in views
    assert ("TimeSeries", "policies") in views
    assert ("TimeSeries", "arm_sets/2") in views
    assert ("3D", "arm_sets/2/world") in views  # posterior whiskers of the set with no image


@pytest.mark.skipif(not RERUN_CLI.exists() and shutil.which("rerun") is None, reason="no rerun CLI installed")
def test_rerun_cli_verifies_the_file(recorded):
    _, _, path = recorded
    binary = str(RERUN_CLI) if RERUN_CLI.exists() else shutil.which("rerun")
    done = subprocess.run([binary, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "verified without error" in done.stdout + done.stderr


def test_inspect_lists_every_policy_with_its_score(recorded):
    report, _, path = recorded
    result = CliRunner().invoke(cli, ["inspect", str(path)])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    for name in POLICIES:
        stats = report.stats(name)
        [row] = [line for line in lines if line.startswith(f"{name} ")]
        assert f"{stats.mean:.2f}" in row and "51 evaluations" in row
    assert f"prior mismatch M: {report.summary()['prior_mismatch']['mean']:.3f}" in result.output
    assert "box, stable pose 2" in result.output
    assert "depth image 516x386" in result.output
    assert "rerun (tslp " in result.output and "policies (tslp " in result.output
    assert "arm_sets/*/world/camera/depth" in result.output


def test_inspect_json_round_trips(recorded):
    report, _, path = recorded
    result = CliRunner().invoke(cli, ["inspect", str(path), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["policies"] == POLICIES
    assert data["scores"]["oracle"]["mean"] == pytest.approx(report.stats("oracle").mean)
    assert data["arm_sets"][0]["depth_shape"] == [386, 516]
    assert len(data["curves"]["tslp-5"]["values"]) == 51
    assert any(e.endswith("world/object") for e in data["entities"])


def test_inspect_is_added_to_the_cli_by_the_hook(registry):
    group = click.Group("tslp")
    registry.hook.tslp_register_commands(cli=group)
    assert group.commands["inspect"] is inspect


def one_line_error(result, *fragments):
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    [line] = [line for line in result.output.splitlines() if line.strip()]
    for fragment in fragments:
        assert fragment in line, line


def test_inspect_refuses_missing_and_foreign_files(tmp_path):
    one_line_error(CliRunner().invoke(cli, ["inspect", str(tmp_path / "nope.rrd")]), "no such recording file")
    text = tmp_path / "notes.rrd"
    text.write_text("hello")
    one_line_error(CliRunner().invoke(cli, ["inspect", str(text)]), "not a readable rerun recording")
    one_line_error(CliRunner().invoke(cli, ["inspect", str(tmp_path)]), "is a directory")
    other = tmp_path / "other.rrd"
    stream = rr.RecordingStream("someone_else", recording_id="r1")
    stream.save(other)
    stream.log("points", rr.Points3D([[0, 0, 0]]))
    stream.flush()
    stream.disconnect()
    one_line_error(CliRunner().invoke(cli, ["inspect", str(other)]), "application 'someone_else'", "not a tslp recording")


def test_arm_sets_without_geometry_record_bars_curves_and_odd_policy_names(tmp_path, registry):
    path = tmp_path / "deep" / "arrays.rrd"  # the folder is made
    policies = ["ts:S=20", "epsilon-greedy:epsilon=0.05", "oracle"]
    report = run_experiment(array_arm_sets(2, 30, 0), policies, n_runs=3, protocol=EvaluationProtocol(steps=50),
                            registry=registry, keep_history=True, workers=2, config={"record": str(path)})
    summary = read_recording(path)
    assert summary.finished and summary.policies == tuple(policies)
    for info in summary.arm_sets:
        assert info.object is None and info.depth_shape is None and info.whiskers == {}
        assert info.grasp_kind == "" and info.n_arms == 30
        assert info.posterior_evaluations == {p: 6 for p in policies}
    for name in policies:
        np.testing.assert_allclose(summary.curves[name].values,
                                   np.mean([r.curves.mean(axis=0) for r in report.results[name]], axis=0))
    assert set(summary.scores) == set(policies)


def test_without_history_no_posterior_is_recorded(tmp_path, registry):
    path = tmp_path / "h.rrd"
    run_experiment([box_arm_set(0, 8, 1)], ["tslp-5"], n_runs=2, protocol=EvaluationProtocol(steps=30),
                   registry=registry, config={"record": str(path)})
    info = read_recording(path).arm_sets[0]
    assert info.posterior_evaluations == {} and info.posterior_whisker_steps == {}
    assert len(info.curves["tslp-5"].steps) == 4


def test_no_record_writes_nothing(tmp_path, monkeypatch, registry):
    monkeypatch.chdir(tmp_path)
    for config in ({"record": None}, {}, None):
        run_experiment(array_arm_sets(1, 5, 0), ["greedy"], n_runs=1, protocol=EvaluationProtocol(steps=10),
                       registry=registry, config=config)
    assert list(tmp_path.iterdir()) == []
    assert tslp_rerun._recorders == {}


@pytest.mark.parametrize(
    ("record", "fragment"),
    [("out.txt", "must end in .rrd"), (3, "must be the path of an .rrd file"), ("", "must be the path")],
)
def test_bad_record_values_are_input_errors(tmp_path, registry, record, fragment):
    value = str(tmp_path / record) if isinstance(record, str) and record else record
    with pytest.raises(InputError, match=fragment):
        run_experiment(array_arm_sets(1, 5, 0), ["greedy"], n_runs=1, protocol=EvaluationProtocol(steps=10),
                       registry=registry, config={"record": value})


def test_record_path_that_is_a_directory(tmp_path, registry):
    folder = tmp_path / "x.rrd"
    folder.mkdir()
    with pytest.raises(InputError, match="is a directory"):
        run_experiment(array_arm_sets(1, 5, 0), ["greedy"], n_runs=1, protocol=EvaluationProtocol(steps=10),
                       registry=registry, config={"record": str(folder)})


def test_rerun_switched_off_by_the_environment_is_an_input_error(tmp_path, monkeypatch, registry):
    monkeypatch.setenv("RERUN", "off")
    with pytest.raises(InputError, match="RERUN='off'"):
        run_experiment(array_arm_sets(1, 5, 0), ["greedy"], n_runs=1, protocol=EvaluationProtocol(steps=10),
                       registry=registry, config={"record": str(tmp_path / "off.rrd")})
    assert not (tmp_path / "off.rrd").exists()


def test_an_unfinished_experiment_leaves_a_readable_file(tmp_path, registry):
    """Events up to one policy result, then no end: what a crash leaves once rerun has flushed."""
    path = tmp_path / "partial.rrd"
    info = ExperimentInfo("partial0001", "explore", 3, {"record": str(path)}, registry.versions(), ("tslp-5",))
    arm_set = box_arm_set(0, 6, 4)
    protocol = EvaluationProtocol(steps=20)
    result = run_unit(RolloutUnit("tslp-5", arm_set.prior, arm_set.truth), 2, protocol, 0, keep_history=True)
    registry.hook.tslp_experiment_started(experiment=info)
    registry.hook.tslp_arms_sampled(experiment=info, arm_set=arm_set)
    registry.hook.tslp_policy_evaluated(experiment=info, arm_set=arm_set, policy="tslp-5", result=result)
    recorder = tslp_rerun._recorders.pop(info.run_id)
    try:
        recorder.rec.flush()
        summary = read_recording(path)
    finally:
        recorder.close()
    assert not summary.finished and summary.scores == {} and summary.mismatch is None
    assert summary.arm_sets[0].depth_shape == (386, 516)
    assert len(summary.arm_sets[0].curves["tslp-5"].steps) == 3
    assert "unfinished" in CliRunner().invoke(cli, ["inspect", str(path)]).output


def test_file_stays_small(tmp_path, registry):
    """Two K = 100 sets with incompressible (noisy) depth images, seven policies with history:
    the budget is 50 MB for ten such sets."""
    path = tmp_path / "size.rrd"
    sets = [box_arm_set(i, 100, i, noise=0.002) for i in range(2)]
    run_experiment(sets, POLICIES, n_runs=2, registry=registry, keep_history=True, config={"record": str(path)})
    assert path.stat().st_size < 2 * 50e6 / 10 / 2  # under half the per-set budget


def test_whisker_geometry():
    grasps = ParallelJawGrasps(
        center=np.array([[0.0, 0.0, 0.01]]), axis=np.array([[1.0, 0.0, 0.0]]),
        approach=np.array([[0.0, 0.0, -1.0]]), opening=np.array([0.04]),
        image=ImageGrasps(np.array([[100.0, 50.0]]), np.array([np.pi / 2]), np.array([0.7]), np.array([20.0])),
    )
    np.testing.assert_allclose(world_strips(grasps)[0], [[-0.02, 0, 0.01], [0, 0, 0.01], [0, 0, 0.03], [0, 0, 0.01],
                                                         [0.02, 0, 0.01]], atol=1e-7)
    # jaw axis along +v: ends at v = 50 -+ 10, with a bar of +-3 px across (along u) at each
    np.testing.assert_allclose(image_strips(grasps)[0], [[97, 40], [103, 40], [100, 40], [100, 60], [103, 60],
                                                         [97, 60]], atol=1e-4)
    assert image_strips(ParallelJawGrasps(grasps.center, grasps.axis, grasps.approach, grasps.opening)) is None


def test_quality_colours_run_red_to_green():
    colours = quality_colors(np.array([0.0, 0.5, 1.0, 2.0, np.nan]))
    np.testing.assert_array_equal(colours, [[215, 48, 39], [255, 255, 191], [26, 152, 80], [26, 152, 80], [128, 128, 128]])


def test_table_is_a_patch_around_the_object_on_the_plane():
    placed = box_arm_set(0, 2, 0).placed
    corners = table_corners(placed)
    assert corners[:, 2] == pytest.approx(np.zeros(4))
    assert corners[:, 0].max() == pytest.approx(2 * 0.06 / 2) and corners[:, 1].min() == pytest.approx(-2 * 0.06 / 2)


def test_mean_pulls_counts_the_pulls_before_each_evaluation():
    pulls = np.array([[0, 0, 1, 2], [1, 1, 1, 1]])
    counts = mean_pulls(pulls, np.array([0, 2, 4]), 3)
    np.testing.assert_allclose(counts, [[0, 0, 0], [1, 1, 0], [1, 2.5, 0.5]])


def test_a_rerun_of_the_same_configuration_is_a_new_recording_with_the_same_experiment_id(tmp_path, registry):
    """Fault 10 of the plugin-authors issue: ``experiment_id`` repeats with the configuration,
    so files (and rerun recording ids) named after it clashed; each run has its own ``run_id``."""
    summaries = []
    path = tmp_path / "again.rrd"
    for _ in range(2):
        run_experiment(array_arm_sets(1, 5, 0), ("greedy",), n_runs=1, seed=1, registry=registry,
                       protocol=EvaluationProtocol(steps=10), config={"record": str(path)})
        summaries.append(read_recording(path))
    first, second = summaries
    assert first.experiment_id == second.experiment_id
    assert first.run_id != second.run_id and first.recording_id != second.recording_id


def test_the_image_frame_holds_the_object_and_its_whiskers_and_its_depths():
    arm_set = box_arm_set(0, 12, 1, noise=0.001)
    observation = arm_set.observation
    strips = image_strips(arm_set.grasps)
    frame = image_frame(observation, strips)
    rows, cols = np.nonzero(observation.depth < CAMERA_HEIGHT - 0.01)  # the box's top
    assert frame.u_range[0] <= cols.min() and cols.max() <= frame.u_range[1]
    assert frame.v_range[0] <= rows.min() and rows.max() <= frame.v_range[1]
    points = strips.reshape(-1, 2)
    assert frame.u_range[0] <= points[:, 0].min() and points[:, 0].max() <= frame.u_range[1]
    width = frame.u_range[1] - frame.u_range[0]
    assert width < observation.intrinsics.width / 2  # framed on the object, not the whole table
    box_top = observation.depth[rows, cols]
    assert frame.depth_range[0] <= box_top.min() and frame.depth_range[1] >= CAMERA_HEIGHT
    assert frame.depth_range[1] - frame.depth_range[0] < 0.1  # the colours span the scene, not 0 to 0.8 m


def test_the_blueprint_frames_every_image_view_and_points_the_3d_eye_at_the_object(recorded):
    arm_set = box_arm_set(0, 12, 1)
    frame = image_frame(arm_set.observation, image_strips(arm_set.grasps))
    eye = world_eye(arm_set.placed)
    layout = blueprint.ArmSetLayout(0, world=True, image_arms=True, world_arms=True, frame=frame, eye=eye)
    tab = blueprint.arm_set_tab(layout, POLICIES)
    views = list(_views(tab))
    images = [v for v in views if isinstance(v, rrb.Spatial2DView)]
    assert [v.name for v in images] == ["q", "p", *POLICIES]
    for view in images:
        bounds = view.properties["VisualBounds2D"].range.as_arrow_array().to_pylist()[0]
        assert bounds == {"x_range": list(frame.u_range), "y_range": list(frame.v_range)}
    scene = next(v for v in views if isinstance(v, rrb.Spatial3DView))
    look = scene.properties["EyeControls3D"].look_target.as_arrow_array().to_pylist()[0]
    np.testing.assert_allclose(look, arm_set.placed.mesh.bounds.mean(axis=0), atol=1e-6)
    assert f"- {paths.depth(0)}/**" in [str(c) for c in scene.contents]  # no back-projected cloud
    assert {v.name for v in views if isinstance(v, rrb.BarChartView)} == {"q", "p", *POLICIES}
    assert tab.name == "set 0"


def test_the_recorded_depth_colours_span_the_objects_depths(recorded):
    report, _, path = recorded
    reader = RrdReader(path)
    depth_range = None
    for chunk in reader.stream(store=reader.recordings()[0]).to_chunks():
        batch = chunk.to_record_batch()
        if chunk.entity_path == "/" + paths.depth(0) and "DepthImage:depth_range" in batch.schema.names:
            depth_range = batch.column("DepthImage:depth_range")[0].as_py()[0]
    observation = report.arm_sets[0].observation
    near = observation.depth[observation.depth > 0].min()
    assert depth_range[0] <= near < CAMERA_HEIGHT <= depth_range[1] < 0.9


def _views(container):
    for item in container.contents:
        if isinstance(item, rrb.View):
            yield item
        else:
            yield from _views(item)


def test_the_recording_keeps_each_tabs_layout_so_the_blueprint_can_be_rebuilt(recorded):
    report, summary, _ = recorded
    arm_set = report.arm_sets[0]
    layout = summary.arm_sets[0].layout
    assert layout == blueprint.ArmSetLayout(
        0, True, True, True, frame=image_frame(arm_set.observation, image_strips(arm_set.grasps)),
        eye=world_eye(arm_set.placed),
    )
    assert summary.arm_sets[2].layout.frame is None and summary.arm_sets[2].layout.image_arms is False
    rebuilt = blueprint.build(summary.policies, [a.layout for a in summary.arm_sets], active_tab="set 1")
    assert rebuilt.root_container.active_tab == 2  # overview, set 0, set 1
    with pytest.raises(InputError, match="the recording has no tab 'set 9'; its tabs: overview, set 0, set 1, set 2"):
        blueprint.build(summary.policies, [a.layout for a in summary.arm_sets], active_tab="set 9")
