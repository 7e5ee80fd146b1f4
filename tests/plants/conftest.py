"""Shared plants and pose generators for the plant tests.

Plants are module-scoped (building one costs ~20 ms, a rendered one a little more) and
reset to nominal before each use by the ``*_plant`` fixtures.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from plants.kinematics import inverse_camera_position
from plants.model import TARGET_THICKNESS
from plants.oscar import OscarPlant
from plants.parameters import NOMINAL


def reset(plant: OscarPlant) -> OscarPlant:
    """Nominal parameters, the default target and pose."""
    plant.set_parameters(NOMINAL)
    target = np.array([0.5, 0.0, TARGET_THICKNESS])
    plant.place_target(target)
    plant.set_joint_positions(plant.pose_above(target, height=0.25))
    return plant


@pytest.fixture(scope="module")
def shared_fast_plant():
    return OscarPlant(camera="fast")


@pytest.fixture(scope="module")
def shared_rendered_plant():
    return OscarPlant(camera="rendered")


@pytest.fixture
def fast_plant(shared_fast_plant):
    return reset(shared_fast_plant)


@pytest.fixture
def rendered_plant(shared_rendered_plant):
    return reset(shared_rendered_plant)


def random_reach_pose(rng: np.random.Generator, heights=(0.10, 0.16), lateral=0.05):
    """A target in the reach space and a camera pose above a point near it.

    Returns:
        (p_WT, q): the target's top-face centre (metres) and theta1..theta3 (radians,
        nominal inverse kinematics) putting the camera ``heights`` (metres, range) above
        the table point up to ``lateral`` metres (each axis) away from the target.
    """
    radius = rng.uniform(0.35, 0.65)
    angle = rng.uniform(-math.pi / 4, math.pi / 4)
    p_WT = np.array([radius * math.cos(angle), radius * math.sin(angle), TARGET_THICKNESS])
    above = p_WT + np.array([*rng.uniform(-lateral, lateral, 2), 0.0])
    camera = above + np.array([0.0, 0.0, rng.uniform(*heights)])
    q = inverse_camera_position(camera, NOMINAL)
    return p_WT, q


@pytest.fixture
def reach_pose():
    """``random_reach_pose`` as a fixture (test modules do not import conftest)."""
    return random_reach_pose
