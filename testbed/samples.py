"""Training samples from the robot's own senses: input adjustment.

For two poses i, j of one trial (target visible at both), the command that took the arm
from i to j (the sum of the moves commanded in between) is exactly right for a *virtual*
target: the point camera j would see centred at the goal
area A*. With the camera looking down, yaw change dpsi = theta1_j - theta1_i and the
pinhole model, that virtual target as seen from camera i is (s = 1 / sqrt(A), a depth in
units in which the disc size cancels)::

    D    = s_i - s_j + s*                 (s* = 1 / sqrt(A*))
    x~_i = (x_i s_i - [R (x_j, y_j)]_x s_j) / D
    y~_i = (y_i s_i - [R (x_j, y_j)]_y s_j) / D
    A~_i = 1 / D^2

R is the rotation of camera j's image axes into camera i's: the cameras turn about the
world vertical by dpsi, which is a turn by -dpsi about their optical axes (they look down
the vertical), so R = R(-dpsi). tests/testbed/test_samples.py checks this against ground
truth. Under perturbations that tilt the camera the construction is approximate; that is
realistic, not a bug.

The output is the *command*, not the measured joint change: a robot knows what it
commanded, and a learner must learn what to command. Under an actuator gain the two differ
(executed = gain x command), and only the command makes a gain change learnable. A move that
ran into a joint limit was not executed as commanded, so pairs across one are dropped (the
poses carry a ``segment`` count of such moves).

Which pairs (i, j) are used is the ``pairs`` choice: "all" (every i < j), "consecutive"
(j = i + 1) or "to-last" (j = the last visible pose).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PAIR_CHOICES = ("all", "consecutive", "to-last")

#: A rendered disc's pixel count is within this x sqrt(radius in pixels) of its exact area
#: (at most 3.35 over 3,000 unclipped poses of 50-5,000 px: benchmarks/measure_camera.py).
AREA_QUANTISATION = 3.5

#: A rendered disc's centroid is within this many pixels (each axis) of the exact one
#: (at most 0.24 px over the same poses).
CENTROID_QUANTISATION = 0.25

#: Pairs whose virtual target the robot's own senses cannot place this well are dropped:
#: worst-case centroid error (pixels) and relative area error (``sensing_error``). The
#: bound is about 3x the errors seen (benchmarks/bench_samples.py, rendered camera: the
#: pairs kept are within 0.52 px and 5.0 % of the exact virtual target; without the bound
#: 154 px and 117 %). Mostly babbling pairs go: small moves far from the target.
MAX_SAMPLE_ERROR = 2.0
MAX_SAMPLE_AREA_ERROR = 0.1


@dataclass(frozen=True)
class Pose:
    """What the robot sensed at one pose, and what it had commanded to get there.

    Attributes:
        joints: measured theta1..theta3, radians.
        x: centroid, pixels right of the believed optical centre.
        y: centroid, pixels below it.
        area: target area, pixels.
        commanded: sum of the moves (theta1..theta3) commanded since the trial began,
            radians, after the task's step clipping; undo moves included.
        segment: how many commanded moves since the trial began ran into a joint limit
            (the command between poses of different segments is not what was executed).
    """

    joints: np.ndarray
    x: float
    y: float
    area: float
    commanded: np.ndarray
    segment: int = 0


def adjusted_observation(pose_i: Pose, pose_j: Pose, goal_area: float) -> np.ndarray | None:
    """(x~, y~, A~) of the virtual target of the move i -> j, seen from pose i.

    Returns None when the virtual target is not in front of the camera (D <= 0).
    """
    s_i, s_j = 1.0 / math.sqrt(pose_i.area), 1.0 / math.sqrt(pose_j.area)
    depth = s_i - s_j + 1.0 / math.sqrt(goal_area)
    if depth <= 0.0:
        return None
    turn = -(pose_j.joints[0] - pose_i.joints[0])
    cos_turn, sin_turn = math.cos(turn), math.sin(turn)
    x_j = cos_turn * pose_j.x - sin_turn * pose_j.y
    y_j = sin_turn * pose_j.x + cos_turn * pose_j.y
    return np.array(
        [
            (pose_i.x * s_i - x_j * s_j) / depth,
            (pose_i.y * s_i - y_j * s_j) / depth,
            1.0 / depth**2,
        ]
    )


def sensing_error(pose_i: Pose, pose_j: Pose, goal_area: float, adjusted: np.ndarray):
    """Worst-case error of (x~, y~) in pixels and of A~ (relative) from pixel quantisation.

    First order in the per-pose errors: an area off by up to ``AREA_QUANTISATION`` x
    sqrt(r) pixels (r = the disc's radius in pixels) and a centroid off by up to
    ``CENTROID_QUANTISATION`` pixels per axis, both propagated through the formulas of the
    module docstring (the sum of |partial derivative| x bound over the six measurements).
    """
    s_i, s_j = 1.0 / math.sqrt(pose_i.area), 1.0 / math.sqrt(pose_j.area)
    depth = s_i - s_j + 1.0 / math.sqrt(goal_area)
    # s = A^(-1/2), so |ds| = s |dA| / (2 A).
    ds_i = s_i * _area_bound(pose_i.area) / (2.0 * pose_i.area)
    ds_j = s_j * _area_bound(pose_j.area) / (2.0 * pose_j.area)
    turn = -(pose_j.joints[0] - pose_i.joints[0])
    cos_turn, sin_turn = math.cos(turn), math.sin(turn)
    x_j = cos_turn * pose_j.x - sin_turn * pose_j.y
    y_j = sin_turn * pose_j.x + cos_turn * pose_j.y
    rotated = abs(cos_turn) + abs(sin_turn)  # a per-axis error of pose j, turned
    centroid = (s_i + s_j * rotated) * CENTROID_QUANTISATION
    error_x = ds_i * abs(adjusted[0] - pose_i.x) + ds_j * abs(adjusted[0] - x_j) + centroid
    error_y = ds_i * abs(adjusted[1] - pose_i.y) + ds_j * abs(adjusted[1] - y_j) + centroid
    return max(error_x, error_y) / depth, 2.0 * (ds_i + ds_j) / depth


def _area_bound(area: float) -> float:
    """Largest pixel-count error of a rendered disc of ``area`` pixels, pixels."""
    return AREA_QUANTISATION * math.sqrt(math.sqrt(area / math.pi))


def pair_indices(count: int, pairs: str) -> list[tuple[int, int]]:
    """Index pairs (i, j), i < j, among ``count`` visible poses, per the ``pairs`` choice."""
    if pairs == "all":
        return [(i, j) for i in range(count) for j in range(i + 1, count)]
    if pairs == "consecutive":
        return [(i, i + 1) for i in range(count - 1)]
    if pairs == "to-last":
        return [(i, count - 1) for i in range(count - 1)]
    raise ValueError(f"pairs must be one of {PAIR_CHOICES}, got {pairs!r}")


def build_samples(
    poses: list[Pose],
    goal_area: float,
    half_width: float,
    half_height: float,
    pairs: str = "all",
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Samples (u, command) from the visible poses of one trial.

    u = (theta2_i, theta3_i, x~_i, y~_i, A~_i) and command = commanded_j - commanded_i
    (theta1..3). Pairs across a move that hit a joint limit, pairs whose virtual target
    is behind the camera or outside the image (beyond ``half_width`` / ``half_height``
    pixels from the centre), and pairs whose virtual target pixel quantisation could put
    more than ``MAX_SAMPLE_ERROR`` px or ``MAX_SAMPLE_AREA_ERROR`` off
    (``sensing_error``) are discarded.
    """
    samples = []
    for i, j in pair_indices(len(poses), pairs):
        if poses[i].segment != poses[j].segment:
            continue
        adjusted = adjusted_observation(poses[i], poses[j], goal_area)
        if adjusted is None or abs(adjusted[0]) > half_width or abs(adjusted[1]) > half_height:
            continue
        pixels, area = sensing_error(poses[i], poses[j], goal_area, adjusted)
        if pixels > MAX_SAMPLE_ERROR or area > MAX_SAMPLE_AREA_ERROR:
            continue
        u = np.concatenate([poses[i].joints[1:3], adjusted])
        samples.append((u, poses[j].commanded - poses[i].commanded))
    return samples
