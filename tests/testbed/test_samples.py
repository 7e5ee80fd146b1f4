"""Input adjustment against ground truth on the nominal plant."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plants.model import TARGET_THICKNESS
from plants.oscar import GOAL_HEIGHT, OscarPlant
from testbed.oracle import solve_camera_position
from testbed.samples import Pose, adjusted_observation, build_samples, pair_indices


@pytest.fixture(scope="module")
def plants():
    return {mode: OscarPlant(camera=mode) for mode in ("fast", "rendered")}


def _random_visible_pose(plant, rng, target):
    """True theta1..3 of a random pose above ``target`` that sees it unclipped."""
    while True:
        height = rng.uniform(0.1, 0.2)
        offset = rng.uniform(-0.5, 0.5, 2) * height * math.tan(math.radians(30))
        q = plant.pose_above(target + np.array([*offset, 0.0]), height)
        q[0] += rng.uniform(-0.3, 0.3)  # a yaw change too, so R(dpsi) is exercised
        plant.set_joint_positions(q)
        observation = plant.observe()
        if observation.visible and not observation.clipped and observation.area > 300:
            return q, observation


def _ground_truth_virtual(plant, q_j):
    """The virtual target of pose j (on its optical axis, GOAL_HEIGHT below the camera)."""
    plant.set_joint_positions(q_j)
    X_WC = plant.camera_pose()
    return X_WC.translation() + X_WC.rotation().matrix() @ np.array([0, 0, GOAL_HEIGHT])


def _project(plant, q_i, p_W):
    """Pixel position and disc area of a disc centred at ``p_W`` seen from pose i."""
    plant.set_joint_positions(q_i)
    p_C = plant.camera_pose().inverse() @ p_W
    f, r = plant.params.focal_length, plant.params.target_radius
    return f * p_C[0] / p_C[2], f * p_C[1] / p_C[2], math.pi * (f * r / p_C[2]) ** 2


#: Allowed (pixel, relative area) error per camera. The construction is exact (the fast
#: camera's analytic observations agree to ~0.02 px); rendered pixel counts carry ~0.7 %
#: area noise, which the division by D amplifies in x~, y~ to ~1 px at worst.
TOLERANCE = {"fast": (0.1, 0.005), "rendered": (1.5, 0.05)}


@pytest.mark.parametrize("mode", ["fast", "rendered"])
def test_adjusted_observation_equals_ground_truth_projection(plants, mode):
    plant = plants[mode]
    pixels, area = TOLERANCE[mode]
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(100):
        target = np.array([rng.uniform(0.4, 0.6), rng.uniform(-0.2, 0.2), TARGET_THICKNESS])
        plant.place_target(target)
        q_i, obs_i = _random_visible_pose(plant, rng, target)
        q_j, obs_j = _random_visible_pose(plant, rng, target)
        pose_i = Pose(plant_measured(plant, q_i), obs_i.x, obs_i.y, obs_i.area, q_i)
        pose_j = Pose(plant_measured(plant, q_j), obs_j.x, obs_j.y, obs_j.area, q_j)
        adjusted = adjusted_observation(pose_i, pose_j, plant.goal_area())
        if adjusted is None or np.max(np.abs(adjusted[:2])) > 64:
            continue  # build_samples discards virtual targets outside the image
        x_true, y_true, area_true = _project(plant, q_i, _ground_truth_virtual(plant, q_j))
        assert adjusted[0] == pytest.approx(x_true, abs=pixels)
        assert adjusted[1] == pytest.approx(y_true, abs=pixels)
        assert adjusted[2] == pytest.approx(area_true, rel=area)
        checked += 1
    assert checked >= 30


def plant_measured(plant, q):
    plant.set_joint_positions(q)
    return plant.measured_joint_positions()[:3]


def test_oracle_move_for_the_virtual_target_is_the_sample_output(plants):
    """The move the oracle computes for the virtual target equals theta_j - theta_i."""
    plant = plants["fast"]
    rng = np.random.default_rng(3)
    for _ in range(10):
        target = np.array([rng.uniform(0.4, 0.6), rng.uniform(-0.2, 0.2), TARGET_THICKNESS])
        plant.place_target(target)
        q_i, obs_i = _random_visible_pose(plant, rng, target)
        q_j, obs_j = _random_visible_pose(plant, rng, target)
        poses = [
            Pose(plant_measured(plant, q_i), obs_i.x, obs_i.y, obs_i.area, q_i),
            Pose(plant_measured(plant, q_j), obs_j.x, obs_j.y, obs_j.area, q_j),
        ]
        samples = build_samples(poses, plant.goal_area(), 64, 64)
        if not samples:
            continue
        ((_, move),) = samples
        virtual = _ground_truth_virtual(plant, q_j)
        desired_camera = virtual + np.array([0, 0, GOAL_HEIGHT])
        q_goal = solve_camera_position(plant, desired_camera, q_i)
        np.testing.assert_allclose(q_goal - q_i, move, atol=1e-6)


@settings(max_examples=50, deadline=None)
@given(count=st.integers(0, 12), pairs=st.sampled_from(["all", "consecutive", "to-last"]))
def test_pair_indices_are_ordered_and_in_range(count, pairs):
    indices = pair_indices(count, pairs)
    assert all(0 <= i < j < count for i, j in indices)
    expected = {"all": count * (count - 1) // 2, "consecutive": max(count - 1, 0),
                "to-last": max(count - 1, 0)}  # fmt: skip
    assert len(indices) == expected[pairs]


def test_a_pose_paired_with_itself_gives_a_zero_move_to_its_own_goal_view():
    """Metamorphic: j = i means the virtual target is the centred goal view."""
    pose = Pose(np.array([0.1, 1.0, 1.5]), 3.0, -2.0, 800.0, np.zeros(3))
    adjusted = adjusted_observation(pose, pose, goal_area=1500.0)
    np.testing.assert_allclose(adjusted, [0.0, 0.0, 1500.0], atol=1e-9)


def test_the_output_is_the_command_not_the_measured_change():
    """Under a gain the executed move differs from the command; the sample keeps the command."""
    joints_i, joints_j = np.array([0.0, 1.0, 1.5]), np.array([0.02, 1.07, 1.43])
    command = (joints_j - joints_i) / 0.7  # what was commanded at gain 0.7
    poses = [
        Pose(joints_i, 3.0, -2.0, 800.0, np.zeros(3)),
        Pose(joints_j, 1.0, 1.0, 900.0, command),
    ]
    ((u, output),) = build_samples(poses, 1500.0, 64, 64)
    np.testing.assert_array_equal(output, command)
    np.testing.assert_array_equal(u[:2], joints_i[1:])


def test_pairs_across_a_move_stopped_at_a_joint_limit_are_dropped():
    joints = [np.array([0.0, 1.0, 1.5 + 0.01 * k]) for k in range(3)]
    poses = [
        Pose(joints[0], 1.0, 1.0, 800.0, np.zeros(3), segment=0),
        Pose(joints[1], 2.0, 1.0, 820.0, np.full(3, 0.01), segment=0),
        Pose(joints[2], 2.0, 2.0, 840.0, np.full(3, 0.05), segment=1),
    ]
    samples = build_samples(poses, 1500.0, 64, 64)
    assert len(samples) == 1  # only (0, 1): both others span the limited move
    np.testing.assert_array_equal(samples[0][1], np.full(3, 0.01))


def test_rendered_samples_that_pass_the_noise_bound_are_within_it(plants):
    """Far poses and small moves (babbling's pairs): the bound keeps only samples it vouches for."""
    from testbed.samples import MAX_SAMPLE_AREA_ERROR, MAX_SAMPLE_ERROR

    plant = plants["rendered"]
    rng = np.random.default_rng(11)
    kept = dropped = 0
    for _ in range(150):
        target = np.array([rng.uniform(0.4, 0.6), rng.uniform(-0.2, 0.2), TARGET_THICKNESS])
        plant.place_target(target)
        height = rng.uniform(0.12, 0.35)
        q_i = plant.pose_above(target + np.array([*rng.uniform(-0.03, 0.03, 2), 0.0]), height)
        q_j = q_i + rng.uniform(-0.05, 0.05, 3)
        observations = []
        for q in (q_i, q_j):
            plant.set_joint_positions(q)
            observations.append(plant.observe())
        if not all(o.visible and not o.clipped for o in observations):
            continue
        poses = [
            Pose(q, o.x, o.y, o.area, q) for q, o in zip((q_i, q_j), observations, strict=True)
        ]
        samples = build_samples(poses, plant.goal_area(), 64, 64)
        if not samples:
            dropped += 1
            continue
        ((u, _),) = samples
        x_true, y_true, area_true = _project(plant, q_i, _ground_truth_virtual(plant, q_j))
        assert abs(u[2] - x_true) <= MAX_SAMPLE_ERROR and abs(u[3] - y_true) <= MAX_SAMPLE_ERROR
        assert abs(u[4] / area_true - 1.0) <= MAX_SAMPLE_AREA_ERROR
        kept += 1
    assert kept >= 20 and dropped >= 20  # both sides of the bound were exercised


def test_a_virtual_target_at_zero_depth_is_not_in_front_of_the_camera():
    # s_i - s_j + s* = 1/4 - 1/2 + 1/4 = 0 exactly (areas 16, 4 and goal 16).
    pose_i = Pose(np.zeros(3), 1.0, 1.0, 16.0, np.zeros(3))
    pose_j = Pose(np.zeros(3), 2.0, 2.0, 4.0, np.zeros(3))
    assert adjusted_observation(pose_i, pose_j, goal_area=16.0) is None


def _pair_at(x_offset: float, y_offset: float) -> list[Pose]:
    """Two poses at the goal depth and yaw whose virtual target is exactly (x, y) from
    pose i: with s_i = s_j = s* the formula reduces to x~ = x_i - x_j (exact in floats)."""
    area = float(2**20)  # s = 1/1024: exact, and large enough for a small sensing error
    return [
        Pose(np.array([0.0, 1.0, 1.5]), x_offset / 2, y_offset / 2, area, np.zeros(3)),
        Pose(np.array([0.0, 1.1, 1.4]), -x_offset / 2, -y_offset / 2, area, np.full(3, 0.1)),
    ]


def test_a_virtual_target_exactly_on_the_image_border_is_kept():
    """Dropped only *beyond* the half width / half height."""
    goal_area = float(2**20)
    for x, y in [(64.0, 0.0), (0.0, 48.0), (-64.0, -48.0)]:
        ((u, _),) = build_samples(_pair_at(x, y), goal_area, 64.0, 48.0)
        np.testing.assert_array_equal(u[2:4], [x, y])
        assert build_samples(_pair_at(x, y), goal_area, 63.9, 47.9) == []


def test_a_pair_whose_sensing_error_equals_the_limit_is_kept(monkeypatch):
    """The bounds are "at most": a pair exactly at a limit is kept, one ulp over is not."""
    from testbed import samples as module

    poses, goal_area = _pair_at(20.0, -10.0), float(2**20)
    adjusted = adjusted_observation(*poses, goal_area)
    pixels, area = module.sensing_error(*poses, goal_area, adjusted)
    for name, value in [("MAX_SAMPLE_ERROR", pixels), ("MAX_SAMPLE_AREA_ERROR", area)]:
        with monkeypatch.context() as patch:
            patch.setattr(module, name, value)
            assert len(build_samples(poses, goal_area, 64, 64)) == 1
            patch.setattr(module, name, np.nextafter(value, 0.0))
            assert build_samples(poses, goal_area, 64, 64) == []


def test_an_unknown_pairs_choice_names_the_choices():
    with pytest.raises(ValueError, match=r"pairs must be one of .*'all'.*got 'every'"):
        pair_indices(4, "every")
