"""A MultibodyPlant of a differential-drive mobile manipulator, seen through q and q̇_v.

The plant models the trunk as a free body (a quaternion floating joint), so its
inverse dynamics yields the whole six-dimensional support wrench. The trunk is
held level at the height of the support polygon above the ground and moves in
the ground plane as the nonholonomic base dictates: the plant's generalized
velocities are v = K_plant(q) q̇_v.
"""

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike
from pydrake.common.eigen_geometry import Quaternion
from pydrake.geometry import SceneGraphInspector
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    BodyIndex,
    FrameIndex,
    JacobianWrtVariable,
    MultibodyForces,
    PrismaticJoint,
    RevoluteJoint,
)
from pydrake.systems.framework import Context

from stc_drake.config.checks import check_actuator_gains
from stc_drake.config.robot import RobotDescription
from stc_drake.geometry.differential_drive import (
    BASE_POSE_SIZE,
    WHEEL_COUNT,
    DifferentialDriveGeometry,
    base_acceleration_bias,
    base_velocity_matrix,
)
from stc_drake.geometry.frames import world_to_trunk
from stc_drake.geometry.support_polygon import SupportPolygon, zero_moment_point
from stc_drake.robots.base_from_model import read_base, wheel_axle

PLURALS = {"joint": "joints", "body": "bodies", "frame": "frames"}
GEOMETRY_TOLERANCE = 1e-6  # m, agreement between the model's wheels and the base geometry given
GROUND_HEIGHT_TOLERANCE = 1e-6  # m, agreement between a given support polygon's plane and the wheels' ground


