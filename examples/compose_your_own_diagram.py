"""Put the STC-QP controller, the base and the ZMP monitor into your own diagram.

Here the end effector slides 0.3 m sideways in 4 s, and the monitor's margin is
logged. Run: python examples/compose_your_own_diagram.py
"""

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, Multiplexer

from stc_drake import (
    ControllerConfig,
    EndEffectorPathSource,
    JointIntegrator,
    NonholonomicBase,
    PathConfig,
    RobotModel,
    StcQpController,
    ZmpMonitor,
    add_robot,
)

DURATION = 4.0  # s
PERIOD = 0.02  # s
Q0 = np.array([0.0, 0.0, 0.0, np.radians(30), np.radians(-20), np.radians(-90)])


def build():
    """Returns the diagram and its margin logger."""
    plant = MultibodyPlant(time_step=0.0)  # the robot's model, used by controller and monitor
    add_robot(plant)
    plant.Finalize()
    robot = RobotModel(plant)  # the reference robot's names, wheels and support polygon

    builder = DiagramBuilder()
    plant_context = plant.CreateDefaultContext()
    robot.set_state(plant_context, Q0, np.zeros(robot.reduced_velocity_count))
    path = builder.AddNamedSystem("path", EndEffectorPathSource(
        PathConfig(duration=DURATION, displacement=[0.0, 0.3, 0.0], lift=0.0),
        start=robot.end_effector_position(plant_context)))
    controller = builder.AddNamedSystem(
        "controller", StcQpController(robot, ControllerConfig(period=PERIOD), DURATION))
    base = builder.AddNamedSystem("base", NonholonomicBase(robot.geometry, Q0[:3], PERIOD))
    arm = builder.AddNamedSystem("arm", JointIntegrator(Q0[3:], PERIOD))
    monitor = builder.AddNamedSystem("monitor", ZmpMonitor(robot))
    split = builder.AddSystem(Demultiplexer([2, robot.arm_joint_count]))
    configuration = builder.AddSystem(Multiplexer([3, robot.arm_joint_count]))

    builder.Connect(path.get_position_output_port(), controller.get_end_effector_desired_position_input_port())
    builder.Connect(path.get_velocity_output_port(), controller.get_end_effector_desired_velocity_input_port())
    builder.Connect(controller.get_velocity_command_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(0), base.get_wheel_velocities_input_port())
    builder.Connect(split.get_output_port(1), arm.get_velocity_input_port())
    builder.Connect(base.get_pose_output_port(), configuration.get_input_port(0))
    builder.Connect(arm.get_position_output_port(), configuration.get_input_port(1))
    builder.Connect(configuration.get_output_port(), controller.get_configuration_input_port())
    builder.Connect(configuration.get_output_port(), monitor.get_configuration_input_port())
    builder.Connect(controller.get_velocity_command_output_port(), monitor.get_velocity_input_port())
    builder.Connect(controller.get_acceleration_output_port(), monitor.get_acceleration_input_port())
    margin_log = LogVectorOutput(monitor.get_margin_output_port(), builder, PERIOD)
    return builder.Build(), margin_log


def main():
    diagram, margin_log = build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(DURATION)
    margin = margin_log.FindLog(simulator.get_context()).data()[0]
    print(f"{margin.size} samples, stability margin from {margin.min() * 1e3:.1f} "
          f"to {margin.max() * 1e3:.1f} mm")
    return margin


if __name__ == "__main__":
    main()
