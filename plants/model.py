"""Builders for the OSCAR-6 scene: the arm, the table and target, the wrist camera.

Each ``add_*`` helper adds one part to a ``MultibodyPlant`` / ``DiagramBuilder`` and
returns what it added (the style of RussTedrake/manipulation). The arm is generated from
``PlantParameters``; every link length sits in a ``FixedOffsetFrame`` so it can be changed
in a live context without rebuilding (only the visual geometry keeps its nominal size).

Joints (all revolute): theta1 base yaw (world z), theta2 shoulder pitch, theta3 elbow pitch,
theta4 wrist roll, theta5 wrist pitch, theta6 flange roll. At zero every link points up
(+z); positive pitch tilts the arm towards +x of the turret.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    Box,
    ClippingRange,
    ColorRenderCamera,
    Cylinder,
    DepthRange,
    DepthRenderCamera,
    LightParameter,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    RevoluteJoint,
    SpatialInertia,
    UnitInertia,
)
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from plants.parameters import PlantParameters, principal_point

RENDERER = "vtk"

#: Joint limits (radians) of the arm: a realistic envelope for an elbow-up arm reaching
#: down to a table. theta4 and theta6 are held at 0 and theta5 keeps the camera down.
JOINT_LIMITS = np.radians(
    [
        [-170.0, 170.0],  # theta1 base yaw
        [-30.0, 135.0],  # theta2 shoulder pitch
        [0.0, 165.0],  # theta3 elbow pitch (elbow up only)
        [-180.0, 180.0],  # theta4 wrist roll
        [-150.0, 150.0],  # theta5 wrist pitch
        [-180.0, 180.0],  # theta6 flange roll
    ]
)

JOINT_NAMES = ("theta1", "theta2", "theta3", "theta4", "theta5", "theta6")

#: Camera frame C on the flange: optical axis (+z) along the flange axis; image +y points
#: back towards the base and image +x to the arm's right when looking down.
R_FLANGE_CAMERA = RotationMatrix.MakeZRotation(-math.pi / 2)

ARM_COLOUR = [0.9, 0.5, 0.1, 1.0]
TABLE_COLOUR = [0.55, 0.45, 0.35, 1.0]
TARGET_COLOUR = [0.85, 0.05, 0.05, 1.0]
TABLE_SIZE = (1.6, 1.6, 0.04)
#: Thickness of the target disc, metres. Thin (a card disc) because the fast camera models
#: a flat disc: at 2 mm the rendered side wall seen off-axis added up to ~3 % area.
TARGET_THICKNESS = 0.0005


@dataclass
class ArmModel:
    """Handles into the plant for the arm: joints in order, the link-length frames."""

    joints: list[RevoluteJoint]
    flange: object  # the last body (carries the camera)
    shoulder_frame: FixedOffsetFrame  # on the turret, at shoulder height
    elbow_frame: FixedOffsetFrame  # on the upper arm, at its length
    wrist_frame: FixedOffsetFrame  # on the forearm, at its length


def link_offsets(params: PlantParameters) -> dict[str, RigidTransform]:
    """Poses of the link-length frames in their parent bodies, from the parameters."""
    return {
        "shoulder": RigidTransform([0.0, 0.0, params.shoulder_height]),
        "elbow": RigidTransform([0.0, 0.0, params.upper_arm]),
        "wrist": RigidTransform([0.0, 0.0, params.forearm]),
    }


def camera_mount(params: PlantParameters) -> RigidTransform:
    """Pose of the camera in the flange body (X_FC), including the mount perturbation."""
    roll, pitch, yaw = params.camera_mount_rpy
    X_FC_nominal = RigidTransform(R_FLANGE_CAMERA, [0.0, 0.0, params.wrist_to_camera])
    X_CC_mount = RigidTransform(RollPitchYaw(roll, pitch, yaw), params.camera_mount_offset)
    return X_FC_nominal @ X_CC_mount


def _add_link(plant: MultibodyPlant, instance, name: str, length: float, radius: float):
    """A rigid body whose visual is a cylinder from its origin along +z."""
    inertia = SpatialInertia.MakeFromCentralInertia(
        1.0, [0.0, 0.0, length / 2], UnitInertia.SolidCylinder(radius, max(length, 0.01), [0, 0, 1])
    )
    body = plant.AddRigidBody(name, instance, inertia)
    if length > 0:
        plant.RegisterVisualGeometry(
            body, RigidTransform([0, 0, length / 2]), Cylinder(radius, length), name, ARM_COLOUR
        )
    return body


def add_oscar_arm(plant: MultibodyPlant, params: PlantParameters) -> ArmModel:
    """Add the six-joint arm to ``plant`` (not finalised) and return handles into it."""
    nominal = link_offsets(params)
    instance = plant.AddModelInstance("oscar6")
    turret = _add_link(plant, instance, "turret", 0.0, 0.06)
    plant.RegisterVisualGeometry(
        turret,
        RigidTransform([0, 0, params.shoulder_height / 2]),
        Cylinder(0.06, params.shoulder_height),
        "turret",
        ARM_COLOUR,
    )
    upper_arm = _add_link(plant, instance, "upper_arm", params.upper_arm, 0.03)
    forearm = _add_link(plant, instance, "forearm", params.forearm, 0.025)
    wrist_roll = _add_link(plant, instance, "wrist_roll", 0.0, 0.02)
    wrist_pitch = _add_link(plant, instance, "wrist_pitch", 0.0, 0.02)
    flange = _add_link(plant, instance, "flange", params.wrist_to_camera * 0.7, 0.02)
    plant.RegisterVisualGeometry(
        flange,
        RigidTransform([0, 0, params.wrist_to_camera - 0.01]),
        Box(0.04, 0.03, 0.02),
        "camera_housing",
        [0.1, 0.1, 0.1, 1.0],
    )

    shoulder_frame = plant.AddFrame(FixedOffsetFrame("shoulder", turret, nominal["shoulder"]))
    elbow_frame = plant.AddFrame(FixedOffsetFrame("elbow", upper_arm, nominal["elbow"]))
    wrist_frame = plant.AddFrame(FixedOffsetFrame("wrist", forearm, nominal["wrist"]))
    chain = [
        (plant.world_frame(), turret, [0, 0, 1]),
        (shoulder_frame, upper_arm, [0, 1, 0]),
        (elbow_frame, forearm, [0, 1, 0]),
        (wrist_frame, wrist_roll, [0, 0, 1]),
        (wrist_roll.body_frame(), wrist_pitch, [0, 1, 0]),
        (wrist_pitch.body_frame(), flange, [0, 0, 1]),
    ]
    joints = []
    for name, limits, (parent_frame, child, axis) in zip(
        JOINT_NAMES, JOINT_LIMITS, chain, strict=True
    ):
        joint = plant.AddJoint(
            RevoluteJoint(
                name, parent_frame, child.body_frame(), axis, limits[0], limits[1], damping=0.0
            )
        )
        joints.append(joint)
    return ArmModel(joints, flange, shoulder_frame, elbow_frame, wrist_frame)


def add_table_and_target(plant: MultibodyPlant, target_radius: float):
    """Add the table (top surface at z = 0) and the target disc (a free body).

    Returns:
        The target body. Its origin is the centre of the disc's top surface.
    """
    table_pose = RigidTransform([0.5, 0.0, -TABLE_SIZE[2] / 2])
    plant.RegisterVisualGeometry(
        plant.world_body(), table_pose, Box(*TABLE_SIZE), "table", TABLE_COLOUR
    )
    inertia = SpatialInertia.MakeFromCentralInertia(
        0.01, [0, 0, 0], UnitInertia.SolidCylinder(target_radius, TARGET_THICKNESS, [0, 0, 1])
    )
    target = plant.AddRigidBody("target", plant.AddModelInstance("target"), inertia)
    plant.RegisterVisualGeometry(
        target,
        target_geometry_pose(),
        Cylinder(target_radius, TARGET_THICKNESS),
        "target_disc",
        TARGET_COLOUR,
    )
    return target


def target_geometry_pose() -> RigidTransform:
    """Pose of the disc geometry in the target body (its top face at the body origin)."""
    return RigidTransform([0.0, 0.0, -TARGET_THICKNESS / 2])


def color_camera(params: PlantParameters) -> ColorRenderCamera:
    """The wrist camera's intrinsics from the parameters (true principal point)."""
    centre_x, centre_y = principal_point(params)
    info = CameraInfo(
        params.image_width,
        params.image_height,
        params.focal_length,
        params.focal_length,
        centre_x,
        centre_y,
    )
    core = RenderCameraCore(RENDERER, info, ClippingRange(0.005, 5.0), RigidTransform())
    return ColorRenderCamera(core, show_window=False)


