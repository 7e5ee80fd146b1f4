"""Run-time parameters: each one changes what it should, nominal restores, bad ones raise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plants.model import TARGET_THICKNESS
from plants.oscar import OscarPlant
from plants.parameters import NOMINAL, PlantParameters

HEIGHT = 0.15  # camera above the target's top face, metres
TARGET = np.array([0.5, 0.1, TARGET_THICKNESS])


def rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def above_target(plant: OscarPlant) -> np.ndarray:
    """Camera HEIGHT above TARGET (nominal IK); returns theta1..theta3, radians."""
    plant.place_target(TARGET)
    q = plant.pose_above(TARGET, HEIGHT)
    plant.set_joint_positions(q)
    return q


def pose_change(plant: OscarPlant, params: PlantParameters):
    """(camera displacement in world, metres; R_WC before; R_WC after) when applying params."""
    before = plant.camera_pose()
    plant.set_parameters(params)
    after = plant.camera_pose()
    return (
        after.translation() - before.translation(),
        before.rotation().matrix(),
        (after.rotation().matrix()),
    )


@pytest.mark.parametrize(
    ("field", "direction"),
    [
        # Each link-length change moves the camera along that link, in world.
        ("forearm", lambda t1, t2, t3: rot_z(t1) @ rot_y(t2 + t3) @ [0.0, 0.0, 1.0]),
        ("upper_arm", lambda t1, t2, t3: rot_z(t1) @ rot_y(t2) @ [0.0, 0.0, 1.0]),
        ("shoulder_height", lambda t1, t2, t3: np.array([0.0, 0.0, 1.0])),
        # A longer wrist pushes the (downward) camera further down.
        ("wrist_to_camera", lambda t1, t2, t3: np.array([0.0, 0.0, -1.0])),
    ],
)
def test_longer_link_moves_the_camera_by_the_expected_vector(fast_plant, field, direction):
    q = above_target(fast_plant)
    delta = 0.03  # metres
    params = NOMINAL.replace(**{field: getattr(NOMINAL, field) + delta})
    displacement, rotation_before, rotation_after = pose_change(fast_plant, params)
    np.testing.assert_allclose(displacement, delta * direction(*q), atol=1e-12)
    np.testing.assert_allclose(rotation_after, rotation_before, atol=1e-12)


def test_mount_offset_moves_the_camera_in_its_own_frame(fast_plant):
    above_target(fast_plant)
    offset = np.array([0.01, -0.02, 0.005])
    displacement, rotation, _ = pose_change(
        fast_plant, NOMINAL.replace(camera_mount_offset=tuple(offset))
    )
    np.testing.assert_allclose(displacement, rotation @ offset, atol=1e-12)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_mount_rotation_turns_the_camera_about_its_own_axis(fast_plant, axis):
    above_target(fast_plant)
    angle = 0.07
    rpy = [0.0, 0.0, 0.0]
    rpy[axis] = angle
    displacement, before, after = pose_change(fast_plant, NOMINAL.replace(camera_mount_rpy=rpy))
    np.testing.assert_allclose(displacement, 0.0, atol=1e-12)
    relative = before.T @ after  # the rotation in the camera's own frame
    np.testing.assert_allclose(relative[axis, axis], 1.0, atol=1e-12)
    assert math.acos((np.trace(relative) - 1) / 2) == pytest.approx(angle, abs=1e-9)


@pytest.mark.parametrize("joint", [1, 2, 4])  # theta2, theta3, theta5 (the pitch joints)
@pytest.mark.parametrize("offset", [0.05, -0.03])
def test_pitch_encoder_offset_tilts_the_camera_by_that_angle(
    fast_plant, rendered_plant, joint, offset
):
    offsets = [0.0] * 6
    offsets[joint] = offset
    params = NOMINAL.replace(encoder_offsets=offsets)
    q = above_target(fast_plant)
    _, before, after = pose_change(fast_plant, params)
    tilt = math.acos(np.clip(before[:, 2] @ after[:, 2], -1, 1))
    assert tilt == pytest.approx(abs(offset), abs=1e-9)
    # About the pitch axis (turret y): the optical axis leans out, away from the base, by
    # the offset (the wrist, believing the arm pitched further, under-compensates).
    pitch_axis = rot_z(q[0]) @ [0.0, 1.0, 0.0]
    np.testing.assert_allclose(
        after, rot_z(q[0]) @ rot_y(-offset) @ rot_z(-q[0]) @ before, atol=1e-12
    )
    assert abs(after[:, 2] @ pitch_axis) < 1e-12
    # The camera pivots about the wrist axis, wrist_to_camera above it, so a target on the
    # old optical axis appears along image y at f (h + w) sin d / ((h + w) cos d - w).
    h, w, f = HEIGHT, NOMINAL.wrist_to_camera, NOMINAL.focal_length
    expected_y = f * (h + w) * math.sin(offset) / ((h + w) * math.cos(offset) - w)
    above_target(rendered_plant)
    rendered_plant.set_parameters(params)
    for observation in (rendered_plant.observe(), fast_plant.observe()):
        assert observation.y == pytest.approx(expected_y, abs=0.3)
        assert abs(observation.x) < 0.3


def test_roll_encoder_offsets_turn_the_image_and_base_offset_moves_nothing(fast_plant):
    above_target(fast_plant)
    displacement, before, after = pose_change(
        fast_plant, NOMINAL.replace(encoder_offsets=(0.2, 0.0, 0.0, 0.0, 0.0, 0.0))
    )
    # theta1's offset only changes what the encoder reads (the wrist does not use it).
    np.testing.assert_allclose(displacement, 0.0, atol=1e-12)
    np.testing.assert_allclose(after, before, atol=1e-12)
    np.testing.assert_allclose(
        fast_plant.measured_joint_positions() - fast_plant.joint_positions(),
        [0.2, 0, 0, 0, 0, 0],
        atol=1e-15,
    )
    # theta6 (flange roll, about the optical axis) turns the image about its centre. (A
    # theta4 offset rolls about the oblique forearm and tilts too: test_kinematics.py.)
    fast_plant.set_parameters(NOMINAL)
    _, before, after = pose_change(
        fast_plant, NOMINAL.replace(encoder_offsets=(0.0, 0.0, 0.0, 0.0, 0.0, 0.1))
    )
    np.testing.assert_allclose(after[:, 2], before[:, 2], atol=1e-12)  # still down
    image_turn = math.atan2(before[:, 1] @ after[:, 0], before[:, 0] @ after[:, 0])
    assert image_turn == pytest.approx(-0.1, abs=1e-9)


@pytest.mark.parametrize("ratio", [0.8, 1.3])
def test_longer_focal_length_grows_area_by_the_square_of_the_ratio(
    rendered_plant, fast_plant, ratio
):
    for plant in (rendered_plant, fast_plant):
        above_target(plant)
        plant.place_target(
            TARGET + np.array([0.01, 0.005, 0.0])
        )  # off-centre: the centroid scales too
    before = [plant.observe() for plant in (rendered_plant, fast_plant)]
    params = NOMINAL.replace(focal_length=NOMINAL.focal_length * ratio)
    for plant in (rendered_plant, fast_plant):
        plant.set_parameters(params)
    after = [plant.observe() for plant in (rendered_plant, fast_plant)]
    fast_before, fast_after = before[1], after[1]
    assert fast_after.area == pytest.approx(fast_before.area * ratio**2, rel=1e-9)
    assert fast_after.x == pytest.approx(fast_before.x * ratio, rel=1e-9)
    rendered_before, rendered_after = before[0], after[0]
    assert rendered_after.area / rendered_before.area == pytest.approx(ratio**2, rel=0.03)
    assert rendered_after.x == pytest.approx(rendered_before.x * ratio, abs=0.5)
    assert rendered_after.y == pytest.approx(rendered_before.y * ratio, abs=0.5)


def test_principal_point_shift_moves_the_observation_by_the_shift(rendered_plant, fast_plant):
    shift = (3.5, -2.25)
    for plant in (rendered_plant, fast_plant):
        above_target(plant)
    before = [plant.observe() for plant in (rendered_plant, fast_plant)]
    for plant in (rendered_plant, fast_plant):
        plant.set_parameters(NOMINAL.replace(principal_point_shift=shift))
    after = [plant.observe() for plant in (rendered_plant, fast_plant)]
    tolerances = (0.3, 1e-9)  # rendered (pixel quantisation), analytic
    for old, new, tolerance in zip(before, after, tolerances, strict=True):
        assert new.x - old.x == pytest.approx(shift[0], abs=tolerance)
        assert new.y - old.y == pytest.approx(shift[1], abs=tolerance)


def test_target_radius_scales_the_area(rendered_plant, fast_plant):
    ratio = 1.5
    for plant in (rendered_plant, fast_plant):
        above_target(plant)
    before = [plant.observe().area for plant in (rendered_plant, fast_plant)]
    for plant in (rendered_plant, fast_plant):
        plant.set_parameters(NOMINAL.replace(target_radius=NOMINAL.target_radius * ratio))
    after = [plant.observe().area for plant in (rendered_plant, fast_plant)]
    assert after[1] / before[1] == pytest.approx(ratio**2, rel=1e-9)
    assert after[0] / before[0] == pytest.approx(ratio**2, rel=0.03)


def test_image_size_changes_the_image_not_the_pixel_scale(rendered_plant):
    above_target(rendered_plant)
    before = rendered_plant.observe()
    rendered_plant.set_parameters(NOMINAL.replace(image_width=200, image_height=160))
    assert rendered_plant.label_image().shape == (160, 200)
    assert rendered_plant.wrist_image().shape == (160, 200, 4)
    after = rendered_plant.observe()
    # Same focal length: same disc size (pixels), same position relative to the centre.
    assert after.area == pytest.approx(before.area, rel=0.03)
    assert after.x == pytest.approx(before.x, abs=0.5) and after.y == pytest.approx(
        before.y, abs=0.5
    )


def test_actuator_gain_scales_the_executed_move(fast_plant):
    gain = (0.8, 1.25, 0.5, 1.0, 1.0, 1.0)
    fast_plant.set_parameters(NOMINAL.replace(actuator_gain=gain))
    q = above_target(fast_plant)
    command = np.array([0.05, -0.04, 0.03])
    executed = fast_plant.move(command)
    np.testing.assert_allclose(executed, np.array(gain[:3]) * command, atol=1e-15)
    np.testing.assert_allclose(fast_plant.joint_positions()[:3], q + executed, atol=1e-15)


PERTURBED = NOMINAL.replace(
    shoulder_height=0.47,
    upper_arm=0.41,
    forearm=0.38,
    wrist_to_camera=0.11,
    encoder_offsets=(0.02, -0.03, 0.01, 0.05, 0.02, -0.04),
    actuator_gain=(0.9, 1.1, 1.0, 1.0, 1.0, 1.0),
    camera_mount_rpy=(0.02, -0.03, 0.2),
    camera_mount_offset=(0.004, 0.0, -0.003),
    focal_length=NOMINAL.focal_length * 1.1,
    principal_point_shift=(2.0, 1.0),
    image_width=96,
    image_height=112,
    target_radius=0.025,
)


def test_nominal_parameters_restore_bit_identical_observations(rendered_plant, fast_plant):
    for plant in (rendered_plant, fast_plant):
        above_target(plant)
        plant.place_target(TARGET + np.array([0.012, -0.007, 0.0]))
    labels = rendered_plant.label_image()
    before = [plant.observe() for plant in (rendered_plant, fast_plant)]
    poses = [plant.camera_pose().GetAsMatrix4() for plant in (rendered_plant, fast_plant)]
    for plant, observation in zip((rendered_plant, fast_plant), before, strict=True):
        plant.set_parameters(PERTURBED)
        assert plant.observe() != observation
        plant.set_parameters(NOMINAL)
    np.testing.assert_array_equal(rendered_plant.label_image(), labels)
    assert [plant.observe() for plant in (rendered_plant, fast_plant)] == before
    for plant, pose in zip((rendered_plant, fast_plant), poses, strict=True):
        np.testing.assert_array_equal(plant.camera_pose().GetAsMatrix4(), pose)
    # A freshly built plant in the same state sees exactly the same.
    fresh = OscarPlant(camera="rendered")
    fresh.place_target(rendered_plant.target_position)
    fresh.set_joint_positions(rendered_plant.joint_positions()[:3])
    np.testing.assert_array_equal(fresh.label_image(), labels)
    assert fresh.observe() == before[0]


CHANGED_FIELDS = sorted(k for k, v in PERTURBED.to_dict().items() if v != NOMINAL.to_dict()[k])


@pytest.mark.parametrize("field", CHANGED_FIELDS)
def test_any_single_change_shows_and_is_undone_by_nominal(rendered_plant, field):
    plant = rendered_plant
    above_target(plant)
    labels, observation = plant.label_image(), plant.observe()
    plant.set_parameters(NOMINAL.replace(**{field: getattr(PERTURBED, field)}))
    if field != "actuator_gain":  # the gain acts on moves only
        # The change reached the renderer alone (no other field changed with it).
        changed = plant.label_image()
        assert changed.shape != labels.shape or not np.array_equal(changed, labels)
        if field not in ("image_width", "image_height"):  # a crop by whole pixels
            assert plant.observe() != observation
    plant.set_parameters(NOMINAL)
    np.testing.assert_array_equal(plant.label_image(), labels)
    assert plant.observe() == observation


NAN = float("nan")
INVALID = [
    ("shoulder_height", -0.45),
    ("upper_arm", -0.1),
    ("forearm", 0.0),
    ("forearm", NAN),
    ("wrist_to_camera", math.inf),
    ("focal_length", NAN),
    ("focal_length", -100.0),
    ("target_radius", 0.0),
    ("image_width", 0),
    ("image_height", 0),
    ("image_width", 64.5),
    ("pixel_noise", -1.0),
    ("encoder_noise", NAN),
    ("encoder_offsets", (0.0, NAN, 0.0, 0.0, 0.0, 0.0)),
    ("encoder_offsets", (0.0, 0.0)),
    ("actuator_gain", (1.0, 0.0, 1.0, 1.0, 1.0, 1.0)),
    ("camera_mount_rpy", (NAN, 0.0, 0.0)),
    ("camera_mount_offset", (0.0, 0.0, math.inf)),
    ("principal_point_shift", (NAN, 0.0)),
]


@pytest.mark.parametrize(("field", "value"), INVALID, ids=[f"{f}={v}" for f, v in INVALID])
def test_invalid_parameters_raise_value_error_naming_the_field(fast_plant, field, value):
    params = NOMINAL.replace(**{field: value})
    with pytest.raises(ValueError, match=field):
        params.validate()
    above_target(fast_plant)
    pose = fast_plant.camera_pose().GetAsMatrix4()
    with pytest.raises(ValueError, match=field):
        fast_plant.set_parameters(params)
    # The plant is left as it was.
    assert fast_plant.params == NOMINAL
    np.testing.assert_array_equal(fast_plant.camera_pose().GetAsMatrix4(), pose)
    with pytest.raises(ValueError, match=field):
        OscarPlant(camera="fast", params=params)


def test_to_dict_round_trips_and_unknown_keys_raise():
    assert PlantParameters.from_dict(PERTURBED.to_dict()) == PERTURBED
    with pytest.raises(ValueError, match="bogus"):
        PlantParameters.from_dict({**NOMINAL.to_dict(), "bogus": 1.0})
