"""Where the end effector is and how fast it moves: its world position (m) and its
Jacobians per plant velocity, of its origin's velocity (m/s) and of its spatial velocity
[ω; v] (rad/s, m/s), all in the world frame."""

import numpy as np
from numpy.typing import ArrayLike
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import Context


class EndEffectorKinematics:
    """The end-effector frame's world position and Jacobians.

    One of the classes `RobotModel` is assembled from. It relies on the model's `plant`,
    `end_effector_frame` and `plant_positions` (`PlantMaps`).
    """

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
