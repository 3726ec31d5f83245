"""A MultibodyPlant of a differential-drive mobile manipulator, seen through q and q̇_v.

The plant models the trunk as a free body (a quaternion floating joint), so its
inverse dynamics yields the whole six-dimensional support wrench. The trunk is
held level at the height of the support polygon above the ground and moves in
the ground plane as the nonholonomic base dictates: the plant's generalized
velocities are v = K_plant(q) q̇_v.

`RobotModel` is built here, and assembled from the classes of its other jobs: the maps
between (q, q̇_v) and the plant (`plant_maps`), the end effector's kinematics
(`end_effector`) and the quicker routes to the same dynamics (`fast_routes`).
"""

import math

import numpy as np
from numpy.typing import ArrayLike
from pydrake.geometry import SceneGraphInspector
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    MultibodyForces,
    PrismaticJoint,
)
from pydrake.systems.framework import Context

from stc_drake.config.robot import RobotDescription
from stc_drake.geometry.differential_drive import (
    BASE_POSE_SIZE,
    WHEEL_COUNT,
    base_velocity_matrix,
)
from stc_drake.geometry.frames import cross_matrix, world_to_trunk
from stc_drake.geometry.support_polygon import zero_moment_point
from stc_drake.robots.end_effector import EndEffectorKinematics
from stc_drake.robots.fast_routes import FastRoutes, check_gravity_route, gravity_as_base_acceleration
from stc_drake.robots.merged_plant import MergedPlant
from stc_drake.robots.plant_maps import PlantMaps
from stc_drake.robots.robot_parts import acceleration_limits, effort_limits, find_robot_parts, joint_limits

__all__ = ["RobotModel", "check_gravity_route", "gravity_as_base_acceleration"]


