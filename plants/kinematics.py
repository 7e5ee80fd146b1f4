"""Closed-form kinematics of the arm with the camera looking down (nominal mount).

Used to choose start poses and by tests; the ground truth is always Drake's FK.
"""

from __future__ import annotations

import math

import numpy as np

from plants.parameters import PlantParameters


def inverse_camera_position(p_WC, params: PlantParameters) -> np.ndarray:
    """theta1..theta3 (radians, elbow up) that put the downward camera at ``p_WC`` (metres).

    Raises:
        ValueError: when the point is out of the arm's reach.
    """
    x, y, z = (float(v) for v in p_WC)
    theta1 = math.atan2(y, x)
    reach = math.hypot(x, y)
    # The wrist sits wrist_to_camera straight above the camera.
    dz = z + params.wrist_to_camera - params.shoulder_height
    l1, l2 = params.upper_arm, params.forearm
    cos_elbow = (reach**2 + dz**2 - l1**2 - l2**2) / (2 * l1 * l2)
    if not -1.0 <= cos_elbow <= 1.0:
        raise ValueError(f"camera position {p_WC} is out of reach")
    theta3 = math.acos(cos_elbow)
    theta2 = math.atan2(reach, dz) - math.atan2(l2 * math.sin(theta3), l1 + l2 * math.cos(theta3))
    return np.array([theta1, theta2, theta3])
