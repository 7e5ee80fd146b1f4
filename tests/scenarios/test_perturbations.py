"""Every perturbation changes PlantParameters by exactly the stated amount, and nothing at 0."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plants.parameters import NOMINAL, focal_length_for
from scenarios import (
    PERTURBATIONS,
    ActuatorGain,
    CameraRecalibration,
    JointOffset,
    LinkWear,
    SensorNoise,
    TargetSize,
)
from scenarios.perturbations import matrix_to_rpy, rpy_to_matrix
from tests.scenarios.scenario_strategies import perturbations

# One non-trivial instance of every perturbation, with the fields it must change.
EXAMPLES = {
    "link_wear": (LinkWear(forearm=1.05), {"forearm"}),
    "camera_recalibration": (
        CameraRecalibration(
            rotation_deg=(0.5, 0.0, 0.0),
            offset_mm=(5.0, 0.0, 0.0),
            focal_factor=1.1,
            principal_point_shift_px=(1.0, 0.0),
            resolution=(160, 160),
        ),
        {
            "camera_mount_rpy",
            "camera_mount_offset",
            "focal_length",
            "principal_point_shift",
            "image_width",
            "image_height",
        },
    ),
    "joint_offset": (JointOffset(theta2=2.0), {"encoder_offsets"}),
    "actuator_gain": (ActuatorGain(theta3=0.9), {"actuator_gain"}),
    "sensor_noise": (SensorNoise(pixel=0.5, encoder_deg=0.1), {"pixel_noise", "encoder_noise"}),
    "target_size": (TargetSize(radius_factor=1.5), {"target_radius"}),
}


def changed_fields(a, b) -> set[str]:
    return {f.name for f in dataclasses.fields(a) if getattr(a, f.name) != getattr(b, f.name)}


def test_every_perturbation_has_an_example():
    assert set(EXAMPLES) == set(PERTURBATIONS)


@pytest.mark.parametrize("kind", sorted(EXAMPLES))
def test_perturbation_changes_exactly_its_fields_and_nothing_at_zero(kind):
    perturbation, fields = EXAMPLES[kind]
    assert perturbation.apply(NOMINAL, 0.0) == NOMINAL
    perturbed = perturbation.apply(NOMINAL, 1.0).validate()
    assert changed_fields(perturbed, NOMINAL) == fields


@settings(max_examples=100, deadline=None)
@given(perturbation=perturbations)
def test_zero_magnitude_is_exactly_nominal(perturbation):
    assert perturbation.apply(NOMINAL, 0.0) == NOMINAL


@settings(max_examples=100, deadline=None)
@given(perturbation=perturbations, magnitude=st.floats(0.0, 1.0))
def test_applied_perturbation_gives_a_valid_plant(perturbation, magnitude):
    perturbation.apply(NOMINAL, magnitude).validate()


def test_link_wear_multiplies_the_lengths():
    worn = LinkWear(forearm=1.05, upper_arm=0.95).apply(NOMINAL, 1.0)
    assert worn.forearm == pytest.approx(0.42, abs=1e-15)
    assert worn.upper_arm == pytest.approx(0.38, abs=1e-15)
    assert worn.shoulder_height == NOMINAL.shoulder_height
    half = LinkWear(forearm=1.05).apply(NOMINAL, 0.5)
    assert half.forearm == pytest.approx(0.41, abs=1e-15)


def test_camera_recalibration_converts_degrees_and_millimetres():
    p = CameraRecalibration(
        rotation_deg=(1.0, -2.0, 0.5),
        offset_mm=(5.0, -3.0, 10.0),
        focal_factor=1.1,
        principal_point_shift_px=(1.5, -0.5),
    ).apply(NOMINAL, 1.0)
    assert p.camera_mount_rpy == (math.radians(1.0), math.radians(-2.0), math.radians(0.5))
    assert p.camera_mount_offset == pytest.approx((0.005, -0.003, 0.010), abs=1e-15)
    assert p.focal_length == pytest.approx(NOMINAL.focal_length * 1.1, rel=1e-15)
    assert p.principal_point_shift == (1.5, -0.5)
    assert (p.image_width, p.image_height) == (NOMINAL.image_width, NOMINAL.image_height)


def test_resolution_change_keeps_the_field_of_view():
    p = CameraRecalibration(resolution=(256, 192)).apply(NOMINAL, 1.0)
    assert (p.image_width, p.image_height) == (256, 192)
    assert p.focal_length == pytest.approx(focal_length_for(math.radians(60.0), 192), rel=1e-12)
    # A focal factor given together applies on top of the rescaled focal length.
    q = CameraRecalibration(resolution=(256, 256), focal_factor=0.9).apply(NOMINAL, 1.0)
    assert q.focal_length == pytest.approx(2 * NOMINAL.focal_length * 0.9, rel=1e-12)
    # Half way, sizes interpolate and round.
    h = CameraRecalibration(resolution=(160, 160)).apply(NOMINAL, 0.5)
    assert (h.image_width, h.image_height) == (144, 144)


def test_mount_rotations_compose_as_rotations():
    once = CameraRecalibration(rotation_deg=(3.0, 0.0, 0.0))
    twice = once.apply(once.apply(NOMINAL, 1.0), 1.0)
    assert twice.camera_mount_rpy == pytest.approx((math.radians(6.0), 0.0, 0.0), abs=1e-12)
    rpy = (0.1, -0.2, 0.3)
    assert matrix_to_rpy(rpy_to_matrix(rpy)) == pytest.approx(rpy, abs=1e-12)


def test_joint_offset_is_in_degrees_on_the_given_joint():
    p = JointOffset(theta2=2.0).apply(NOMINAL, 1.0)
    assert p.encoder_offsets[1] == math.radians(2.0)
    assert p.encoder_offsets[:1] + p.encoder_offsets[2:] == (0.0,) * 5
    assert JointOffset(theta3=-4.0).apply(NOMINAL, 0.5).encoder_offsets[2] == math.radians(-2.0)


def test_actuator_gain_and_target_size_are_factors():
    p = ActuatorGain(theta1=1.2, theta3=0.8).apply(NOMINAL, 1.0)
    assert p.actuator_gain == (1.2, 1.0, 0.8, 1.0, 1.0, 1.0)
    assert TargetSize(radius_factor=1.5).apply(NOMINAL, 1.0).target_radius == pytest.approx(0.03)


def test_sensor_noise_sets_standard_deviations_in_pixels_and_radians():
    p = SensorNoise(pixel=0.5, encoder_deg=0.1).apply(NOMINAL, 1.0)
    assert p.pixel_noise == 0.5
    assert p.encoder_noise == math.radians(0.1)


def test_perturbations_compose_in_order():
    p = LinkWear(forearm=1.1).apply(LinkWear(forearm=1.1).apply(NOMINAL, 1.0), 1.0)
    assert p.forearm == pytest.approx(0.4 * 1.1 * 1.1)
    q = JointOffset(theta2=1.0).apply(JointOffset(theta2=2.0).apply(NOMINAL, 1.0), 1.0)
    assert q.encoder_offsets[1] == pytest.approx(math.radians(3.0))
