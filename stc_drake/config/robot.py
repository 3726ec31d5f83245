"""The robot's description in a scenario: where its pieces are in the model, what it carries,
and the obstacles around it (SI units, degrees where a name says so)."""

from dataclasses import dataclass, field
from typing import Optional


@dataclass
class RobotDescription:
    """Where the pieces of the robot are in the plant, and its support polygon.

    Names refer to the plant's bodies, joints and frames; the defaults are the
    reference robot's. wheel_radius, half_track and axle_offset and the support
    polygon are read from the model (see `base_from_model`) when left out, and
    checked against it when given.

    Attributes:
        base_body: The model's free body.
        wheel_joints: The wheel joints, left then right; they turn about the base body's +y axis.
        arm_joints: The planned revolute and prismatic joints.
        held_joints: Maps each other moving joint to the position it is welded at
            (degrees for a revolute joint, metres for a prismatic one).
        end_effector_frame: The end effector's frame.
        wheel_radius: r (m), or None to read it from the model.
        half_track: b (m), or None to read it from the model.
        axle_offset: d (m), or None to read it from the model.
        support_polygon: Vertices in the base body's frame (m), clockwise seen from above;
            the ground lies in its plane. Empty to read it from the model.
        acceleration_limits: A joint's symmetric limit (rad/s² or m/s²), replacing the model's.
        actuator_gains: Contact mode's PD gains [p, d] of a joint whose actuator has none.
        effort_limits: A planned joint's torque limit (N·m, N for a prismatic joint),
            replacing its actuator's effort limit in the model.
    """

    base_body: str = "base_link"
    wheel_joints: list[str] = field(
        default_factory=lambda: ["left_wheel_joint", "right_wheel_joint"])
    arm_joints: list[str] = field(
        default_factory=lambda: ["arm_joint_1", "arm_joint_2", "arm_joint_3"])
    held_joints: dict[str, float] = field(default_factory=dict)
    end_effector_frame: str = "end_effector"
    wheel_radius: Optional[float] = None
    half_track: Optional[float] = None
    axle_offset: Optional[float] = None
    support_polygon: list[list[float]] = field(default_factory=list)
    acceleration_limits: dict[str, float] = field(default_factory=dict)
    actuator_gains: dict[str, list[float]] = field(default_factory=dict)
    effort_limits: dict[str, float] = field(default_factory=dict)


@dataclass
class PayloadConfig:
    """A load welded to the end-effector frame.

    Attributes:
        mass: Its mass (kg; 0 is no payload).
        centre_of_mass: Its centre of mass in the end-effector frame (m).
        inertia: The principal moments Ixx, Iyy, Izz about the centre of mass, along
            the end-effector frame's axes (kg·m²).
    """

    mass: float = 0.0
    centre_of_mass: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    inertia: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

    @property
    def present(self) -> bool:
        """Whether there is a payload: its mass is above 0."""
        return self.mass > 0.0


SHAPES = {"box": 3, "sphere": 1, "cylinder": 2}  # shape: the numbers of its size


@dataclass
class ObstacleConfig:
    """One anchored obstacle, posed in the world frame.

    Attributes:
        name: Its name, unique among the obstacles.
        shape: box, sphere or cylinder.
        size: Its full lengths [x, y, z] (box), [radius] (sphere) or [radius, length]
            (cylinder, along its z), in m.
        position: Its centre (m), world frame.
        rpy_deg: Its orientation (roll, pitch, yaw in degrees), world frame.
    """

    name: str = ""
    shape: str = "box"
    size: list[float] = field(default_factory=lambda: [0.2, 0.2, 0.2])
    position: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.1])
    rpy_deg: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

