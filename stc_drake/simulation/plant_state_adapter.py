"""The planner's view of a plant's state: its configuration, reduced velocity and wheel angles.

q = (x_t, y_t, θ_t, q_m…) is the trunk origin's ground position (m) and the heading of its x
axis (rad) in the world frame, then the arm joints (rad, m); q̇_v and the wheel angles are the
joints' own (rad/s, rad).
"""

import numpy as np
from numpy.typing import ArrayLike
from pydrake.systems.framework import InputPort, LeafSystem, OutputPort

from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.planning.ports import eval_finite_inputs


class PlantStateAdapter(LeafSystem):
    """The planner's view of a plant's state.

    Input `plant_state` [positions; velocities] of the plant `robot` (a
    RobotModel of it) describes. Outputs `configuration` q = (x_t, y_t, θ_t,
    q_m…) (m, rad), `velocity` q̇_v (rad/s) and `wheel_angles` (rad). The
    heading is the trunk x axis's, on the branch that the wheels' odometry from
    `initial_heading` (rad) points to, so it runs on past ±π as the planner's
    does, whatever the wheels slip (up to half a turn).

    Args:
        robot: The RobotModel of the plant.
        initial_heading: θ_t at the start (rad), from which the odometry counts.
        initial_wheel_angles: The wheel angles at the start (rad).

    .. pydrake_system::

        name: PlantStateAdapter
        input_ports:
        - plant_state
        output_ports:
        - configuration
        - velocity
        - wheel_angles
    """

    def __init__(self, robot, initial_heading: float = 0.0, initial_wheel_angles: ArrayLike = (0.0, 0.0)):
        super().__init__()
        self._robot = robot
        self._initial_heading = float(initial_heading)
        self._initial_wheel_angles = np.asarray(initial_wheel_angles, dtype=float)
        plant = robot.plant
        self._state_input = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self._positions = plant.num_positions()
        ticket = {self._state_input.ticket()}
        self.DeclareVectorOutputPort("configuration", robot.configuration_size, self._calc_configuration, ticket)
        self.DeclareVectorOutputPort("velocity", robot.reduced_velocity_count, self._calc_velocity, ticket)
        self.DeclareVectorOutputPort("wheel_angles", WHEEL_COUNT, self._calc_wheel_angles, ticket)

    def get_plant_state_input_port(self) -> InputPort:
        return self._state_input

    def get_configuration_output_port(self) -> OutputPort:
        return self.GetOutputPort("configuration")

    def get_velocity_output_port(self) -> OutputPort:
        return self.GetOutputPort("velocity")

    def get_wheel_angles_output_port(self) -> OutputPort:
        return self.GetOutputPort("wheel_angles")

    def configuration(self, positions: ArrayLike) -> np.ndarray:
        """q of a plant position vector.

        Args:
            positions: The plant's positions.

        Returns:
            q = (x_t, y_t, θ_t, q_m…) (m, rad), θ_t on the odometry's branch.
        """
        robot = self._robot
        turned = robot.wheel_angles_from_plant(positions) - self._initial_wheel_angles
        geometry = robot.geometry
        odometry = self._initial_heading + geometry.wheel_radius * (turned[1] - turned[0]) / (2 * geometry.half_track)
        return robot.configuration_from_plant(positions, heading_near=odometry)

    def _state(self, context):
        (state,) = eval_finite_inputs(self, context, (self._state_input,))
        return state

    def _calc_configuration(self, context, output):
        output.SetFromVector(self.configuration(self._state(context)[:self._positions]))

    def _calc_velocity(self, context, output):
        output.SetFromVector(self._robot.reduced_velocity_from_plant(self._state(context)[self._positions:]))

    def _calc_wheel_angles(self, context, output):
        output.SetFromVector(self._robot.wheel_angles_from_plant(self._state(context)[:self._positions]))
