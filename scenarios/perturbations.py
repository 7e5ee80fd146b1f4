"""Perturbations: named, parameterised changes of the true plant (``PlantParameters``).

Each perturbation is written in user units (degrees, millimetres, factors) and applied at a
magnitude from its schedule: magnitude 0 changes nothing, 1 is the change as written, and
values in between interpolate linearly (factors as ``1 + m (factor - 1)``, offsets as
``m x offset``). Perturbations compose in the order listed in the scenario, each acting on
the result of the previous ones (factors multiply, offsets add).

What the robot *believes* stays nominal; a perturbation changes the truth under it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from plants.parameters import NUM_JOINTS, PlantParameters
from scenarios.schema import Range, param

LENGTH_FACTOR = Range(0.5, 1.5)
SMALL_ANGLE_DEG = Range(-30.0, 30.0)
GAIN = Range(0.2, 5.0)


def _scaled(factor: float, magnitude: float) -> float:
    """The factor at ``magnitude``: 1 at 0, ``factor`` at 1, linear in between."""
    return 1.0 + magnitude * (factor - 1.0)


class Perturbation:
    """Base of all perturbations (see the module docstring)."""

    kind: ClassVar[str]

    def apply(self, parameters: PlantParameters, magnitude: float) -> PlantParameters:
        """``parameters`` changed by this perturbation at ``magnitude`` (unitless)."""
        raise NotImplementedError


@dataclass(frozen=True)
class LinkWear(Perturbation):
    """Link lengths change: a length factor per link (1.05 = 5 % longer)."""

    kind: ClassVar[str] = "link_wear"
    shoulder_height: float = param(
        1.0, doc="base to shoulder axis length factor", unit="factor", allowed=LENGTH_FACTOR
    )
    upper_arm: float = param(
        1.0, doc="shoulder to elbow length factor", unit="factor", allowed=LENGTH_FACTOR
    )
    forearm: float = param(
        1.0, doc="elbow to wrist length factor", unit="factor", allowed=LENGTH_FACTOR
    )
    wrist_to_camera: float = param(
        1.0, doc="wrist pitch axis to camera length factor", unit="factor", allowed=LENGTH_FACTOR
    )

    def apply(self, parameters, magnitude):
        links = ("shoulder_height", "upper_arm", "forearm", "wrist_to_camera")
        return parameters.replace(
            **{
                link: getattr(parameters, link) * _scaled(getattr(self, link), magnitude)
                for link in links
            }
        )


def rpy_to_matrix(rpy) -> np.ndarray:
    """Rotation matrix of roll-pitch-yaw (radians), Drake's convention Rz(y) Ry(p) Rx(r)."""
    roll, pitch, yaw = rpy
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rpy(matrix: np.ndarray) -> tuple[float, float, float]:
    """Inverse of ``rpy_to_matrix`` for |pitch| < 90 degrees (radians)."""
    pitch = math.asin(max(-1.0, min(1.0, -matrix[2, 0])))
    roll = math.atan2(matrix[2, 1], matrix[2, 2])
    yaw = math.atan2(matrix[1, 0], matrix[0, 0])
    return (roll, pitch, yaw)


@dataclass(frozen=True)
class CameraRecalibration(Perturbation):
    """The wrist camera moves on its mount or changes its intrinsics or resolution."""

    kind: ClassVar[str] = "camera_recalibration"
    rotation_deg: tuple[float, float, float] = param(
        (0.0, 0.0, 0.0),
        doc="mount rotation (roll, pitch, yaw about the camera axes)",
        unit="deg",
        allowed=SMALL_ANGLE_DEG,
    )
    offset_mm: tuple[float, float, float] = param(
        (0.0, 0.0, 0.0),
        doc="mount displacement in the camera frame (x right, y down, z along the optical axis)",
        unit="mm",
        allowed=Range(-100.0, 100.0),
    )
    focal_factor: float = param(
        1.0, doc="focal length factor", unit="factor", allowed=Range(0.5, 2.0)
    )
    principal_point_shift_px: tuple[float, float] = param(
        (0.0, 0.0),
        doc="true optical centre minus the believed one (x, y)",
        unit="px",
        allowed=Range(-32.0, 32.0),
    )
    resolution: tuple[int, int] | None = param(
        None,
        doc="new image size (width, height); focal length and principal point shift "
        "scale with height so the field of view is kept",
        unit="px",
        allowed=Range(8, 4096),
    )

    def apply(self, parameters, magnitude):
        changes = {}
        # Resolution first: the same lens on a resampled sensor keeps its field of view, so
        # the focal length (and a principal point shift, in pixels) scale with the height.
        # A focal_factor is applied on top. Integer sizes interpolate and round.
        focal = parameters.focal_length
        shift = parameters.principal_point_shift
        if self.resolution is not None:
            width = round(
                parameters.image_width + magnitude * (self.resolution[0] - parameters.image_width)
            )
            height = round(
                parameters.image_height + magnitude * (self.resolution[1] - parameters.image_height)
            )
            ratio = height / parameters.image_height
            focal, shift = focal * ratio, tuple(value * ratio for value in shift)
            changes.update(image_width=width, image_height=height)
        changes["focal_length"] = focal * _scaled(self.focal_factor, magnitude)
        changes["principal_point_shift"] = tuple(
            value + magnitude * extra
            for value, extra in zip(shift, self.principal_point_shift_px, strict=True)
        )
        changes["camera_mount_offset"] = tuple(
            value + magnitude * millimetres / 1000.0
            for value, millimetres in zip(
                parameters.camera_mount_offset, self.offset_mm, strict=True
            )
        )
        delta = tuple(math.radians(magnitude * degrees) for degrees in self.rotation_deg)
        if any(delta):
            if not any(parameters.camera_mount_rpy):
                changes["camera_mount_rpy"] = delta  # exact when the mount was nominal
            else:
                rotation = rpy_to_matrix(parameters.camera_mount_rpy) @ rpy_to_matrix(delta)
                changes["camera_mount_rpy"] = matrix_to_rpy(rotation)
        return parameters.replace(**changes)


