"""``PlantParameters.validate`` predicts Drake exactly, and a failed change changes nothing.

The reference is Drake itself: with validation switched off, random valid-looking
parameters are applied to a real rendered plant and a frame is rendered; Drake accepts
them iff that raises nothing, and ``validate()`` must give the same verdict.
"""

from __future__ import annotations

import math
from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plants.oscar import OscarPlant
from plants.parameters import NOMINAL, PlantParameters
from scenarios.suite import SuiteError, load_suite_text


def _accepted_by_validate(params: PlantParameters) -> bool:
    try:
        params.validate()
    except ValueError:
        return False
    return True


def _accepted_by_drake(plant: OscarPlant, params: PlantParameters) -> bool:
    """Apply without validation and render; Drake raising anything is a rejection."""
    with mock.patch.object(PlantParameters, "validate", lambda self: self):
        try:
            plant.set_parameters(params)
            plant.observe()
        except (RuntimeError, ValueError):
            return False
    return True


def _state(plant: OscarPlant):
    """Everything a failed change must leave alone."""
    return (
        plant.params,
        plant.camera_pose().GetAsMatrix4().tobytes(),
        plant.observe(),
        plant.observe_fast(),
        plant.joint_positions().tobytes(),
    )


def _shift():
    """Shifts across the whole valid range and past it, boundaries included."""
    return st.one_of(
        st.floats(-40.0, 40.0),
        st.integers(-80, 80).map(lambda k: k / 2),  # hits centre = 0 and = size exactly
    )


@st.composite
def valid_looking_parameters(draw) -> PlantParameters:
    width, height = draw(st.integers(1, 96)), draw(st.integers(1, 96))
    return NOMINAL.replace(
        shoulder_height=draw(st.floats(0.3, 0.6)),
        upper_arm=draw(st.floats(0.3, 0.5)),
        forearm=draw(st.floats(0.3, 0.5)),
        wrist_to_camera=draw(st.floats(0.05, 0.2)),
        encoder_offsets=tuple(draw(st.lists(st.floats(-0.1, 0.1), min_size=6, max_size=6))),
        camera_mount_rpy=tuple(draw(st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3))),
        camera_mount_offset=tuple(draw(st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3))),
        focal_length=draw(st.floats(1.0, 500.0)),
        principal_point_shift=(draw(_shift()), draw(_shift())),
        image_width=width,
        image_height=height,
        target_radius=draw(st.floats(0.001, 0.1)),
    )


@settings(max_examples=150, deadline=None)
@given(params=valid_looking_parameters())
def test_validate_accepts_exactly_what_drake_accepts(shared_rendered_plant, params):
    plant = shared_rendered_plant
    plant.set_parameters(NOMINAL)
    try:
        assert _accepted_by_validate(params) == _accepted_by_drake(plant, params), params
    finally:
        plant.set_parameters(NOMINAL)


def test_a_principal_point_outside_the_image_is_rejected_naming_the_field(shared_fast_plant):
    params = NOMINAL.replace(image_width=8, image_height=8, principal_point_shift=(20.0, 0.0))
    with pytest.raises(ValueError, match="principal_point_shift"):
        params.validate()
    # The fast camera needs no Drake camera, yet it rejects the same plant.
    with pytest.raises(ValueError, match="principal_point_shift"):
        shared_fast_plant.set_parameters(params)
    assert shared_fast_plant.params == NOMINAL


def test_a_suite_whose_plant_drake_would_reject_fails_validation():
    text = """
name: bad-camera
trials: 10
seeds: 1
learners: [oracle]
scenarios:
  - name: tiny-sensor
    perturbations:
      - perturbation: {kind: camera_recalibration, resolution: [8, 8],
                       principal_point_shift_px: [20.0, 0.0]}
        schedule: {kind: step, at: 5}
"""
    with pytest.raises(SuiteError, match="principal_point_shift"):
        load_suite_text(text)


@pytest.mark.parametrize("mode", ["rendered", "fast"])
def test_a_change_drake_rejects_changes_nothing(shared_rendered_plant, shared_fast_plant, mode):
    """Links, mount, intrinsics and target all change in one call that Drake refuses."""
    plant = shared_rendered_plant if mode == "rendered" else shared_fast_plant
    start = NOMINAL.replace(forearm=0.41, target_radius=0.025)
    plant.set_parameters(start)
    plant.place_target([0.5, 0.0, 0.0005])
    plant.set_joint_positions(plant.pose_above([0.5, 0.0, 0.0], 0.2))
    before = _state(plant)
    bad = start.replace(
        upper_arm=0.45,
        camera_mount_offset=(0.05, 0.0, 0.0),
        focal_length=90.0,
        target_radius=0.03,
        encoder_offsets=(0.0, 0.02, 0.0, 0.0, 0.0, 0.0),
        principal_point_shift=(70.0, 0.0),  # centre at 133.5 px of a 128 px image
    )
    with pytest.raises(ValueError, match="principal_point_shift"):
        plant.set_parameters(bad)
    assert _state(plant) == before
    if mode == "rendered":
        # Past validation, Drake's own refusal is rolled back just the same.
        with mock.patch.object(PlantParameters, "validate", lambda self: self):
            with pytest.raises(ValueError, match="Drake rejects"):
                plant.set_parameters(bad)
        assert _state(plant) == before
    plant.set_parameters(NOMINAL)
    assert plant.params == NOMINAL and math.isfinite(plant.grasp_error())
    np.testing.assert_array_equal(plant.measured_joint_positions(), plant.joint_positions())