class RobotModel:
    """The plant, the base geometry and the support polygon of one robot.

    Holds no time-varying state: every method takes the plant context it
    works on.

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
        description = description or RobotDescription()
        if not plant.is_finalized():
            raise ValueError("the MultibodyPlant must be finalized before building a RobotModel")
        self.plant = plant
        self.base_body = self._find("base_body", "body", description.base_body)
        if not self.base_body.is_floating_base_body() or not self.base_body.has_quaternion_dofs():
            raise ValueError(
                f"robot.base_body: '{description.base_body}' must be a free body of the plant "
                "(no joint to the world), so that the support wrench can be computed")
        if len(description.wheel_joints) != WHEEL_COUNT:
            raise ValueError("robot.wheel_joints: must name the left and the right wheel joint, "
                             f"got {description.wheel_joints}")
        if not description.arm_joints:
            raise ValueError("robot.arm_joints: must name at least one joint")
        self.wheel_joints = [self._one_dof_joint("wheel_joints", name) for name in description.wheel_joints]
        self.arm_joints = [self._one_dof_joint("arm_joints", name) for name in description.arm_joints]
        self.end_effector_frame = self._find("end_effector_frame", "frame", description.end_effector_frame)
        self.from_model = self._read_base(inspector, description)
        self.description = description = self._resolved(description)
        try:
            self.geometry = DifferentialDriveGeometry(
                description.wheel_radius, description.half_track, description.axle_offset)
        except ValueError as error:
            raise ValueError(f"robot.{error}") from None
        self.polygon = _polygon(description.support_polygon)
        self._check_wheel_placement()
        self._check_planned_joints()
        self._check_limits()
        check_actuator_gains(description.actuator_gains, [j.name() for j in self.wheel_joints + self.arm_joints])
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

    # Limits, in the order of q̇_v (wheels, then arm joints).

    def arm_position_limits(self):
        """Lower and upper arm joint positions (rad).

        Returns:
            (lower, upper), one entry per arm joint.
        """
        return _limits(self.arm_joints, "position_lower_limits", "position_upper_limits")

    def velocity_limits(self):
        """Lower and upper q̇_v (rad/s).

        Returns:
            (lower, upper), in the order of q̇_v.
        """
        return _limits(self.wheel_joints + self.arm_joints,
                       "velocity_lower_limits", "velocity_upper_limits")

    def acceleration_limits(self):
        """Lower and upper q̈_v (rad/s², m/s² for a prismatic joint).

        Returns:
            (lower, upper), in the order of q̇_v: the model's limits, or
            robot.acceleration_limits where it names the joint.
        """
        joints = self.wheel_joints + self.arm_joints
        lower, upper = _limits(joints, "acceleration_lower_limits", "acceleration_upper_limits")
        for i, joint in enumerate(joints):
            if joint.name() in self.description.acceleration_limits:
                bound = self.description.acceleration_limits[joint.name()]
                lower[i], upper[i] = -bound, bound
        return lower, upper

    def arm_positions_from_scenario(self, values: ArrayLike) -> np.ndarray:
        """Arm joint positions (rad, m) of a scenario's.

        Args:
            values: The scenario's arm joint positions (degrees for revolute joints,
                metres for prismatic).

        Returns:
            The positions in rad, and m for a prismatic joint.
        """
        return np.asarray(values, dtype=float) * self.arm_scenario_scale

    # From (q, q̇_v) to the plant.

    def plant_positions(self, q: ArrayLike, wheel_angles: ArrayLike = (0.0, 0.0)) -> np.ndarray:
        """The plant's position vector for configuration q and the wheel angles (rad).

        The trunk is level, at the height of the support polygon above the ground.

        Args:
            q: Configuration (x_t, y_t, θ_t, q_m…) (m, rad).
            wheel_angles: The wheel joints' angles (rad), left then right.

        Returns:
            The plant's positions.
        """
        q = np.asarray(q, dtype=float)
        positions = np.zeros(self.plant.num_positions())
        x, y, theta = q[:BASE_POSE_SIZE]
        start = self._base_positions
        positions[start:start + 7] = (
            math.cos(0.5 * theta), 0.0, 0.0, math.sin(0.5 * theta), x, y, self.trunk_height)
        positions[self._joint_positions] = np.concatenate([wheel_angles, q[BASE_POSE_SIZE:]])
        return positions

    def velocity_map(self, q: ArrayLike) -> np.ndarray:
        """K_plant(q): the plant's generalized velocities per unit q̇_v.

        Its rows `configuration_rows` are K(q) of paper eq. 3; the wheel joints
        turn at their own rates.

        Args:
            q: Configuration (m, rad).

        Returns:
            K_plant(q), plant velocities × nv.
        """
        K = self._velocity_map.copy()
        K[self._base_rows, :WHEEL_COUNT] = base_velocity_matrix(q[2], self.geometry)
        return K

    def velocity_map_bias(self, q, qdot_v):
        """K̇_plant q̇_v: the plant's v̇ at zero q̈_v.

        Args:
            q: Configuration (m, rad).
            qdot_v: Reduced velocity q̇_v (rad/s, m/s for a prismatic joint).

        Returns:
            The plant's v̇, one entry per plant velocity.
        """
        bias = np.zeros(self.plant.num_velocities())
        x_ddot, y_ddot, _ = base_acceleration_bias(q[2], qdot_v[:WHEEL_COUNT], self.geometry)
        bias[self._base_velocities + 3] = x_ddot
        bias[self._base_velocities + 4] = y_ddot
        return bias

    def set_state(self, plant_context: Context, q: ArrayLike, qdot_v: ArrayLike) -> np.ndarray:
        """Puts configuration q and reduced velocity q̇_v into a plant context.

        Args:
            plant_context: The plant context to set.
            q: Configuration (m, rad).
            qdot_v: Reduced velocity q̇_v.

        Returns:
            K_plant(q), the velocity map used.
        """
        K = self.velocity_map(q)
        self.plant.SetPositionsAndVelocities(
            plant_context, np.concatenate([self.plant_positions(q), K @ np.asarray(qdot_v, dtype=float)]))
        return K

    def configuration_from_plant(self, positions: ArrayLike, heading_near: float = 0.0) -> np.ndarray:
        """q = (x_t, y_t, θ_t, q_m…) of a plant position vector.

        Undoes `plant_positions` for any heading.

        Args:
            positions: The plant's positions.
            heading_near: The heading (rad) whose branch of θ_t to take.

        Returns:
            q: the trunk origin's ground position (m), the heading of its x axis (rad) on
            the branch nearest `heading_near`, and the arm joints.
        """
        positions = np.asarray(positions, dtype=float)
        start = self._base_positions
        w, x, y, z = positions[start:start + 4]
        # The trunk x axis in the world, from the (unnormalised) quaternion.
        heading = math.atan2(2.0 * (x * y + w * z), w * w + x * x - y * y - z * z)
        heading += 2.0 * math.pi * round((heading_near - heading) / (2.0 * math.pi))
        return np.concatenate([positions[start + 4:start + 6], [heading],
                               positions[self._joint_positions[WHEEL_COUNT:]]])

    def trunk_pose_from_plant(self, positions):
        """World pose of the trunk frame in a plant position vector (tilted or not).

        Args:
            positions: The plant's positions.

        Returns:
            The trunk frame's pose in the world.
        """
        start = self._base_positions
        quaternion = np.asarray(positions[start:start + 4], dtype=float)
        return RigidTransform(Quaternion(quaternion / np.linalg.norm(quaternion)), positions[start + 4:start + 7])

    def trunk_tilt_from_plant(self, positions):
        """The angle (rad) between the trunk's z axis and the vertical, in a plant position vector.

        Args:
            positions: The plant's positions.

        Returns:
            The tilt (rad).
        """
        w, x, y, z = np.asarray(positions[self._base_positions:self._base_positions + 4], dtype=float)
        cosine = (w * w - x * x - y * y + z * z) / (w * w + x * x + y * y + z * z)
        return math.acos(min(1.0, max(-1.0, cosine)))

    def wheel_angles_from_plant(self, positions):
        """The wheel joints' angles (rad), left then right, of a plant position vector.

        Args:
            positions: The plant's positions.

        Returns:
            (left, right) angles (rad).
        """
        return np.asarray(positions, dtype=float)[self._joint_positions[:WHEEL_COUNT]]

    def reduced_velocity_from_plant(self, velocities):
        """q̇_v = (ω_L, ω_R, q̇_m…) (rad/s) of a plant velocity vector: the joints' own rates.

        Args:
            velocities: The plant's generalized velocities.

        Returns:
            q̇_v.
        """
        return np.asarray(velocities, dtype=float)[self._joint_velocities]

    def joint_generalized_forces(self, generalized_forces):
        """The wheel and arm joints' rows of a generalized force vector, in the order of q̇_v (N·m).

        Args:
            generalized_forces: One entry per plant velocity.

        Returns:
            One entry per entry of q̇_v.
        """
        return np.asarray(generalized_forces)[self._joint_velocities]

    def dynamics_terms(self, plant_context, q, qdot_v):
        """The plant's generalized forces for the motion (q, q̇_v, q̈_v) as M K q̈_v + p − τ_g.

        The one place where stc-drake writes the equations of motion.

        Args:
            plant_context: A scratch plant context; its state is set to (q, v), v = K q̇_v.
            q: Configuration (m, rad).
            qdot_v: Reduced velocity q̇_v.

        Returns:
            (M K (plant velocities × nv), the velocity products p = M K̇ q̇_v + C v, and
            the gravity forces τ_g), with v = K q̇_v.
        """
        K = self.set_state(plant_context, q, qdot_v)
        plant = self.plant
        # Inverse dynamics of v̇ = K̇ q̇_v, without gravity, is M K̇ q̇_v + C v.
        products = plant.CalcInverseDynamics(plant_context, self.velocity_map_bias(q, qdot_v), self._no_forces)
        return plant.CalcMassMatrix(plant_context) @ K, products, plant.CalcGravityGeneralizedForces(plant_context)

    def inverse_dynamics(self, plant_context: Context, q: ArrayLike, qdot_v: ArrayLike, qddot_v: ArrayLike,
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
        K = self.set_state(plant_context, q, qdot_v)
        vdot = K @ np.asarray(qddot_v, dtype=float) + self.velocity_map_bias(q, qdot_v)
        plant = self.plant
        forces = (plant.CalcInverseDynamics(plant_context, vdot, self._no_forces)
                  - plant.CalcGravityGeneralizedForces(plant_context))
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
        wrenches = self.trunk_wrench_matrix(q, np.column_stack([MK, products, -gravity]))
        nv = self.reduced_velocity_count
        return wrenches[:, :nv], wrenches[:, nv], wrenches[:, nv + 1]

    def support_wrench(self, plant_context: Context, q: ArrayLike, qdot_v: ArrayLike,
                       qddot_v: ArrayLike, external_force: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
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
        forces = self.inverse_dynamics(plant_context, q, qdot_v, qddot_v, external_force)
        wrench = self.trunk_wrench_matrix(q, forces[:, np.newaxis])[:, 0]
        return wrench[:3], wrench[3:]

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
        torque, force = np.asarray(external_force[:3], dtype=float), np.asarray(external_force[3:], dtype=float)
        r = self.end_effector_position(plant_context) - np.array([q[0], q[1], self.trunk_height])
        base = np.zeros((3, self.reduced_velocity_count))  # (ẋ_t, ẏ_t, θ̇_t) per q̇_v: the wheels' block of K(q)
        base[:, :WHEEL_COUNT] = base_velocity_matrix(q[2], self.geometry)
        trunk_velocity = np.vstack([base[:2], np.zeros((1, self.reduced_velocity_count))])
        heading_rate = base[2]
        R_TW = world_to_trunk(q[2])
        share_force, share_moment = -R_TW @ force, -R_TW @ (torque + np.cross(r, force))
        z_cross = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
        f_cross = np.array([[0.0, -force[2], force[1]], [force[2], 0.0, -force[0]], [-force[1], force[0], 0.0]])
        rate = np.vstack([
            -np.outer(z_cross @ share_force, heading_rate),
            R_TW @ f_cross @ (task_jacobian - trunk_velocity) - np.outer(z_cross @ share_moment, heading_rate),
        ])
        return np.concatenate([share_force, share_moment]), rate

    # From the plant back to the trunk frame.

    def trunk_wrench_matrix(self, q, generalized_force_matrix):
        """(f, τ) in the trunk frame of each column of the base body's generalized forces.

        Drake orders a floating body's generalized forces as [τ; f], a moment about
        the body origin and a force, both in the world frame.

        Args:
            q: Configuration (m, rad).
            generalized_force_matrix: k columns of generalized forces (plant velocities × k).

        Returns:
            (6 × k) rows [f; τ], trunk frame.
        """
        start = self._base_velocities
        R_TW = world_to_trunk(q[2])
        rows = generalized_force_matrix[start:start + 6]
        return np.vstack([R_TW @ rows[3:], R_TW @ rows[:3]])

    def end_effector_position_at(self, q: ArrayLike) -> np.ndarray:
        """World position of the end-effector frame's origin (m) at configuration q.

        Args:
            q: Configuration (m, rad).

        Returns:
            The position (m), world frame.
        """
        plant_context = self.plant.CreateDefaultContext()
        self.plant.SetPositions(plant_context, self.plant_positions(q))
        return self.end_effector_position(plant_context)

    def end_effector_position(self, plant_context: Context) -> np.ndarray:
        """World position of the end-effector frame's origin (m) in a plant context.

        Args:
            plant_context: The plant context.

        Returns:
            The position (m), world frame.
        """
        return self.end_effector_frame.CalcPoseInWorld(plant_context).translation()

    def end_effector_jacobian(self, plant_context):
        """3 × plant-velocity Jacobian of the end-effector origin's world velocity.

        Args:
            plant_context: The plant context.

        Returns:
            The Jacobian.
        """
        world = self.plant.world_frame()
        return self.plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, self.end_effector_frame,
            np.zeros(3), world, world)

    def end_effector_spatial_jacobian(self, plant_context):
        """6 × plant-velocity Jacobian of the end-effector frame's spatial velocity [ω; v] in the world.

        Its transpose maps a spatial force [τ; f] at the frame's origin to generalized forces.

        Args:
            plant_context: The plant context.

        Returns:
            The Jacobian.
        """
        world = self.plant.world_frame()
        return self.plant.CalcJacobianSpatialVelocity(
            plant_context, JacobianWrtVariable.kV, self.end_effector_frame, np.zeros(3), world, world)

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
        force, moment = self.support_wrench(plant_context, q, rest, rest, external_force)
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

    def _find(self, field, kind, name):
        plant = self.plant
        if kind == "joint":  # a held joint's index is gone, its weld has a new one
            lookup, items = plant.GetJointByName, [plant.get_joint(i) for i in plant.GetJointIndices()]
        elif kind == "body":
            lookup, items = plant.GetBodyByName, [plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies())]
        else:
            lookup, items = plant.GetFrameByName, [plant.get_frame(FrameIndex(i)) for i in range(plant.num_frames())]
        names = [item.name() for item in items]
        if name not in names:
            raise ValueError(f"robot.{field}: the model has no {kind} named '{name}'; "
                             f"its {PLURALS[kind]} are {', '.join(sorted(set(names)))}")
        return lookup(name)

    def _one_dof_joint(self, field, name):
        joint = self._find(field, "joint", name)
        if joint.num_velocities() != 1:
            raise ValueError(f"robot.{field}: joint '{name}' must have one degree of freedom, "
                             f"it has {joint.num_velocities()}")
        return joint

    def _check_limits(self):
        """Every wheel and arm joint needs finite velocity and acceleration limits around 0."""
        joints = self.wheel_joints + self.arm_joints
        names = {joint.name() for joint in joints}
        for name, bound in self.description.acceleration_limits.items():
            if name not in names:
                raise ValueError(f"robot.acceleration_limits.{name}: not a wheel or arm joint of the robot "
                                 f"({', '.join(sorted(names))})")
            if not (math.isfinite(bound) and bound > 0):
                raise ValueError(f"robot.acceleration_limits.{name}: must be positive and finite, got {bound}")
        accelerations = self.acceleration_limits()
        for i, joint in enumerate(joints):
            low, high = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
            if not low <= high:
                raise ValueError(f"joint '{joint.name()}' of the model: position lower limit {low:.6g} "
                                 f"is above the upper limit {high:.6g}")
            for kind, limits in (("velocity", (joint.velocity_lower_limits()[0], joint.velocity_upper_limits()[0])),
                                 ("acceleration", (accelerations[0][i], accelerations[1][i]))):
                low, high = limits
                if not (np.isfinite(low) and np.isfinite(high) and low < 0 < high):
                    where = ("<limit velocity>" if kind == "velocity"
                             else f"drake:acceleration in the model file, or robot.acceleration_limits.{joint.name()}")
                    raise ValueError(
                        f"joint '{joint.name()}' of the model: {kind} limits must be finite with "
                        f"lower < 0 < upper, got [{low:.6g}, {high:.6g}] (set {where})")

    def _check_planned_joints(self):
        """Every moving joint of the robot is a wheel, an arm joint or held, and each has one role."""
        planned = [joint.name() for joint in self.wheel_joints + self.arm_joints]
        twice = sorted({name for name in planned if planned.count(name) > 1})
        if twice:
            raise ValueError(f"robot.arm_joints, robot.wheel_joints: {', '.join(twice)} named twice")
        for index in self.plant.GetJointIndices(self.base_body.model_instance()):
            joint = self.plant.get_joint(index)
            if joint.num_velocities() == 0 or joint.child_body().index() == self.base_body.index():
                continue
            if joint.name() not in planned:
                raise ValueError(
                    f"robot.held_joints: joint '{joint.name()}' of the model moves but is neither a wheel nor an "
                    "arm joint; plan it in robot.arm_joints or hold it (robot.held_joints: {name: position})")
            if not isinstance(joint, (RevoluteJoint, PrismaticJoint)):
                raise ValueError(f"robot.arm_joints: '{joint.name()}' is a {joint.type_name()} joint; "
                                 "the planner moves revolute and prismatic joints")

    def _read_base(self, inspector, description):
        """The BaseFromModel, or None without an inspector, or when the model cannot give it
        (a wheel or caster without a collision shape) but `description` gives it all."""
        if inspector is None:
            return None
        try:
            return read_base(self.plant, inspector, self.base_body, self.wheel_joints)
        except ValueError:
            given = (description.wheel_radius, description.half_track, description.axle_offset)
            if None in given or not description.support_polygon:
                raise
            return None

    def _resolved(self, description):
        """`description` with the base geometry and polygon the model gives filled in, and
        what it gives itself checked against the model's."""
        derived = self.from_model
        values = {}
        for name in ("wheel_radius", "half_track", "axle_offset"):
            given = getattr(description, name)
            if given is None and derived is None:
                raise ValueError(f"robot.{name}: not given, and the plant has no SceneGraph to read it from "
                                 "(give it, or pass the SceneGraph's model inspector)")
            if given is not None and derived is not None and abs(given - getattr(derived, name)) > GEOMETRY_TOLERANCE:
                raise ValueError(f"robot.{name}: {given:.6g} m, but the model's wheels give "
                                 f"{getattr(derived, name):.6g} m (leave it out to take the model's)")
            values[name] = getattr(derived, name) if given is None else float(given)
        polygon = description.support_polygon
        if not polygon:
            if derived is None:
                raise ValueError("robot.support_polygon: not given, and the plant has no SceneGraph to read it "
                                 "from (give it, or pass the SceneGraph's model inspector)")
            polygon = derived.support_polygon
        elif derived is not None and abs(_polygon(polygon).height - derived.ground_height) > GROUND_HEIGHT_TOLERANCE:
            raise ValueError(f"robot.support_polygon: its plane is at z = {_polygon(polygon).height:.6g} m in "
                             f"'{self.base_body.name()}', but the wheels touch the ground at "
                             f"z = {derived.ground_height:.6g} m")
        return dataclasses.replace(description, support_polygon=[list(map(float, v)) for v in polygon], **values)

    def _check_wheel_placement(self):
        """Without the model read, the wheel joints must sit where the given geometry puts them
        (read, the geometry given was checked against the model's in `_resolved`)."""
        if self.from_model is not None:
            return
        body = self.base_body
        expected = {0: self.geometry.half_track, 1: -self.geometry.half_track}
        for index, joint in enumerate(self.wheel_joints):
            x, y = wheel_axle(self.plant, body, joint)[:2]
            if (abs(x - self.geometry.axle_offset) > GEOMETRY_TOLERANCE
                    or abs(y - expected[index]) > GEOMETRY_TOLERANCE):
                raise ValueError(
                    f"robot.half_track, robot.axle_offset: wheel joint '{joint.name()}' sits at "
                    f"x = {x:.6g}, y = {y:.6g} m in "
                    f"'{body.name()}', but the base geometry puts it at "
                    f"x = {self.geometry.axle_offset:.6g}, y = {expected[index]:.6g} m "
                    "(axle_offset, ±half_track; the left wheel first)")


def _polygon(vertices):
    """The SupportPolygon of robot.support_polygon's vertices; its error names the field."""
    try:
        return SupportPolygon(vertices)
    except ValueError as error:
        raise ValueError(f"robot.support_polygon: {error}") from None


def _limits(joints, lower_name, upper_name):
    lower = np.array([getattr(j, lower_name)()[0] for j in joints])
    upper = np.array([getattr(j, upper_name)()[0] for j in joints])
    return lower, upper