JOINTS_DOC = "(theta1..theta3: the joints the learner moves; the wrist follows them)"


@dataclass(frozen=True)
class JointOffset(Perturbation):
    """Encoders slip: measured angle = true angle + offset, per joint."""

    kind: ClassVar[str] = "joint_offset"
    theta1: float = param(
        0.0,
        doc="base yaw encoder offset (alone, invisible to learners)",
        unit="deg",
        allowed=SMALL_ANGLE_DEG,
    )
    theta2: float = param(
        0.0,
        doc="shoulder pitch encoder offset (tilts the camera)",
        unit="deg",
        allowed=SMALL_ANGLE_DEG,
    )
    theta3: float = param(
        0.0,
        doc="elbow pitch encoder offset (tilts the camera)",
        unit="deg",
        allowed=SMALL_ANGLE_DEG,
    )

    def apply(self, parameters, magnitude):
        extra = (self.theta1, self.theta2, self.theta3) + (0.0,) * (NUM_JOINTS - 3)
        return parameters.replace(
            encoder_offsets=tuple(
                value + math.radians(magnitude * degrees)
                for value, degrees in zip(parameters.encoder_offsets, extra, strict=True)
            )
        )


@dataclass(frozen=True)
class ActuatorGain(Perturbation):
    """Actuators weaken or strengthen: executed move = gain x commanded move, per joint."""

    kind: ClassVar[str] = "actuator_gain"
    theta1: float = param(1.0, doc="base yaw gain", unit="factor", allowed=GAIN)
    theta2: float = param(1.0, doc="shoulder pitch gain", unit="factor", allowed=GAIN)
    theta3: float = param(1.0, doc="elbow pitch gain", unit="factor", allowed=GAIN)

    def apply(self, parameters, magnitude):
        gains = (self.theta1, self.theta2, self.theta3) + (1.0,) * (NUM_JOINTS - 3)
        return parameters.replace(
            actuator_gain=tuple(
                value * _scaled(gain, magnitude)
                for value, gain in zip(parameters.actuator_gain, gains, strict=True)
            )
        )


@dataclass(frozen=True)
class SensorNoise(Perturbation):
    """Measurement noise: Gaussian pixel noise on the centroid and on the joint encoders.

    Only the standard deviations are set here; the reach loop draws the noise itself from
    its own seeded generator.
    """

    kind: ClassVar[str] = "sensor_noise"
    pixel: float = param(
        0.0, doc="centroid noise standard deviation", unit="px", allowed=Range(0.0, 10.0)
    )
    encoder_deg: float = param(
        0.0, doc="encoder noise standard deviation", unit="deg", allowed=Range(0.0, 5.0)
    )

    def apply(self, parameters, magnitude):
        return parameters.replace(
            pixel_noise=parameters.pixel_noise + magnitude * self.pixel,
            encoder_noise=parameters.encoder_noise + math.radians(magnitude * self.encoder_deg),
        )


@dataclass(frozen=True)
class TargetSize(Perturbation):
    """The target disc is replaced by a larger or smaller one: a radius factor."""

    kind: ClassVar[str] = "target_size"
    radius_factor: float = param(
        1.0, doc="target disc radius factor", unit="factor", allowed=Range(0.25, 4.0)
    )

    def apply(self, parameters, magnitude):
        return parameters.replace(
            target_radius=parameters.target_radius * _scaled(self.radius_factor, magnitude)
        )


#: Perturbation classes by the ``kind`` used in suite files.
PERTURBATIONS: dict[str, type[Perturbation]] = {
    cls.kind: cls
    for cls in (LinkWear, CameraRecalibration, JointOffset, ActuatorGain, SensorNoise, TargetSize)
}
