"""Sample construction against an independent, slow 3-D reference on non-square images.

The reference does not use the closed form of ``testbed.samples``: it back-projects both
observations to points in 3-D (depth from the area, Z = k / sqrt(A) for the disc's
constant k = f r sqrt(pi)), puts camera j's goal point (on its optical axis at the goal
depth) into camera i's frame by the yaw turn of the image axes, and projects it again.
A 160 x 120 image makes the half width and the half height differ, so a filter that
tests y against the half width keeps samples the reference drops. The sensing-error bound
is recomputed as the sum of |finite-difference derivative| x the per-measurement bound.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from testbed.samples import (
    AREA_QUANTISATION,
    CENTROID_QUANTISATION,
    MAX_SAMPLE_AREA_ERROR,
    MAX_SAMPLE_ERROR,
    Pose,
    adjusted_observation,
    build_samples,
    sensing_error,
)

WIDTH, HEIGHT = 160, 120
FOCAL = 110.85  # pixels; any value: it cancels
RADIUS = 0.02  # metres; cancels too
GOAL_AREA = math.pi * (FOCAL * RADIUS / 0.10) ** 2


def _point_in_camera(x: float, y: float, area: float) -> np.ndarray:
    """The disc centre seen at pixel (x, y) with ``area`` pixels, in its camera's frame (m)."""
    depth = FOCAL * RADIUS * math.sqrt(math.pi / area)
    return depth * np.array([x / FOCAL, y / FOCAL, 1.0])


def _virtual_target(pose_i: Pose, pose_j: Pose, seen: np.ndarray) -> np.ndarray | None:
    """(x~, y~, A~) from the six measurements ``seen`` = (x_i, y_i, A_i, x_j, y_j, A_j)."""
    goal_depth = FOCAL * RADIUS * math.sqrt(math.pi / GOAL_AREA)
    # Camera j's image axes are camera i's turned by -dpsi about the optical axis.
    turn = -(pose_j.joints[0] - pose_i.joints[0])
    R_ij = np.array(
        [
            [math.cos(turn), -math.sin(turn), 0.0],
            [math.sin(turn), math.cos(turn), 0.0],
            [0.0, 0.0, 1.0],
        ]
    )
    target_i = _point_in_camera(*seen[:3])
    target_j = _point_in_camera(*seen[3:])
    virtual_i = target_i + R_ij @ (np.array([0.0, 0.0, goal_depth]) - target_j)
    if virtual_i[2] <= 0:
        return None
    return np.array(
        [
            FOCAL * virtual_i[0] / virtual_i[2],
            FOCAL * virtual_i[1] / virtual_i[2],
            math.pi * (FOCAL * RADIUS / virtual_i[2]) ** 2,
        ]
    )


def _error_bound(pose_i: Pose, pose_j: Pose, seen: np.ndarray, virtual: np.ndarray):
    """Sum over measurements of |d virtual / d measurement| x its quantisation bound."""
    bounds = []
    for area in (seen[2], seen[5]):
        area_bound = AREA_QUANTISATION * math.sqrt(math.sqrt(area / math.pi))
        bounds.extend([CENTROID_QUANTISATION, CENTROID_QUANTISATION, area_bound])
    total = np.zeros(3)
    for k, bound in enumerate(bounds):
        step = np.zeros(6)
        step[k] = 1e-6 * max(1.0, abs(seen[k]))
        derivative = (
            _virtual_target(pose_i, pose_j, seen + step)
            - _virtual_target(pose_i, pose_j, seen - step)
        ) / (2 * step[k])
        total += np.abs(derivative) * bound
    return max(total[0], total[1]), total[2] / virtual[2]


def _reference_samples(poses: list[Pose]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Every pair i < j, kept by the rules written out in full."""
    samples = []
    for i, pose_i in enumerate(poses):
        for pose_j in poses[i + 1 :]:
            if pose_i.segment != pose_j.segment:
                continue
            seen = np.array([pose_i.x, pose_i.y, pose_i.area, pose_j.x, pose_j.y, pose_j.area])
            virtual = _virtual_target(pose_i, pose_j, seen)
            if virtual is None or abs(virtual[0]) > WIDTH / 2 or abs(virtual[1]) > HEIGHT / 2:
                continue
            pixels, area = _error_bound(pose_i, pose_j, seen, virtual)
            if pixels > MAX_SAMPLE_ERROR or area > MAX_SAMPLE_AREA_ERROR:
                continue
            u = np.array([pose_i.joints[1], pose_i.joints[2], *virtual])
            samples.append((u, pose_j.commanded - pose_i.commanded))
    return samples


_pose = st.builds(
    lambda yaw, pitch, elbow, x, y, area, commanded, segment: Pose(
        np.array([yaw, pitch, elbow]), x, y, area, np.array(commanded), segment
    ),
    st.floats(-0.5, 0.5),
    st.floats(0.3, 1.8),
    st.floats(1.0, 2.5),
    st.floats(-WIDTH / 2, WIDTH / 2),
    st.floats(-HEIGHT / 2, HEIGHT / 2),
    st.floats(100.0, 6000.0),
    st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    st.integers(0, 1),
)

# The target 35 px below the centre at pose i and 35 px above it at pose j, same depth and
# yaw: the virtual target is 70 px below centre from pose i (|y~| = 70 > 60 = the half
# height, but < 80 = the half width): the reference drops it.
_TALL = [
    Pose(np.array([0.0, 1.0, 1.5]), 0.0, 35.0, GOAL_AREA, np.zeros(3)),
    Pose(np.array([0.0, 1.1, 1.4]), 0.0, -35.0, GOAL_AREA, np.array([0.0, 0.1, -0.1])),
]


@settings(max_examples=300, deadline=None)
@example(poses=_TALL)
@given(poses=st.lists(_pose, min_size=2, max_size=6))
def test_samples_equal_the_slow_reference_on_a_160_by_120_image(poses):
    fast = build_samples(poses, GOAL_AREA, WIDTH / 2, HEIGHT / 2, "all")
    slow = _reference_samples(poses)
    assert len(fast) == len(slow)
    for (u, command), (u_ref, command_ref) in zip(fast, slow, strict=True):
        np.testing.assert_allclose(u, u_ref, rtol=1e-9, atol=1e-7)
        np.testing.assert_array_equal(command, command_ref)


def test_a_virtual_target_beyond_the_half_height_but_within_the_half_width_is_dropped():
    assert _reference_samples(_TALL) == []
    assert build_samples(_TALL, GOAL_AREA, WIDTH / 2, HEIGHT / 2) == []


@settings(max_examples=200, deadline=None)
@given(pose_i=_pose, pose_j=_pose)
def test_the_sensing_error_bound_equals_the_finite_difference_propagation(pose_i, pose_j):
    seen = np.array([pose_i.x, pose_i.y, pose_i.area, pose_j.x, pose_j.y, pose_j.area])
    virtual = _virtual_target(pose_i, pose_j, seen)
    adjusted = adjusted_observation(pose_i, pose_j, GOAL_AREA)
    assert (virtual is None) == (adjusted is None)
    if virtual is None or virtual[2] > 1e7:  # a virtual target on the lens: ill-conditioned
        return
    pixels, area = sensing_error(pose_i, pose_j, GOAL_AREA, adjusted)
    reference_pixels, reference_area = _error_bound(pose_i, pose_j, seen, virtual)
    assert pixels == pytest.approx(reference_pixels, rel=1e-4, abs=1e-9)
    assert area == pytest.approx(reference_area, rel=1e-4, abs=1e-12)
