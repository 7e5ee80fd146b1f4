"""The oracle controller: the lower bound on moves, from the true current plant.

It solves the inverse kinematics of the *true* plant (Newton's method on Drake's FK with
a finite-difference Jacobian, so every perturbation, including the wrist following the
measured angles, is accounted for) and commands the move that brings the camera to its
desired pose, divided by the true actuator gain. It satisfies the learner contract so the
reach loop treats it like any learner, but it reads ground truth: it is a reference, not
a learner.
"""

from __future__ import annotations

import numpy as np

from plants.oscar import OscarPlant

#: Finite-difference step for the Jacobian, radians.
JACOBIAN_STEP = 1e-6


def solve_camera_position(plant: OscarPlant, p_WC_desired, q_start, iterations: int = 12):
    """True theta1..theta3 (radians) putting the camera at ``p_WC_desired`` (metres).

    Leaves the plant at the solution; callers restore the pose they need.
    """
    q = np.array(q_start, dtype=float)
    for _ in range(iterations):
        plant.set_joint_positions(q)
        residual = np.asarray(p_WC_desired) - plant.camera_pose().translation()
        if np.linalg.norm(residual) < 1e-9:
            break
        jacobian = np.empty((3, 3))
        for k in range(3):
            dq = np.zeros(3)
            dq[k] = JACOBIAN_STEP
            plant.set_joint_positions(q + dq)
            jacobian[:, k] = plant.camera_pose().translation()
        plant.set_joint_positions(q)
        jacobian = (jacobian - plant.camera_pose().translation()[:, None]) / JACOBIAN_STEP
        q = q + np.linalg.lstsq(jacobian, residual, rcond=None)[0]
    return q


class Oracle:
    """Commands the exact move to the goal using the true plant (see the module docstring)."""

    def __init__(self, plant: OscarPlant) -> None:
        self.plant = plant

    def predict_one(self, x: np.ndarray) -> np.ndarray:
        plant = self.plant
        q_now = plant.joint_positions()[:3]
        q_goal = solve_camera_position(plant, plant.desired_camera_position(), q_now)
        plant.set_joint_positions(q_now)
        return (q_goal - q_now) / np.asarray(plant.params.actuator_gain[:3])

    def learn_one(self, x: np.ndarray, y: np.ndarray) -> None:
        """The oracle needs no learning."""

    def stats(self) -> dict[str, float]:
        return {"n_nodes": 0.0, "n_samples": 0.0, "memory_bytes": 0.0}
