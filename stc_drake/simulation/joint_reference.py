"""The actuators' desired state: the motion the planner commands, integrated from its q̈_v.

The state [q_d; v_d] (rad and rad/s; m and m/s for a prismatic joint) is in the plant's
actuator order; the planner's q̈_v (rad/s²) is in the order of q̇_v (wheels, then arm joints).
"""

import numpy as np
from numpy.typing import ArrayLike
from pydrake.systems.framework import Diagram, DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    DiscreteTimeIntegrator,
    Gain,
    MatrixGain,
    Multiplexer,
)


class JointReference(Diagram):
    """The actuators' desired state: the motion the planner commands.

    Input `acceleration` (rad/s², order of q̇_v): the planner's q̈_v, held over
    each control period, which takes the joint rates from the last command to
    the new one at constant acceleration. The desired rates integrate it from
    rest and the desired positions integrate them from `initial_positions`
    (rad), each one plant step ahead, since the plant's implicit PD compares
    them with the state at the end of its step. (A rate reference that jumps
    to each new command would make the robot's acceleration an impulse at the
    start of every period, unlike the planned motion its ZMP was computed for.)
    Output `desired_state` [q_d; v_d] in the plant's actuator order. Built of
    Drake primitives only, so nothing of it runs in Python at each plant step.

    Args:
        initial_positions: The joints' positions at the start (rad, order of q̇_v).
        time_step: The plant's time step (s), the integrators' too.
        actuator_matrix: P of `actuator_order`, from the order of q̇_v to the actuators'.

    .. pydrake_system::

        name: JointReference
        input_ports:
        - acceleration
        output_ports:
        - desired_state
    """

    def __init__(self, initial_positions: ArrayLike, time_step: float, actuator_matrix: ArrayLike):
        super().__init__()
        initial_positions = np.asarray(initial_positions, dtype=float)
        n = initial_positions.size
        builder = DiagramBuilder()
        rates = builder.AddNamedSystem("rates", DiscreteTimeIntegrator(n, time_step))
        positions = builder.AddNamedSystem("positions", DiscreteTimeIntegrator(n, time_step))
        rate_step = builder.AddNamedSystem("rate_step_ahead", Gain(time_step, n))
        position_step = builder.AddNamedSystem("position_step_ahead", Gain(time_step, n))
        start = builder.AddNamedSystem("initial_positions", ConstantVectorSource(initial_positions))
        desired_rates = builder.AddNamedSystem("desired_rates", Adder(2, n))
        desired_positions = builder.AddNamedSystem("desired_positions", Adder(3, n))
        state = builder.AddNamedSystem("state", Multiplexer([n, n]))
        to_actuators = builder.AddNamedSystem("to_actuators", MatrixGain(np.kron(np.eye(2), actuator_matrix)))
        acceleration = builder.ExportInput(rates.get_input_port(), "acceleration")
        builder.ConnectInput(acceleration, rate_step.get_input_port())
        builder.Connect(rates.get_output_port(), positions.get_input_port())
        builder.Connect(rates.get_output_port(), position_step.get_input_port())
        builder.Connect(rates.get_output_port(), desired_rates.get_input_port(0))
        builder.Connect(rate_step.get_output_port(), desired_rates.get_input_port(1))
        builder.Connect(start.get_output_port(), desired_positions.get_input_port(0))
        builder.Connect(positions.get_output_port(), desired_positions.get_input_port(1))
        builder.Connect(position_step.get_output_port(), desired_positions.get_input_port(2))
        builder.Connect(desired_positions.get_output_port(), state.get_input_port(0))
        builder.Connect(desired_rates.get_output_port(), state.get_input_port(1))
        builder.Connect(state.get_output_port(), to_actuators.get_input_port())
        builder.ExportOutput(to_actuators.get_output_port(), "desired_state")
        builder.BuildInto(self)

    def get_acceleration_input_port(self) -> InputPort:
        return self.GetInputPort("acceleration")

    def get_desired_state_output_port(self) -> OutputPort:
        return self.GetOutputPort("desired_state")
