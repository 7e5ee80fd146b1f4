"""Each perturbation, applied to the Drake plant, changes FK or the observation by the
expected amount, and at magnitude 0 changes nothing (no perturbation is silently dropped)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("plants.oscar")

from plants import OscarPlant
from plants.parameters import NOMINAL
from scenarios import (
    ActuatorGain,
    CameraRecalibration,
    JointOffset,
    LinkWear,
    SensorNoise,
    TargetSize,
)

TARGET = np.array([0.5, 0.1, 0.0])
# The camera 0.25 m above a point 3 cm beside the target: the disc is seen off-centre.
ABOVE = TARGET + np.array([0.03, -0.02, 0.0])


@pytest.fixture(scope="module")
def plant():
    return OscarPlant(camera="fast")


def state(plant, parameters, q=None):
    """(camera position, camera rotation, observation, measured joints) under ``parameters``."""
    plant.set_parameters(parameters)
    plant.place_target(TARGET)
    plant.set_joint_positions(plant.pose_above(ABOVE, height=0.25) if q is None else q)
    X_WC = plant.camera_pose()
    return (
        X_WC.translation(),
        X_WC.rotation().matrix(),
        plant.observe(),
        plant.measured_joint_positions(),
    )


ALL = [
    LinkWear(forearm=1.05, upper_arm=0.97, shoulder_height=1.02, wrist_to_camera=1.1),
    CameraRecalibration(
        rotation_deg=(1.0, 0.5, 2.0),
        offset_mm=(5.0, -3.0, 2.0),
        focal_factor=1.1,
        principal_point_shift_px=(1.0, 0.5),
        resolution=(160, 160),
    ),
    JointOffset(theta1=1.0, theta2=2.0, theta3=-1.0),
    ActuatorGain(theta1=0.9, theta2=1.1, theta3=0.8),
    SensorNoise(pixel=0.5, encoder_deg=0.1),
    TargetSize(radius_factor=1.3),
]


@pytest.mark.parametrize("perturbation", ALL, ids=lambda p: p.kind)
def test_zero_magnitude_changes_nothing_in_the_plant(plant, perturbation):
    p0, R0, obs0, m0 = state(plant, NOMINAL)
    p1, R1, obs1, m1 = state(plant, perturbation.apply(NOMINAL, 0.0))
    assert np.array_equal(p0, p1) and np.array_equal(R0, R1) and np.array_equal(m0, m1)
    assert obs0 == obs1
    assert plant.move([0.01, 0.01, 0.01]).tolist() == pytest.approx([0.01] * 3, abs=1e-15)


@pytest.mark.parametrize(
    ("link", "direction"),
    [
        ("shoulder_height", "up"),
        ("wrist_to_camera", "down"),
        ("upper_arm", None),
        ("forearm", None),
    ],
)
def test_link_wear_moves_the_camera_by_the_length_change(plant, link, direction):
    p0, R0, _, _ = state(plant, NOMINAL)
    worn = LinkWear(**{link: 1.05}).apply(NOMINAL, 1.0)
    p1, R1, _, _ = state(plant, worn)
    change = 0.05 * getattr(NOMINAL, link)  # metres
    assert np.linalg.norm(p1 - p0) == pytest.approx(change, rel=1e-9)
    if direction is not None:
        expected = np.array([0.0, 0.0, change if direction == "up" else -change])
        np.testing.assert_allclose(p1 - p0, expected, atol=1e-12)
    np.testing.assert_allclose(R1, R0, atol=1e-12)  # the camera still looks straight down


def test_mount_offset_moves_the_camera_in_its_own_frame(plant):
    p0, R0, _, _ = state(plant, NOMINAL)
    p1, _, _, _ = state(plant, CameraRecalibration(offset_mm=(5.0, -3.0, 2.0)).apply(NOMINAL, 1.0))
    np.testing.assert_allclose(p1 - p0, R0 @ np.array([0.005, -0.003, 0.002]), atol=1e-12)


def rotation_angle(R_a, R_b) -> float:
    return math.acos(np.clip((np.trace(R_a.T @ R_b) - 1) / 2, -1.0, 1.0))


def test_mount_rotation_turns_the_camera_by_the_angle(plant):
    _, R0, obs0, _ = state(plant, NOMINAL)
    _, R1, obs1, _ = state(
        plant, CameraRecalibration(rotation_deg=(1.0, 0.0, 0.0)).apply(NOMINAL, 1.0)
    )
    assert rotation_angle(R0, R1) == pytest.approx(math.radians(1.0), rel=1e-9)
    # Rolling about the camera x axis moves the image vertically by about f tan(1 deg).
    expected = NOMINAL.focal_length * math.tan(math.radians(1.0))
    assert abs(obs1.y - obs0.y) == pytest.approx(expected, rel=0.1)
    assert abs(obs1.x - obs0.x) < 0.2 * expected


def test_focal_length_scales_the_image(plant):
    _, _, obs0, _ = state(plant, NOMINAL)
    _, _, obs1, _ = state(plant, CameraRecalibration(focal_factor=1.1).apply(NOMINAL, 1.0))
    assert (obs1.x, obs1.y) == pytest.approx((1.1 * obs0.x, 1.1 * obs0.y), rel=1e-6)
    assert obs1.area == pytest.approx(1.21 * obs0.area, rel=1e-6)


def test_resolution_keeps_the_field_of_view(plant):
    _, _, obs0, _ = state(plant, NOMINAL)
    _, _, obs1, _ = state(plant, CameraRecalibration(resolution=(256, 256)).apply(NOMINAL, 1.0))
    assert (obs1.x, obs1.y) == pytest.approx((2 * obs0.x, 2 * obs0.y), rel=1e-6)
    assert obs1.area == pytest.approx(4 * obs0.area, rel=1e-6)


def test_principal_point_shift_moves_the_centroid_by_the_pixels(plant):
    _, _, obs0, _ = state(plant, NOMINAL)
    shifted = CameraRecalibration(principal_point_shift_px=(1.5, -0.5)).apply(NOMINAL, 1.0)
    _, _, obs1, _ = state(plant, shifted)
    assert (obs1.x - obs0.x, obs1.y - obs0.y) == pytest.approx((1.5, -0.5), abs=1e-9)
    assert obs1.area == pytest.approx(obs0.area, rel=1e-9)


def test_joint_offset_shifts_the_encoders_and_tilts_the_camera(plant):
    q = plant.pose_above(ABOVE, height=0.25)
    _, R0, _, m0 = state(plant, NOMINAL, q)
    _, R1, _, m1 = state(plant, JointOffset(theta1=3.0, theta2=2.0).apply(NOMINAL, 1.0), q)
    np.testing.assert_allclose(m1[:3] - m0[:3], np.radians([3.0, 2.0, 0.0]), atol=1e-15)
    # The wrist follows the measured theta2 + theta3, so the camera tilts by their offset.
    assert rotation_angle(R0, R1) == pytest.approx(math.radians(2.0), rel=1e-6)
    # Opposite offsets on theta2 and theta3 cancel in the wrist: no tilt.
    _, R2, _, _ = state(plant, JointOffset(theta2=2.0, theta3=-2.0).apply(NOMINAL, 1.0), q)
    assert rotation_angle(R0, R2) == pytest.approx(0.0, abs=1e-7)  # acos near 1: ~1e-8 noise


def test_actuator_gain_scales_the_executed_move(plant):
    state(plant, ActuatorGain(theta1=0.9, theta2=1.1, theta3=0.8).apply(NOMINAL, 1.0))
    executed = plant.move([0.02, 0.02, 0.02])
    np.testing.assert_allclose(executed, [0.018, 0.022, 0.016], atol=1e-12)


def test_target_size_scales_the_area(plant):
    _, _, obs0, _ = state(plant, NOMINAL)
    _, _, obs1, _ = state(plant, TargetSize(radius_factor=1.3).apply(NOMINAL, 1.0))
    assert obs1.area == pytest.approx(1.69 * obs0.area, rel=1e-6)
    assert (obs1.x, obs1.y) == pytest.approx((obs0.x, obs0.y), abs=1e-6)


def test_sensor_noise_reaches_the_plant_parameters(plant):
    # The reach loop draws the noise from its own generator; the plant carries the sizes.
    plant.set_parameters(SensorNoise(pixel=0.5, encoder_deg=0.1).apply(NOMINAL, 1.0))
    assert plant.params.pixel_noise == 0.5
    assert plant.params.encoder_noise == math.radians(0.1)


def test_rendered_camera_agrees_on_a_focal_change():
    rendered = OscarPlant(camera="rendered")
    _, _, obs0, _ = state(rendered, NOMINAL)
    _, _, obs1, _ = state(rendered, CameraRecalibration(focal_factor=1.1).apply(NOMINAL, 1.0))
    assert obs1.area == pytest.approx(1.21 * obs0.area, rel=0.05)
    assert (obs1.x, obs1.y) == pytest.approx((1.1 * obs0.x, 1.1 * obs0.y), abs=0.5)
