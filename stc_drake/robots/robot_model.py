"""A MultibodyPlant of a differential-drive mobile manipulator, seen through q and q̇_v.

The plant models the trunk as a free body (a quaternion floating joint), so its
inverse dynamics yields the whole six-dimensional support wrench. The trunk is
held level at the height of the support polygon above the ground and moves in
the ground plane as the nonholonomic base dictates: the plant's generalized
velocities are v = K_plant(q) q̇_v.

`RobotModel` is built here: its parts, its index layout, its limits and scenario units, and
the trunk pose and static margin. Its other jobs are the classes it is assembled from: the
maps between (q, q̇_v) and the plant (`plant_maps`), its dynamics and support wrench
(`dynamics`), the end effector's kinematics (`end_effector`) and the quicker routes to the
same dynamics (`fast_routes`).
"""

import math

import numpy as np
from numpy.typing import ArrayLike
from pydrake.geometry import SceneGraphInspector
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces, PrismaticJoint
from pydrake.systems.framework import Context

from stc_drake.config.robot import RobotDescription
from stc_drake.geometry.differential_drive import BASE_POSE_SIZE, WHEEL_COUNT
from stc_drake.geometry.support_polygon import zero_moment_point
from stc_drake.robots.dynamics import RobotDynamics
from stc_drake.robots.end_effector import EndEffectorKinematics
from stc_drake.robots.fast_routes import FastRoutes, check_gravity_route, gravity_as_base_acceleration
from stc_drake.robots.merged_plant import MergedPlant
from stc_drake.robots.plant_maps import PlantMaps
from stc_drake.robots.robot_parts import acceleration_limits, effort_limits, find_robot_parts, joint_limits

__all__ = ["RobotModel", "check_gravity_route", "gravity_as_base_acceleration"]


