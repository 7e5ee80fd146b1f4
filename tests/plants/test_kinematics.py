"""Drake's forward kinematics of the camera against one written here from the parameters."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from plants.kinematics import inverse_camera_position
from plants.model import JOINT_LIMITS
from plants.parameters import NOMINAL, PlantParameters


def rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def transform(rotation=None, translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    X = np.eye(4)
    if rotation is not None:
        X[:3, :3] = rotation
    X[:3, 3] = translation
    return X


def independent_camera_pose(q_arm, params: PlantParameters) -> tuple[np.ndarray, np.ndarray]:
    """X_WC (4x4) and the six true joint angles, from the arm's description alone.

    The wrist follows the *measured* angles: it is commanded theta4 = theta6 = 0 and
    theta5 = pi - measured theta2 - measured theta3; each joint settles at the true angle
    command - offset.
    """
    offsets = np.asarray(params.encoder_offsets)
    t1, t2, t3 = q_arm
    t4 = 0.0 - offsets[3]
    t5 = math.pi - (t2 + offsets[1]) - (t3 + offsets[2]) - offsets[4]
    t6 = 0.0 - offsets[5]
    roll, pitch, yaw = params.camera_mount_rpy
    chain = [
        transform(rot_z(t1)),  # base yaw about world z
        transform(rot_y(t2), (0.0, 0.0, params.shoulder_height)),  # shoulder pitch
        transform(rot_y(t3), (0.0, 0.0, params.upper_arm)),  # elbow pitch
        transform(rot_z(t4), (0.0, 0.0, params.forearm)),  # wrist roll
        transform(rot_y(t5)),  # wrist pitch
        transform(rot_z(t6)),  # flange roll
        transform(rot_z(-math.pi / 2), (0.0, 0.0, params.wrist_to_camera)),  # camera on flange
        # The mount perturbation: roll, pitch, yaw about the camera's x, y, z (Drake's
        # RollPitchYaw: R = Rz(yaw) Ry(pitch) Rx(roll)), offset in the camera frame.
        transform(rot_z(yaw) @ rot_y(pitch) @ rot_x(roll), params.camera_mount_offset),
    ]
    X_WC = np.eye(4)
    for X in chain:
        X_WC = X_WC @ X
    return X_WC, np.array([t1, t2, t3, t4, t5, t6])


arm_angles = st.tuples(*(st.floats(float(low), float(high)) for low, high in JOINT_LIMITS[:3]))
small_angle = st.floats(-0.15, 0.15)
perturbed_parameters = st.builds(
    PlantParameters,
    shoulder_height=st.floats(0.3, 0.6),
    upper_arm=st.floats(0.3, 0.5),
    forearm=st.floats(0.3, 0.5),
    wrist_to_camera=st.floats(0.05, 0.15),
    encoder_offsets=st.tuples(*[small_angle] * 6),
    camera_mount_rpy=st.tuples(*[small_angle] * 3),
    camera_mount_offset=st.tuples(*[st.floats(-0.02, 0.02)] * 3),
)


@settings(max_examples=150, deadline=None)
@given(q_arm=arm_angles, params=perturbed_parameters)
def test_drake_camera_pose_matches_independent_forward_kinematics(shared_fast_plant, q_arm, params):
    plant = shared_fast_plant
    plant.set_parameters(params)
    plant.set_joint_positions(q_arm)
    X_WC_expected, q_expected = independent_camera_pose(q_arm, params)
    np.testing.assert_allclose(plant.joint_positions(), q_expected, atol=1e-12)
    np.testing.assert_allclose(
        plant.measured_joint_positions(), q_expected + params.encoder_offsets, atol=1e-12
    )
    np.testing.assert_allclose(plant.camera_pose().GetAsMatrix4(), X_WC_expected, atol=1e-12)


def test_rendered_and_fast_plants_share_the_camera_pose(shared_fast_plant, shared_rendered_plant):
    # The sensor's mount (SetX_PB) and the FK frame must move together; the rendered
    # observations checked in test_camera.py depend on it, this checks the FK side.
    rng = np.random.default_rng(3)
    params = NOMINAL.replace(
        forearm=0.43, camera_mount_rpy=(0.05, -0.04, 0.3), camera_mount_offset=(0.01, 0, 0.02)
    )
    for plant in (shared_fast_plant, shared_rendered_plant):
        plant.set_parameters(params)
    for _ in range(5):
        q = rng.uniform(JOINT_LIMITS[:3, 0], JOINT_LIMITS[:3, 1])
        poses = []
        for plant in (shared_fast_plant, shared_rendered_plant):
            plant.set_joint_positions(q)
            poses.append(plant.camera_pose().GetAsMatrix4())
        np.testing.assert_array_equal(poses[0], poses[1])


@settings(max_examples=100, deadline=None)
@given(
    reach=st.floats(0.3, 0.7),
    yaw=st.floats(-math.pi / 2, math.pi / 2),
    height=st.floats(0.05, 0.35),
)
def test_camera_looks_down_at_nominal_parameters(shared_fast_plant, reach, yaw, height):
    plant = shared_fast_plant
    plant.set_parameters(NOMINAL)
    p_WC = np.array([reach * math.cos(yaw), reach * math.sin(yaw), height])
    plant.set_joint_positions(inverse_camera_position(p_WC, NOMINAL))
    X_WC = plant.camera_pose()
    optical_axis = X_WC.rotation().matrix()[:, 2]
    tilt = math.degrees(math.acos(np.clip(-optical_axis[2], -1.0, 1.0)))
    assert tilt < 0.1
    # The closed-form inverse kinematics puts the camera where it was asked (metres).
    np.testing.assert_allclose(X_WC.translation(), p_WC, atol=1e-9)
    # Camera yaw follows theta1: image +x is the arm's right, image +y points to the base.
    image_x, image_y = X_WC.rotation().matrix()[:, 0], X_WC.rotation().matrix()[:, 1]
    np.testing.assert_allclose(image_x, [math.sin(yaw), -math.cos(yaw), 0.0], atol=1e-9)
    np.testing.assert_allclose(image_y, [-math.cos(yaw), -math.sin(yaw), 0.0], atol=1e-9)
