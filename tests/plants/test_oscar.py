"""OscarPlant's own contract: the goal, moves within limits, input checks, camera modes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plants.model import JOINT_LIMITS, TARGET_THICKNESS
from plants.oscar import GOAL_HEIGHT, OscarPlant
from plants.parameters import NOMINAL


def test_goal_pose_has_zero_grasp_error_and_the_goal_area(rendered_plant, fast_plant):
    target = np.array([0.45, -0.12, TARGET_THICKNESS])
    for plant in (rendered_plant, fast_plant):
        plant.place_target(target)
        plant.set_joint_positions(plant.pose_above(target, GOAL_HEIGHT))
        assert plant.grasp_error() < 1e-9
        np.testing.assert_allclose(
            plant.desired_camera_position(), target + np.array([0, 0, GOAL_HEIGHT])
        )
        observation = plant.observe()
        assert abs(observation.x) < 0.5 and abs(observation.y) < 0.5
        assert observation.area == pytest.approx(plant.goal_area(), rel=0.02)
    # The grasp error is the camera's distance from the goal, metres.
    fast_plant.set_joint_positions(
        fast_plant.pose_above(target + np.array([0.003, 0.0, 0.004]), GOAL_HEIGHT)
    )
    assert fast_plant.grasp_error() == pytest.approx(0.005, abs=1e-9)


def test_goal_area_follows_focal_length_and_radius(fast_plant):
    base = fast_plant.goal_area()
    fast_plant.set_parameters(
        NOMINAL.replace(focal_length=NOMINAL.focal_length * 2, target_radius=0.03)
    )
    assert fast_plant.goal_area() == pytest.approx(base * 4 * 1.5**2, rel=1e-12)


def test_move_holds_the_joint_limits(fast_plant):
    fast_plant.set_joint_positions(JOINT_LIMITS[:3, 1] - 0.01)
    executed = fast_plant.move([0.5, 0.5, -0.005])
    expected = [JOINT_LIMITS[0, 1], JOINT_LIMITS[1, 1], JOINT_LIMITS[2, 1] - 0.015]
    np.testing.assert_allclose(fast_plant.joint_positions()[:3], expected, atol=1e-12)
    np.testing.assert_allclose(executed, [0.01, 0.01, -0.005], atol=1e-12)
    before = fast_plant.joint_positions()[:3]
    executed = fast_plant.move([-10.0, -10.0, -10.0])
    np.testing.assert_allclose(fast_plant.joint_positions()[:3], JOINT_LIMITS[:3, 0])
    np.testing.assert_allclose(executed, JOINT_LIMITS[:3, 0] - before, atol=1e-12)


@pytest.mark.parametrize(
    ("method", "argument"),
    [
        ("set_joint_positions", [0.1, 0.2]),
        ("set_joint_positions", [0.1, math.nan, 0.3]),
        ("move", [0.1, 0.2, math.inf]),
        ("place_target", [0.5, 0.0]),
        ("place_target", [0.5, math.nan, 0.0]),
    ],
)
def test_bad_inputs_raise_value_error_and_change_nothing(fast_plant, method, argument):
    q, target = fast_plant.joint_positions(), fast_plant.target_position
    with pytest.raises(ValueError):
        getattr(fast_plant, method)(argument)
    np.testing.assert_array_equal(fast_plant.joint_positions(), q)
    np.testing.assert_array_equal(fast_plant.target_position, target)


def test_pose_above_out_of_reach_raises(fast_plant):
    with pytest.raises(ValueError, match="reach"):
        fast_plant.pose_above([2.0, 0.0, 0.0], 0.1)


def test_camera_modes(fast_plant):
    with pytest.raises(ValueError, match="camera"):
        OscarPlant(camera="pinhole")
    with pytest.raises(RuntimeError, match="fast"):
        fast_plant.label_image()
    with pytest.raises(RuntimeError, match="side_view"):
        fast_plant.side_image()
    assert fast_plant.observe() == fast_plant.observe_fast()


def test_default_plant_sees_the_default_target():
    plant = OscarPlant(camera="rendered")
    assert plant.target_position[2] == TARGET_THICKNESS  # on the table, not in it
    observation = plant.observe()
    assert observation.visible and not observation.clipped
    assert observation.area == pytest.approx(plant.observe_fast().area, rel=0.03)
