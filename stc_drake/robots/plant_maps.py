"""The maps between the planner's (q, q̇_v) and the plant's state and generalized forces.

q = (x_t, y_t, θ_t, q_m…) (m, rad) and q̇_v = (ω_L, ω_R, q̇_m…) (rad/s, m/s for a prismatic
joint) are the planner's. The plant's trunk is a free body: its positions are a quaternion and
the trunk origin's world position (m), its velocities [ω; v] and its generalized forces [τ; f]
are in the world frame; the support wrench rows [f; τ] are in the trunk frame.
"""

import math

import numpy as np
from numpy.typing import ArrayLike
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context

from stc_drake.geometry.differential_drive import (
    BASE_POSE_SIZE,
    WHEEL_COUNT,
    base_translation_bias,
    base_velocity,
    base_velocity_matrix,
)
from stc_drake.geometry.frames import world_to_trunk


class PlantMaps:
    """(q, q̇_v) into the plant's positions and velocities, and the plant's state and forces back.

    One of the classes `RobotModel` is assembled from. It relies on the model's `plant`,
    `geometry` and index layout: `_level_positions`, `_base_positions`, `_base_velocities`,
    `_base_rows`, `_wheel_positions`, `_arm_positions`, `_joint_positions`, `_joint_velocities`,
    `_velocity_map` and `_plant_velocity_count`.
    """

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
        positions = self._level_positions.copy()  # the trunk at its height, every joint at 0
        start = self._base_positions
        half_heading = 0.5 * q[2]
        positions[start] = math.cos(half_heading)
        positions[start + 3] = math.sin(half_heading)
        positions[start + 4] = q[0]
        positions[start + 5] = q[1]
        positions[self._wheel_positions] = wheel_angles
        positions[self._arm_positions] = q[BASE_POSE_SIZE:]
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

    def plant_velocities(self, q: ArrayLike, qdot_v: ArrayLike) -> np.ndarray:
        """K_plant(q) q̇_v, without forming K_plant: the plant's generalized velocities.

        Args:
            q: Configuration (m, rad).
            qdot_v: Reduced velocity q̇_v (rad/s, m/s for a prismatic joint).

        Returns:
            One entry per plant velocity.
        """
        velocities = np.zeros(self._plant_velocity_count)
        velocities[self._joint_velocities] = qdot_v
        velocities[self._base_rows] = base_velocity(q[2], qdot_v, self.geometry)
        return velocities

    def velocity_map_bias(self, q, qdot_v):
        """K̇_plant q̇_v: the plant's v̇ at zero q̈_v.

        Args:
            q: Configuration (m, rad).
            qdot_v: Reduced velocity q̇_v (rad/s, m/s for a prismatic joint).

        Returns:
            The plant's v̇, one entry per plant velocity.
        """
        return self.velocity_map_biases(q, (qdot_v,))[0]

    def velocity_map_biases(self, q, commands):
        """`velocity_map_bias` of several reduced velocities at once: only the base's
        translational acceleration (ẍ_t, ÿ_t) is not zero.

        Args:
            q: Configuration (m, rad).
            commands: One q̇_v per row (rad/s, m/s for a prismatic joint).

        Returns:
            The plant's v̇ at zero q̈_v, one row per command.
        """
        biases = np.zeros((len(commands), self._plant_velocity_count))
        start = self._base_velocities + 3  # ẍ_t, ÿ_t: the base's translational acceleration
        for bias, command in zip(biases, commands):  # a few commands: scalars are quicker than arrays of them
            bias[start], bias[start + 1] = base_translation_bias(q[2], command, self.geometry)
        return biases

    def set_state(self, plant_context: Context, q: ArrayLike, qdot_v: ArrayLike,
                  velocity_map: np.ndarray | None = None) -> np.ndarray:
        """Puts configuration q and reduced velocity q̇_v into a plant context.

        Args:
            plant_context: The plant context to set.
            q: Configuration (m, rad).
            qdot_v: Reduced velocity q̇_v.
            velocity_map: K_plant(q) when the caller has it already; None makes it.

        Returns:
            K_plant(q), the velocity map used.
        """
        K = self.velocity_map(q) if velocity_map is None else velocity_map
        self.plant.SetPositionsAndVelocities(
            plant_context, np.concatenate([self.plant_positions(q), K @ np.asarray(qdot_v, dtype=float)]))
        return K

    # From the plant back to q, q̇_v and the trunk frame.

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
        wrenches = np.empty((6, rows.shape[1]))
        np.matmul(R_TW, rows[3:], out=wrenches[:3])
        np.matmul(R_TW, rows[:3], out=wrenches[3:])
        return wrenches
