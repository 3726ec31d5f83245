"""Put the STC planner into your own diagram: your path, the robot on contact physics.

Here the end effector slides 0.3 m sideways in 4 s along a path of your own
(a TrajectorySource), the planner drives a dynamic plant standing on the
ground, and the monitor's margin and the ground's normal forces are logged.
Run: python examples/compose_your_own_diagram.py
"""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from stc_drake import ControllerConfig, Scenario, SimulationConfig, add_contact_robot, add_stc_planner, load_robot

DURATION = 4.0  # s
PERIOD = 0.02  # s
SCENARIO = Scenario(  # the reference robot, where it starts and how it is simulated
    initial_arm_deg=[30.0, -20.0, -90.0],
    controller=ControllerConfig(period=PERIOD),
    simulation=SimulationConfig(mode="contact", time_step=0.001, friction=0.9))


def build():
    """Returns the diagram and its margin and normal-force loggers."""
    robot = load_robot(SCENARIO)  # the planner's model of the robot (a RobotModel)
    start = robot.end_effector_position_at(SCENARIO.initial_configuration())
    path = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        [0.0, DURATION], np.column_stack([start, start + [0.0, 0.3, 0.0]]), np.zeros(3), np.zeros(3))

    builder = DiagramBuilder()
    source = builder.AddNamedSystem("my_path", TrajectorySource(path, output_derivative_order=1))
    split = builder.AddNamedSystem("position_and_velocity", Demultiplexer([3, 3]))
    planner = add_stc_planner(builder, robot, SCENARIO.controller, duration=DURATION)
    robot_ports, _, _ = add_contact_robot(
        builder, scenario=SCENARIO, model=robot, command=planner.get_velocity_command_output_port(),
        acceleration=planner.get_acceleration_output_port())

    builder.Connect(source.get_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(0), planner.get_end_effector_desired_position_input_port())
    builder.Connect(split.get_output_port(1), planner.get_end_effector_desired_velocity_input_port())
    builder.Connect(robot_ports.configuration, planner.get_configuration_input_port())
    builder.Connect(robot_ports.velocity, planner.get_velocity_input_port())
    margin_log = LogVectorOutput(planner.get_margin_output_port(), builder, PERIOD)
    forces_log = LogVectorOutput(robot_ports.signals["normal_forces"], builder, PERIOD)
    return builder.Build(), margin_log, forces_log


def main():
    diagram, margin_log, forces_log = build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(DURATION)
    context = simulator.get_context()
    margin = margin_log.FindLog(context).data()[0]
    forces = forces_log.FindLog(context).data()
    print(f"{margin.size} samples, stability margin from {margin.min() * 1e3:.1f} "
          f"to {margin.max() * 1e3:.1f} mm, least normal force on a support {forces.min():.1f} N")
    return margin, forces


if __name__ == "__main__":
    main()