class RobotModel(PlantMaps, EndEffectorKinematics, FastRoutes):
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

    def dynamics_terms(self, plant_context, q, qdot_v, velocity_map=None):
        """The plant's generalized forces for the motion (q, q̇_v, q̈_v) as M K q̈_v + p − τ_g.

        The one place where stc-drake writes the equations of motion.

        Args:
            plant_context: A scratch plant context; its state is set to (q, v), v = K q̇_v.
            q: Configuration (m, rad).
            qdot_v: Reduced velocity q̇_v.
            velocity_map: K_plant(q) when the caller has it already; None makes it.

        Returns:
            (M K (plant velocities × nv), the velocity products p = M K̇ q̇_v + C v, and
            the gravity forces τ_g), with v = K q̇_v.
        """
        K = self.set_state(plant_context, q, qdot_v, velocity_map)
        plant = self.plant
        # Inverse dynamics of v̇ = K̇ q̇_v, without gravity, is M K̇ q̇_v + C v.
        products = plant.CalcInverseDynamics(plant_context, self.velocity_map_bias(q, qdot_v), self._no_forces)
        return plant.CalcMassMatrix(plant_context) @ K, products, plant.CalcGravityGeneralizedForces(plant_context)

    def inverse_dynamics(self, plant_context: Context, q: ArrayLike, qdot_v: ArrayLike, qddot_v: ArrayLike, *,
                         external_force: ArrayLike | None = None) -> np.ndarray:
        """The generalized forces the motion (q, q̇_v, q̈_v) needs, gravity included (N, N·m).

        M v̇ + C v − τ_g − J(q)ᵀF with v̇ = K q̈_v + K̇ q̇_v: the `dynamics_terms`
        evaluated at q̈_v in one inverse-dynamics call, without forming the mass matrix.

        Args:
            plant_context: A scratch plant context; its state is set to (q, K q̇_v).
            q: Configuration (m, rad).
            qdot_v: Reduced velocity q̇_v.
            qddot_v: Reduced acceleration q̈_v.
            external_force: F, an optional force on the end effector: a spatial force
                [τ; f] (world frame, at its origin).

        Returns:
            The generalized forces, one entry per plant velocity.
        """
        plant = self.plant
        plant.SetPositionsAndVelocities(
            plant_context, np.concatenate([self.plant_positions(q), self.plant_velocities(q, qdot_v)]))
        vdot = self.plant_velocities(q, qddot_v) + self.velocity_map_bias(q, qdot_v)
        if self._gravity_as_base_acceleration is None:
            forces = (plant.CalcInverseDynamics(plant_context, vdot, self._no_forces)
                      - plant.CalcGravityGeneralizedForces(plant_context))
        else:
            vdot += self._gravity_as_base_acceleration
            forces = plant.CalcInverseDynamics(plant_context, vdot, self._no_forces)
        if external_force is not None and np.any(external_force):
            forces -= self.end_effector_spatial_jacobian(plant_context).T @ np.asarray(external_force, dtype=float)
        return forces

    def support_wrench_terms(self, q, dynamics_terms):
        """The support wrench F^S = inertia q̈_v + products + weight (paper eq. 5).

        Args:
            q: Configuration (m, rad).
            dynamics_terms: The `dynamics_terms` at (q, q̇_v).

        Returns:
            (inertia (6 × nv), products (6), weight (6): the wrench at rest), rows [f; τ]
            in the trunk frame (N, N·m about the trunk origin).
        """
        MK, products, gravity = dynamics_terms
        wrenches = self.trunk_wrench_matrix(
            q, np.concatenate([MK, products[:, np.newaxis], -gravity[:, np.newaxis]], axis=1))
        nv = self.reduced_velocity_count
        return wrenches[:, :nv], wrenches[:, nv], wrenches[:, nv + 1]

    def support_wrench(self, plant_context: Context, q: ArrayLike, qdot_v: ArrayLike,
                       qddot_v: ArrayLike, *, external_force: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The support wrench (f, τ) that the ground must supply for the motion (q, q̇_v, q̈_v).

        `support_wrench_terms` evaluated at q̈_v, less what an `external_force` at the
        end effector supplies.

        Args:
            plant_context: A scratch plant context; its state is set to (q, K q̇_v).
            q: Configuration (m, rad).
            qdot_v: Reduced velocity q̇_v.
            qddot_v: Reduced acceleration q̈_v.
            external_force: An optional force at the end effector: a spatial force [τ; f],
                world frame.

        Returns:
            (f, τ) in the trunk frame (N, N·m about the trunk origin).
        """
        forces = self.inverse_dynamics(plant_context, q, qdot_v, qddot_v, external_force=external_force)
        start = self._base_velocities
        c, s = math.cos(q[2]), math.sin(q[2])
        moment_x, moment_y, moment_z, force_x, force_y, force_z = forces[start:start + 6]  # [τ; f], world frame
        # Seen from the level trunk at heading θ: R_TW, a yaw by −θ (`world_to_trunk`).
        return (np.array([c * force_x + s * force_y, c * force_y - s * force_x, force_z]),
                np.array([c * moment_x + s * moment_y, c * moment_y - s * moment_x, moment_z]))

    def external_support_terms(self, plant_context: Context, q: ArrayLike, task_jacobian: np.ndarray,
                               external_force: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """What a constant `external_force` at the end effector changes in the support wrench.

        The ground is spared w = −[f; τ + r × f], r from the trunk origin to the end
        effector, both world-frame; seen from the trunk, which turns at θ̇, ẇ_T = R ẇ − θ̇ ẑ × w_T
        with ẇ = [0; f × ṙ].

        Args:
            plant_context: A plant context set at configuration q.
            q: Configuration (m, rad).
            task_jacobian: The end effector's world velocity per q̇_v.
            external_force: A spatial force [τ; f] at the end effector, world frame (N·m and N).

        Returns:
            (its share [f; τ] of the support wrench in the trunk frame, and that share's rate
            per unit of q̇_v held for one second, 6 × nv).
        """
        return self.external_support_terms_at(self.end_effector_position(plant_context), q, task_jacobian,
                                              external_force)

    def external_support_terms_at(self, end_effector: np.ndarray, q: ArrayLike, task_jacobian: np.ndarray,
                                  external_force: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """`external_support_terms` with the end effector at the world position `end_effector` (m).

        Args:
            end_effector: The end effector's world position at configuration q (m).
            q: Configuration (m, rad).
            task_jacobian: The end effector's world velocity per q̇_v.
            external_force: A spatial force [τ; f] at the end effector, world frame (N·m and N).

        Returns:
            As `external_support_terms`.
        """
        torque, force = np.asarray(external_force[:3], dtype=float), np.asarray(external_force[3:], dtype=float)
        r = end_effector - np.array([q[0], q[1], self.trunk_height])
        base = np.zeros((3, self.reduced_velocity_count))  # (ẋ_t, ẏ_t, θ̇_t) per q̇_v: the wheels' block of K(q)
        base[:, :WHEEL_COUNT] = base_velocity_matrix(q[2], self.geometry)
        trunk_velocity = np.vstack([base[:2], np.zeros((1, self.reduced_velocity_count))])
        heading_rate = base[2]
        R_TW = world_to_trunk(q[2])
        share_force, share_moment = -R_TW @ force, -R_TW @ (torque + cross_matrix(r) @ force)
        z_cross = cross_matrix((0.0, 0.0, 1.0))
        f_cross = cross_matrix(force)
        rate = np.vstack([
            -np.outer(z_cross @ share_force, heading_rate),
            R_TW @ f_cross @ (task_jacobian - trunk_velocity) - np.outer(z_cross @ share_moment, heading_rate),
        ])
        return np.concatenate([share_force, share_moment]), rate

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