class RobotModel(PlantMaps, RobotDynamics, EndEffectorKinematics, FastRoutes):
    """The plant, the base geometry and the support polygon of one robot.

    Holds no time-varying state: every method takes the plant context it
    works on. `merged` is the plant with its welded bodies merged (a `MergedPlant`, checked
    against the plant when built), or None where nothing is welded; `copies` holds that many
    copies of it (or of the plant) as the velocity products' rate makes inverse-dynamics calls,
    so that the linearisation makes them in one.

    Args:
        plant: The finalized plant holding the robot.
        description: Where the robot's pieces are in the plant (default: the reference
            robot's RobotDescription).
        inspector: A SceneGraph's model inspector; it lets the base geometry and the
            polygon be read from the model's shapes. `description` then holds them all.

    Raises:
        ValueError: If the plant is not finalized, or the plant and `description` do not
            make a robot the planner can drive; the message names the robot field at fault.
    """

    def __init__(self, plant: MultibodyPlant, description: RobotDescription | None = None,
                 inspector: SceneGraphInspector | None = None):
        parts = find_robot_parts(plant, description, inspector)  # every check of the robot, once
        self.plant = plant
        self.parts = parts
        self.base_body = parts.base_body
        self.wheel_joints = list(parts.wheel_joints)
        self.arm_joints = list(parts.arm_joints)
        self.end_effector_frame = parts.end_effector_frame
        self.from_model = parts.from_model
        self.description = parts.description
        self.geometry = parts.geometry
        self.polygon = parts.polygon
        self.footprint = parts.footprint  # the base seen from above (k × 2, trunk frame, m)
        # SI units per scenario unit of each arm joint: degrees for revolute joints, metres for prismatic ones.
        self.arm_scenario_scale = np.array(
            [1.0 if isinstance(joint, PrismaticJoint) else math.pi / 180.0 for joint in self.arm_joints])

        self.arm_joint_count = len(self.arm_joints)
        self.reduced_velocity_count = WHEEL_COUNT + self.arm_joint_count
        self.configuration_size = BASE_POSE_SIZE + self.arm_joint_count
        self.trunk_height = -self.polygon.height
        self._base_positions = self.base_body.floating_positions_start()
        self._base_velocities = self.base_body.floating_velocities_start_in_v()
        joints = self.wheel_joints + self.arm_joints
        self._joint_positions = np.array([j.position_start() for j in joints])
        self._wheel_positions = self._joint_positions[:WHEEL_COUNT]
        self._arm_positions = self._joint_positions[WHEEL_COUNT:]
        self._joint_velocities = np.array([j.velocity_start() for j in joints])
        # K(q) of eq. 3 in the plant's velocity order. A floating body's velocity is
        # [ω; v] in the world frame, so ẋ_t, ẏ_t, θ̇_t are its v_x, v_y and ω_z; the arm
        # rows of K are the identity, and the wheel joints turn at their own rates.
        base = self._base_velocities
        self._base_rows = np.array([base + 3, base + 4, base + 2])
        self._velocity_map = np.zeros((plant.num_velocities(), self.reduced_velocity_count))
        self._velocity_map[self._joint_velocities, np.arange(self.reduced_velocity_count)] = 1.0
        self.configuration_rows = np.concatenate([self._base_rows, self._joint_velocities[WHEEL_COUNT:]])
        self._no_forces = MultibodyForces(plant)  # no applied forces: a constant, never written
        self._plant_velocity_count = plant.num_velocities()
        self._gravity_as_base_acceleration = gravity_as_base_acceleration(plant, self.base_body, self._no_forces)
        self._level_positions = np.zeros(plant.num_positions())
        self._level_positions[self._base_positions + 6] = self.trunk_height
        self.merged = MergedPlant.of(plant)  # the same dynamics in fewer bodies, or None: nothing welded

    # Limits, in the order of q̇_v (wheels, then arm joints).

    def arm_position_limits(self):
        """Lower and upper arm joint positions (rad).

        Returns:
            (lower, upper), one entry per arm joint.
        """
        return joint_limits(self.arm_joints, "position_lower_limits", "position_upper_limits")

    def velocity_limits(self):
        """Lower and upper q̇_v (rad/s).

        Returns:
            (lower, upper), in the order of q̇_v.
        """
        return joint_limits(self.wheel_joints + self.arm_joints,
                       "velocity_lower_limits", "velocity_upper_limits")

    def acceleration_limits(self):
        """Lower and upper q̈_v (rad/s², m/s² for a prismatic joint).

        Returns:
            (lower, upper), in the order of q̇_v: the model's limits, or
            robot.acceleration_limits where it names the joint.
        """
        return acceleration_limits(self.wheel_joints + self.arm_joints, self.description)

    def effort_limits(self):
        """The torque limit of each entry of q̇_v (N·m, N for a prismatic joint; inf where none).

        Returns:
            One limit per wheel and arm joint: robot.effort_limits where it names the joint,
            else the effort limit of the joint's actuator in the model.
        """
        return effort_limits(self.plant, self.wheel_joints + self.arm_joints, self.description)

    def arm_positions_from_scenario(self, values: ArrayLike) -> np.ndarray:
        """Arm joint positions (rad, m) of a scenario's.

        Args:
            values: The scenario's arm joint positions (degrees for revolute joints,
                metres for prismatic).

        Returns:
            The positions in rad, and m for a prismatic joint.
        """
        return np.asarray(values, dtype=float) * self.arm_scenario_scale

    def centre_of_mass_in_trunk(self, plant_context, q):
        """The whole robot's centre of mass in the trunk frame (m).

        Args:
            plant_context: A plant context at configuration q.
            q: Configuration (m, rad).

        Returns:
            The centre of mass (m), trunk frame.
        """
        return self.trunk_pose(q).inverse() @ self.plant.CalcCenterOfMassPositionInWorld(plant_context)

    def static_margin(self, plant_context: Context, q: ArrayLike, external_force: ArrayLike | None = None) -> float:
        """The stability margin at rest (m, positive inside).

        How far inside the support polygon the centre of mass lies, or, given a
        constant `external_force`, the zero-moment point.

        Args:
            plant_context: A plant context at configuration q; given `external_force`, its
                state is then set to rest at q.
            q: Configuration (m, rad).
            external_force: A constant spatial force [τ; f] on the end effector (world frame).

        Returns:
            The margin (m); −inf when the force pulls the robot off the ground.
        """
        if external_force is None or not np.any(external_force):
            return self.polygon.margin(self.centre_of_mass_in_trunk(plant_context, q)[:2])
        rest = np.zeros(self.reduced_velocity_count)
        force, moment = self.support_wrench(plant_context, q, rest, rest, external_force=external_force)
        if not force[2] > 0:
            return -math.inf  # pulled off the ground: no zero-moment point, as unstable as can be
        return self.polygon.margin(zero_moment_point(force, moment, self.polygon.height))

    def trunk_pose(self, q: ArrayLike) -> RigidTransform:
        """World pose of the trunk frame for configuration q.

        Args:
            q: Configuration (m, rad).

        Returns:
            The trunk frame's pose in the world, level at the trunk height.
        """
        return RigidTransform(RotationMatrix.MakeZRotation(q[2]), [q[0], q[1], self.trunk_height])
