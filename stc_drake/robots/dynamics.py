"""The robot's equations of motion in q̇_v, and the support wrench they ask of the ground.

Generalized forces are the plant's, one entry per plant velocity (N, N·m; the trunk's as
[τ; f] in the world frame). The support wrench (f, τ) is in the trunk frame, about the
trunk origin (N, N·m). A force on the end effector is a spatial force [τ; f] at its origin,
in the world frame (N·m, N).
"""

import math

import numpy as np
from numpy.typing import ArrayLike
from pydrake.systems.framework import Context

from stc_drake.geometry.differential_drive import WHEEL_COUNT, base_velocity_matrix
from stc_drake.geometry.frames import cross_matrix, world_to_trunk


class RobotDynamics:
    """The generalized forces a motion (q, q̇_v, q̈_v) needs, and the support wrench (paper eq. 5).

    One of the classes `RobotModel` is assembled from. It relies on the model's `plant`,
    `geometry`, `reduced_velocity_count`, `trunk_height`, `_base_velocities`, `_no_forces` and
    `_gravity_as_base_acceleration`, on the maps of `PlantMaps` (`set_state`,
    `plant_positions`, `plant_velocities`, `velocity_map_bias`, `trunk_wrench_matrix`) and
    on `EndEffectorKinematics` (`end_effector_position`, `end_effector_spatial_jacobian`).
    """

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
