"""The parallel-jaw gripper: presets, jaw contacts on a mesh, and collisions on the way in."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from tslp_core.errors import InputError
from tslp_core.types import ParallelJawGrasps, SuctionGrasps
from tslp_grippers import tslp_register_grippers
from tslp_grippers.parallel_jaw import ParallelJawGripper, baxter, preset, robotiq_85, yumi

from scenes import DOWN, box, on_table as placed, top_down as grasps



def test_presets_carry_dex_net_parameters():
    assert (yumi().min_opening, yumi().max_opening, yumi().force_limit, yumi().finger_radius) == (0.0, 0.05, 20.0, 0.01)
    assert (robotiq_85().max_opening, robotiq_85().force_limit) == (0.085, 235.0)
    assert (baxter().min_opening, baxter().max_opening, baxter().force_limit) == (0.025, 0.06, 30.0)
    assert yumi().kind == "parallel-jaw" and yumi().friction == 0.5


def test_registered_specs_build_the_presets_with_overrides():
    specs = {spec.name: spec for spec in tslp_register_grippers()}
    assert set(specs) == {"yumi", "robotiq-85", "baxter"}
    gripper = specs["yumi"].build(friction=0.3, finger_depth="0.02")
    assert gripper == yumi(friction=0.3, finger_depth=0.02)
    assert gripper.friction == 0.3 and gripper.finger_depth == 0.02 and gripper.max_opening == 0.05


def test_contacts_of_a_centred_grasp_lie_on_the_faces_with_outward_normals():
    contacts = yumi().contacts(box(), grasps([0.0, 0.0, 0.025], [1.0, 0.0, 0.0]))
    assert contacts.valid.tolist() == [True]
    np.testing.assert_allclose(contacts.points[0], [[-0.015, 0.0, 0.025], [0.015, 0.0, 0.025]], atol=1e-9)
    np.testing.assert_allclose(contacts.normals[0], [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]], atol=1e-9)


def test_an_object_off_centre_in_the_opening_is_still_touched_by_both_jaws():
    contacts = yumi().contacts(box(), grasps([0.008, 0.0, 0.025], [1.0, 0.0, 0.0]))
    assert contacts.valid.tolist() == [True]
    np.testing.assert_allclose(contacts.points[0, :, 0], [-0.015, 0.015], atol=1e-9)


def test_contacts_are_invalid_when_the_object_is_wider_than_the_opening_or_missed():
    batch = grasps(
        [[0.0, 0.0, 0.025], [0.0, 0.0, 0.025], [0.0, 0.06, 0.025], [0.0, 0.0, 0.08]],
        [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
    )
    contacts = yumi().contacts(box(), batch)
    # across the 8 cm side the open jaws start inside the box; beside it and above it they miss
    assert contacts.valid.tolist() == [False, True, False, False]
    assert np.isnan(contacts.points[[0, 2, 3]]).all() and np.isnan(contacts.normals[[0, 2, 3]]).all()


def test_the_minimum_opening_rejects_objects_thinner_than_it():
    thin = box((0.02, 0.08, 0.05))
    thick = box((0.03, 0.08, 0.05))
    g = grasps([0.0, 0.0, 0.025], [1.0, 0.0, 0.0], opening=0.06)
    assert baxter().contacts(thin, g).valid.tolist() == [False]  # 2 cm < 2.5 cm minimum
    assert baxter().contacts(thick, g).valid.tolist() == [True]


def test_fingers_collide_with_the_table_when_they_reach_below_it():
    # the tips reach 5 mm (or 1 cm) below the centre and must stay 2 mm above the table
    batch = grasps([[0.0, 0.0, 0.025], [0.0, 0.0, 0.0065], [0.0, 0.0, 0.0075]], [[1.0, 0.0, 0.0]] * 3)
    assert yumi().collides(box(), batch).tolist() == [False, True, False]
    assert yumi(finger_depth=0.01).collides(box(), batch).tolist() == [False, True, True]


def test_fingers_collide_with_the_object_when_they_land_on_it():
    gripper = yumi()
    # shifted 1.2 cm along the axis, the inner face of one finger (2.5 cm from the centre) is over the box
    batch = grasps([[0.0, 0.0, 0.025], [0.012, 0.0, 0.025], [0.008, 0.0, 0.025]], [[1.0, 0.0, 0.0]] * 3)
    assert gripper.collides(box(), batch).tolist() == [False, True, False]


def test_fingers_collide_with_parts_of_the_object_above_them():
    # a post standing beside the grasped block, under the path of one finger
    block = trimesh.creation.box(extents=(0.03, 0.03, 0.03))
    post = trimesh.creation.box(extents=(0.01, 0.01, 0.08))
    post.apply_translation([0.03, 0.0, 0.025])
    obj = placed(trimesh.util.concatenate([block, post]))
    batch = grasps([[0.0, 0.0, 0.015], [0.0, 0.0, 0.015]], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    assert yumi().collides(obj, batch).tolist() == [True, False]


def test_bad_grasps_and_parameters_raise_input_errors():
    gripper = yumi()
    with pytest.raises(InputError, match="opening"):
        gripper.contacts(box(), grasps([0.0, 0.0, 0.025], [1.0, 0.0, 0.0], opening=0.06))
    with pytest.raises(InputError, match="parallel-jaw"):
        gripper.collides(box(), SuctionGrasps(np.zeros((1, 3)), np.tile(DOWN, (1, 1))))
    axis, approach = np.array([[1.0, 0.0, 0.0]]), np.array([[0.6, 0.0, -0.8]])
    tilted = ParallelJawGrasps(np.zeros((1, 3)), axis, approach, np.array([0.04]))
    with pytest.raises(InputError, match="perpendicular"):
        gripper.contacts(box(), tilted)
    with pytest.raises(InputError, match="max_opening"):
        ParallelJawGripper("bad", 0.05, 0.04, 20.0, 0.01, 0.01)
    with pytest.raises(InputError, match="friction"):
        yumi(friction="slippery")
    with pytest.raises(InputError, match="unknown parallel-jaw gripper"):
        preset("pr2")
