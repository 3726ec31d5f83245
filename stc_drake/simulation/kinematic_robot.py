"""The robot moved kinematically: the held velocity command integrated exactly.

    velocity_command ─▶ split ─▶ base ─┐
                          └──▶ arm ────┴─▶ configuration ─▶ plant_positions ─▶ geometry ─▶ scene_graph

The MultibodyPlant here is the robot's model and the source of its geometry;
it has no state of its own in the diagram, so nothing integrates a free-falling
robot beside the planned motion.
"""

from dataclasses import dataclass

from numpy.typing import ArrayLike
from pydrake.geometry import SceneGraph
from pydrake.systems.framework import DiagramBuilder, LeafSystem, OutputPort
from pydrake.systems.primitives import Demultiplexer, Multiplexer
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from stc_drake.geometry.differential_drive import BASE_POSE_SIZE, WHEEL_COUNT
from stc_drake.planning.names import system_prefix
from stc_drake.robots.robot_model import RobotModel
from stc_drake.simulation.integrators import JointIntegrator, NonholonomicBase


@dataclass
class RobotPorts:
    """What a simulated robot offers the planner and the logs.

    Attributes:
        configuration: The output port of its configuration q.
        velocity: The output port of its reduced velocity q̇_v.
        wheel_angles: The output port of its wheel angles.
        signals: Further output ports to log, by name.
        measured_configuration: Where the planner reads q, if not from `configuration` (a
            noisy or late measurement of it).
        measured_velocity: Where the planner reads q̇_v, if not from `velocity`.
        trunk_tilt: The trunk's tilt as an IMU measures it (`imu.TrunkImu`), or None for a
            robot that cannot tilt.
    """

    configuration: OutputPort
    velocity: OutputPort
    wheel_angles: OutputPort
    signals: dict
    measured_configuration: OutputPort | None = None
    measured_velocity: OutputPort | None = None
    trunk_tilt: OutputPort | None = None


class PlantPositions(LeafSystem):
    """The plant's position vector from `configuration` q and `wheel_angles` (rad).

    Args:
        robot: The RobotModel whose plant's positions are output.

    .. pydrake_system::

        name: PlantPositions
        input_ports:
        - configuration
        - wheel_angles
        output_ports:
        - positions
    """

    def __init__(self, robot):
        super().__init__()
        self._robot = robot
        self._configuration_input = self.DeclareVectorInputPort("configuration", robot.configuration_size)
        self._wheel_input = self.DeclareVectorInputPort("wheel_angles", WHEEL_COUNT)
        self.DeclareVectorOutputPort(
            "positions", robot.plant.num_positions(), self._calc,
            prerequisites_of_calc={self._configuration_input.ticket(), self._wheel_input.ticket()})

    def _calc(self, context, output):
        output.SetFromVector(self._robot.plant_positions(
            self._configuration_input.Eval(context), self._wheel_input.Eval(context)))


def add_geometry_poses(builder, robot, scene_graph, configuration, wheel_angles, *, prefix=""):
    """Places `robot`'s geometry in `scene_graph` at the `configuration` q and `wheel_angles`.

    The trunk is level on the ground.

    Args:
        builder: The DiagramBuilder to add the systems to.
        robot: The RobotModel.
        scene_graph: The SceneGraph where its plant is registered.
        configuration: The output port of q.
        wheel_angles: The output port of the wheel angles (rad).
        prefix: Prefixed to the names of the systems added (`plant_positions`, `geometry_poses`).
    """
    positions = builder.AddNamedSystem(prefix + "plant_positions", PlantPositions(robot))
    geometry = builder.AddNamedSystem(prefix + "geometry_poses", MultibodyPositionToGeometryPose(robot.plant))
    builder.Connect(configuration, positions.get_input_port(0))
    builder.Connect(wheel_angles, positions.get_input_port(1))
    builder.Connect(positions.get_output_port(0), geometry.get_input_port())
    builder.Connect(geometry.get_output_port(), scene_graph.get_source_pose_port(robot.plant.get_source_id()))


def add_kinematic_robot(builder: DiagramBuilder, robot: RobotModel, scene_graph: SceneGraph | None, q0: ArrayLike,
                        period: float, command: OutputPort, *,
                        name: str | None = None) -> tuple[RobotPorts, NonholonomicBase, JointIntegrator]:
    """Adds the base and arm integrators that move `robot` from q0, and the plant's geometry poses.

    Args:
        builder: The DiagramBuilder to add the systems to.
        robot: A RobotModel whose plant is registered with `scene_graph`.
        scene_graph: The SceneGraph, in `builder`, to place the robot's geometry in (for
            obstacles or a visualizer); None places none.
        q0: The initial configuration (m, rad).
        period: The control period (s), at which the integrators sample.
        command: The output port of the held velocity command q̇_v (rad/s).
        name: Prefixed, as "NAME.", to the names of the systems added, so that several robots
            share one diagram (`system_prefix`); None for none.

    Returns:
        (RobotPorts, base, arm): the robot's ports, its NonholonomicBase and JointIntegrator.
    """
    prefix = system_prefix(name)
    base = builder.AddNamedSystem(prefix + "base", NonholonomicBase(robot.geometry, q0[:BASE_POSE_SIZE], period))
    arm = builder.AddNamedSystem(prefix + "arm", JointIntegrator(q0[BASE_POSE_SIZE:], period))
    split = builder.AddNamedSystem(prefix + "split_command", Demultiplexer([WHEEL_COUNT, robot.arm_joint_count]))
    mux = builder.AddNamedSystem(prefix + "configuration", Multiplexer([BASE_POSE_SIZE, robot.arm_joint_count]))
    builder.Connect(command, split.get_input_port(0))
    builder.Connect(split.get_output_port(0), base.get_wheel_velocities_input_port())
    builder.Connect(split.get_output_port(1), arm.get_velocity_input_port())
    builder.Connect(base.get_pose_output_port(), mux.get_input_port(0))
    builder.Connect(arm.get_position_output_port(), mux.get_input_port(1))
    if scene_graph is not None:
        add_geometry_poses(builder, robot, scene_graph, mux.get_output_port(0), base.get_wheel_angles_output_port(),
                           prefix=prefix)
    ports = RobotPorts(configuration=mux.get_output_port(0), velocity=command,
                       wheel_angles=base.get_wheel_angles_output_port(), signals={})
    return ports, base, arm
