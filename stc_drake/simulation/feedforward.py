"""The feed-forward actuator torques of the commanded motion, held over each control period.

The torques (N·m, N for a prismatic joint) are in the plant's actuator order: the joint rows
of the whole robot's inverse dynamics, gravity included, less what a constant force [τ; f]
on the end effector (world frame, at its origin; N·m, N) supplies (`contact.actuator_torques`).
"""

import numpy as np
from numpy.typing import ArrayLike
from pydrake.systems.framework import Context, InputPort, LeafSystem, OutputPort

from stc_drake.planning.ground_forces import GroundContacts
from stc_drake.planning.ports import eval_finite_inputs
from stc_drake.planning.scratch import Scratch
from stc_drake.simulation.contact import actuator_torques


class InverseDynamicsFeedforward(LeafSystem):
    """Actuator torques (N·m, the plant's actuator order) for the commanded motion.

    Inputs `configuration` q (m, rad) of the robot as it is, and the planner's
    `velocity_command` (rad/s) and `acceleration` (rad/s²). Every control
    period, one plant step after the planner's update so that it sees the new
    command, the output `actuation` is set to the joint rows of the whole
    robot's inverse dynamics, gravity included, less what a constant
    `external_force` [τ; f] on the end effector (world frame) supplies, and held.

    Args:
        robot: The RobotModel.
        actuator_matrix: P of `actuator_order`.
        period: The control period (s).
        time_step: The plant's time step (s), by which the update follows the planner's.
        external_force: The constant [τ; f] (N·m, N) on the end effector, or None.

    .. pydrake_system::

        name: InverseDynamicsFeedforward
        input_ports:
        - configuration
        - velocity_command
        - acceleration
        output_ports:
        - actuation
    """

    def __init__(self, robot, actuator_matrix: ArrayLike, period: float, time_step: float,
                 external_force: ArrayLike | None = None):
        super().__init__()
        self._robot = robot
        self._external_force = None if external_force is None else np.asarray(external_force, dtype=float)
        self._actuator_matrix = np.asarray(actuator_matrix, dtype=float)
        self._contacts = GroundContacts.of(robot.polygon, robot.geometry)  # a constant of the robot
        nv = robot.reduced_velocity_count
        self._configuration_input = self.DeclareVectorInputPort("configuration", robot.configuration_size)
        self._velocity_input = self.DeclareVectorInputPort("velocity_command", nv)
        self._acceleration_input = self.DeclareVectorInputPort("acceleration", nv)
        self._torque_state = self.DeclareDiscreteState(self._actuator_matrix.shape[0])
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self.DeclarePeriodicDiscreteUpdateEvent(period, time_step, self._update)
        self.DeclareStateOutputPort("actuation", self._torque_state)
        self._plant_context = Scratch(self, "plant context", robot.plant.CreateDefaultContext)

    def get_configuration_input_port(self) -> InputPort:
        return self._configuration_input

    def get_velocity_command_input_port(self) -> InputPort:
        return self._velocity_input

    def get_acceleration_input_port(self) -> InputPort:
        return self._acceleration_input

    def get_actuation_output_port(self) -> OutputPort:
        return self.GetOutputPort("actuation")

    def torques(self, plant_context: Context, q: ArrayLike, qdot_v: ArrayLike, qddot_v: ArrayLike) -> np.ndarray:
        """The actuator torques (N·m) of the motion (q, q̇_v, q̈_v).

        Args:
            plant_context: Scratch context of the robot's plant (its state is overwritten).
            q: The configuration (m, rad).
            qdot_v: q̇_v (rad/s).
            qddot_v: q̈_v (rad/s²).

        Returns:
            The torques (N·m), in the plant's actuator order (`actuator_torques`).
        """
        return actuator_torques(self._robot, self._actuator_matrix, plant_context, q, qdot_v, qddot_v,
                                external_force=self._external_force, contacts=self._contacts)

    def _update(self, context, discrete_state):
        q, qdot_v, qddot_v = eval_finite_inputs(
            self, context, (self._configuration_input, self._velocity_input, self._acceleration_input))
        plant_context = self._plant_context.get(context)
        discrete_state.get_mutable_vector(self._torque_state).SetFromVector(
            self.torques(plant_context, q, qdot_v, qddot_v))