def depth_camera(params: PlantParameters) -> DepthRenderCamera:
    """Depth camera matching ``color_camera`` (the sensor needs one; we never render it)."""
    core = color_camera(params).core()
    return DepthRenderCamera(core, DepthRange(0.01, 4.0))


def add_renderer(scene_graph) -> None:
    """Register the headless VTK renderer (EGL here) with the scene graph."""
    # A light from above the table plus the camera's headlight, so horizontal surfaces
    # (table, target) are lit in every view.
    lights = [
        LightParameter(
            type="directional", frame="world", direction=[0.2, 0.3, -1.0], intensity=0.9
        ),
        LightParameter(type="directional", frame="camera", direction=[0, 0, 1], intensity=0.5),
    ]
    scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(RenderEngineVtkParams(lights=lights)))


def add_wrist_camera(builder, plant, scene_graph, flange, params: PlantParameters) -> RgbdSensor:
    """An ``RgbdSensor`` on the flange, optical axis along the flange, rendering with VTK."""
    sensor = builder.AddSystem(
        RgbdSensor(
            plant.GetBodyFrameIdOrThrow(flange.index()),
            camera_mount(params),
            color_camera(params),
            depth_camera(params),
        )
    )
    sensor.set_name("wrist_camera")
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor


def add_side_camera(builder, scene_graph, world_frame_id) -> RgbdSensor:
    """A fixed colour camera in the world that looks at the arm from its side (for `show`)."""
    width, height = 640, 480
    info = CameraInfo(width, height, math.radians(50))
    core = RenderCameraCore(RENDERER, info, ClippingRange(0.05, 10.0), RigidTransform())
    # Camera at -y, a little above the table, looking along +y and slightly down.
    R_WS = RotationMatrix.MakeXRotation(-math.radians(100))
    X_WS = RigidTransform(R_WS, [0.35, -1.7, 0.7])
    sensor = builder.AddSystem(
        RgbdSensor(
            world_frame_id,
            X_WS,
            ColorRenderCamera(core, False),
            DepthRenderCamera(core, DepthRange(0.05, 9.0)),
        )
    )
    sensor.set_name("side_camera")
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor
