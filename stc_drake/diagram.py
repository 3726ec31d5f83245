"""The STC-QP planner and the robot it moves, wired into one Drake Diagram.

    end_effector_path ──▶ stc_controller ──▶ split ──▶ base ─┐
                               ▲     │         └──▶ arm ─────┤
                               │     ▼                        ▼
                               └── configuration ◀──────── (mux)
                                        │
                          zmp_monitor ◀─┴─▶ plant_positions ─▶ geometry ─▶ scene_graph

The motion is kinematic: the base and the arm integrate the controller's
held velocity command exactly. The MultibodyPlant (`StcDiagram.plant`) is the
robot's model for the controller and the monitor and the source of its
geometry; it has no state of its own in the diagram, so nothing integrates a
free-falling robot beside the planned motion.
"""

import warnings

import numpy as np
from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, Multiplexer
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from stc_drake.base import NonholonomicBase
from stc_drake.controller import StcQpController
from stc_drake.integrators import JointIntegrator
from stc_drake.kinematics import BASE_POSE_SIZE, WHEEL_COUNT
from stc_drake.model import add_robot
from stc_drake.monitor import ZmpMonitor
from stc_drake.path import CosinePath, EndEffectorPathSource
from stc_drake.robot import RobotModel
from stc_drake.validation import ScenarioError, check_against_model, check_scenario_values
from stc_drake.visualization import DESIRED_PATH_COLOUR, StabilityVisualizer, draw_path

PATH_DRAWING_SAMPLES = 200
CAMERA_OFFSET = np.array([-0.6, -2.2, 1.2])  # m, from the middle of the path


class UnstableStartWarning(UserWarning):
    """The scenario starts with the zero-moment point outside the support polygon."""


def load_robot(scenario, scene_graph=None):
    """A finalized plant of the scenario's robot and its RobotModel.

    Raises ScenarioError if the model cannot be loaded or does not match the
    scenario's robot description.
    """
    plant = MultibodyPlant(time_step=0.0)
    plant.set_name("plant")
    if scene_graph is not None:
        plant.RegisterAsSourceForSceneGraph(scene_graph)
    try:
        add_robot(plant, scenario.model_url)
    except ValueError as error:
        raise ScenarioError(f"model_url: {error}") from None
    plant.Finalize()
    try:
        return RobotModel(plant, scenario.robot)
    except ValueError as error:
        raise ScenarioError(str(error)) from None


class PlantPositions(LeafSystem):
    """The plant's position vector from `configuration` q and `wheel_angles` (rad)."""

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


class StcDiagram(Diagram):
    """The whole planner for one scenario; `Simulator(diagram).AdvanceTo(T)` runs it.

    Attributes: scenario, robot (RobotModel), plant, scene_graph, and the
    named subsystems path, controller, base, arm, monitor; `loggers` maps a
    signal name to its VectorLogSink. Given a Meshcat, the diagram also draws
    the robot, its support polygon, the ZMP and the desired end-effector path.
    """

    def __init__(self, scenario, meshcat=None):
        super().__init__()
        check_scenario_values(scenario)
        self.scenario = scenario
        builder = DiagramBuilder()
        self.scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
        self.robot = load_robot(scenario, self.scene_graph)
        self.plant = self.robot.plant
        robot, period = self.robot, scenario.controller.period
        check_against_model(scenario, robot)
        q0 = scenario.initial_configuration()

        plant_context = self._plant_context_at(q0)
        start = robot.end_effector_position(plant_context)
        try:
            path = EndEffectorPathSource(scenario.path, start)
            controller = StcQpController(robot, scenario.controller, scenario.path.duration)
            monitor = ZmpMonitor(robot, scenario.monitor)
        except ValueError as error:
            raise ScenarioError(str(error)) from None
        at_rest = np.zeros(robot.reduced_velocity_count)
        self.initial_margin = monitor.evaluate(plant_context, q0, at_rest, at_rest).margin
        if self.initial_margin <= 0:
            self._report_unstable_start()
        self.path = builder.AddNamedSystem("end_effector_path", path)
        self.controller = builder.AddNamedSystem("stc_controller", controller)
        self.base = builder.AddNamedSystem(
            "base", NonholonomicBase(robot.geometry, q0[:BASE_POSE_SIZE], period))
        self.arm = builder.AddNamedSystem("arm", JointIntegrator(q0[BASE_POSE_SIZE:], period))
        self.monitor = builder.AddNamedSystem("zmp_monitor", monitor)
        split = builder.AddNamedSystem(
            "split_command", Demultiplexer([WHEEL_COUNT, robot.arm_joint_count]))
        mux = builder.AddNamedSystem(
            "configuration", Multiplexer([BASE_POSE_SIZE, robot.arm_joint_count]))
        positions = builder.AddNamedSystem("plant_positions", PlantPositions(robot))
        geometry = builder.AddNamedSystem("geometry_poses", MultibodyPositionToGeometryPose(self.plant))

        controller, monitor = self.controller, self.monitor
        command = controller.get_velocity_command_output_port()
        configuration = mux.get_output_port(0)
        builder.Connect(self.path.get_position_output_port(),
                        controller.get_end_effector_desired_position_input_port())
        builder.Connect(self.path.get_velocity_output_port(),
                        controller.get_end_effector_desired_velocity_input_port())
        builder.Connect(command, split.get_input_port(0))
        builder.Connect(split.get_output_port(0), self.base.get_wheel_velocities_input_port())
        builder.Connect(split.get_output_port(1), self.arm.get_velocity_input_port())
        builder.Connect(self.base.get_pose_output_port(), mux.get_input_port(0))
        builder.Connect(self.arm.get_position_output_port(), mux.get_input_port(1))
        builder.Connect(configuration, controller.get_configuration_input_port())
        builder.Connect(configuration, monitor.get_configuration_input_port())
        builder.Connect(command, monitor.get_velocity_input_port())
        builder.Connect(controller.get_acceleration_output_port(), monitor.get_acceleration_input_port())
        builder.Connect(controller.get_status_output_port(), monitor.get_controller_status_input_port())
        builder.Connect(configuration, positions.get_input_port(0))
        builder.Connect(self.base.get_wheel_angles_output_port(), positions.get_input_port(1))
        builder.Connect(positions.get_output_port(0), geometry.get_input_port())
        builder.Connect(geometry.get_output_port(),
                        self.scene_graph.get_source_pose_port(self.plant.get_source_id()))

        signals = {
            "q": configuration,
            "qdot_v": command,
            "u": monitor.get_stability_twists_output_port(),
            "u_predicted": controller.get_predicted_stability_twists_output_port(),
            "zmp": monitor.get_zmp_output_port(),
            "margin": monitor.get_margin_output_port(),
            "replan": monitor.get_replan_output_port(),
            "status": controller.get_status_output_port(),
            "ee_desired": self.path.get_position_output_port(),
            "wheel_angles": self.base.get_wheel_angles_output_port(),
        }
        self.loggers = {}
        for name, port in signals.items():
            logger = LogVectorOutput(port, builder, scenario.log_period)
            logger.set_name(f"log_{name}")
            self.loggers[name] = logger
            builder.ExportOutput(port, name)
        builder.ExportOutput(self.scene_graph.get_query_output_port(), "query_object")
        if meshcat is not None:
            self._add_meshcat(builder, meshcat, configuration, start)
        builder.BuildInto(self)

    def _add_meshcat(self, builder, meshcat, configuration, start):
        period = self.scenario.log_period
        MeshcatVisualizer.AddToBuilder(
            builder, self.scene_graph, meshcat, MeshcatVisualizerParams(publish_period=period))
        stability = builder.AddNamedSystem(
            "stability_visualizer", StabilityVisualizer(meshcat, self.robot, period))
        builder.Connect(configuration, stability.get_configuration_input_port())
        builder.Connect(self.monitor.get_zmp_output_port(), stability.get_zmp_input_port())
        path = CosinePath(self.scenario.path, start)
        times = np.linspace(0.0, path.duration, PATH_DRAWING_SAMPLES)
        points = np.array([path.position(t) for t in times])
        draw_path(meshcat, "desired_path", points, DESIRED_PATH_COLOUR)
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        meshcat.SetCameraPose(centre + CAMERA_OFFSET, [centre[0], centre[1], 0.3])

    def _report_unstable_start(self):
        message = ("the initial configuration is not stable: its zero-moment point lies outside "
                   f"the support polygon (stability margin {1e3 * self.initial_margin:.1f} mm)")
        if self.scenario.controller.enforce_stc:
            message += (", and no command keeps the ZMP inside from there: the controller brakes with the "
                        "least tipping (expect LEAST_TIPPING_STOP periods)")
        warnings.warn(UnstableStartWarning(message), stacklevel=4)

    def _plant_context_at(self, q):
        plant_context = self.plant.CreateDefaultContext()
        self.robot.set_state(plant_context, q, np.zeros(self.robot.reduced_velocity_count))
        return plant_context


def build_diagram(scenario, meshcat=None):
    """The StcDiagram of `scenario`; its default context holds the initial state.

    Pass a Meshcat to watch the run or record it.
    """
    return StcDiagram(scenario, meshcat)
