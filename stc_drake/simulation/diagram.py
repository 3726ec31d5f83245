"""The STC-QP planner and the robot it moves, wired into one Drake Diagram.

    stc_planner (path, controller, monitor) ──velocity_command──▶ robot
          ▲                                                          │
          └────────── configuration, velocity ◀─────────────────────┘

The robot is kinematic (`kinematic_robot`: the held command integrated
exactly) or, in contact mode, a dynamic plant standing on the ground
(`contact_robot`). The planner's MultibodyPlant (`StcDiagram.plant`) is the
robot's model for the controller and the monitor; in kinematic mode it is also
the source of the robot's geometry.
"""

import warnings

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, SceneGraph
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from stc_drake.planning.clearance import least_clearance
from stc_drake.simulation.contact_robot import add_contact_robot
from stc_drake.simulation.kinematic_robot import add_geometry_poses, add_kinematic_robot
from stc_drake.robots.model_files import load_robot
from stc_drake.planning.path import CosinePath
from stc_drake.planning.planner import add_stc_planner
from stc_drake.config.scenario import Scenario
from stc_drake.simulation.signals import PLANT_STATE, signals
from stc_drake.config.schema import ScenarioError, check_against_model, check_scenario_values
from stc_drake.simulation.visualization import DESIRED_PATH_COLOUR, StabilityVisualizer, draw_path

PATH_DRAWING_SAMPLES = 200
CAMERA_OFFSET = np.array([-0.6, -2.2, 1.2])  # m, from the middle of the path


class UnstableStartWarning(UserWarning):
    """The scenario starts with the zero-moment point outside the support polygon, or nearer an
    obstacle than the safety distance."""


class StcDiagram(Diagram):
    """The whole planner for one scenario; `Simulator(diagram).AdvanceTo(scenario.end_time)`
    runs it (`simulate` does, and collects the logs).

    Attributes: scenario; robot (the planner's RobotModel) and its plant;
    planner (the StcPlanner) and its path, controller and monitor; in
    kinematic mode base and arm, in contact mode contact_plant (the dynamic
    plant); scene_graph; `loggers` maps a signal name to its VectorLogSink.
    Given a Meshcat, the diagram also draws the robot, its support polygon,
    the ZMP and the desired end-effector path.

    .. pydrake_system::

        name: StcDiagram
        output_ports:
        - q
        - qdot_v
        - qddot_v
        - u
        - u_predicted
        - zmp
        - margin
        - replan
        - status
        - ee_desired
        - wheel_angles
        - normal_forces (optional)
        - centre_of_pressure (optional)
        - tilt (optional)
        - plant_state (optional)
        - query_object
    """

    def __init__(self, scenario: Scenario, meshcat: Meshcat | None = None):
        super().__init__()
        check_scenario_values(scenario)
        self.scenario = scenario
        contact = scenario.simulation.contact
        builder = DiagramBuilder()
        # The planner's own geometry world: its model of the robot, level, among the obstacles.
        self.planner_scene_graph = (builder.AddNamedSystem("planner_scene_graph" if contact else "scene_graph",
                                                           SceneGraph())
                                    if scenario.obstacles or not contact else None)
        self.scene_graph = None if contact else self.planner_scene_graph
        self.robot = load_robot(scenario, self.planner_scene_graph)
        self.plant = self.robot.plant
        robot = self.robot
        check_against_model(scenario, robot)
        q0 = scenario.initial_configuration(robot)

        plant_context = self._plant_context_at(q0)
        start = robot.end_effector_position(plant_context)
        try:
            self.planner = add_stc_planner(builder, robot, scenario.controller, scenario.monitor,
                                           scenario.path, start)
        except ValueError as error:
            raise ScenarioError(str(error)) from None
        self.path, self.controller, self.monitor = self.planner.path, self.planner.controller, self.planner.monitor
        external_force = np.asarray(scenario.external_force, dtype=float)
        if np.any(external_force):
            push = builder.AddNamedSystem("end_effector_external_force", ConstantVectorSource(external_force))
            builder.Connect(push.get_output_port(), self.planner.get_end_effector_external_force_input_port())
        at_rest = np.zeros(robot.reduced_velocity_count)
        self.initial_margin = self.monitor.evaluate(plant_context, q0, at_rest, at_rest, external_force).margin
        if self.initial_margin <= 0:
            self._report_unstable_start()
        if scenario.obstacles:
            self._check_start_clearance(q0)

        planner = self.planner
        command = planner.get_velocity_command_output_port()
        self.base = self.arm = self.contact_plant = None
        if contact:
            try:
                ports, self.contact_plant, self.scene_graph = add_contact_robot(
                    builder, scenario, robot, command, planner.get_acceleration_output_port())
            except ValueError as error:
                raise ScenarioError(str(error)) from None
        else:
            ports, self.base, self.arm = add_kinematic_robot(
                builder, robot, self.scene_graph, q0, scenario.controller.period, command)
        builder.Connect(ports.configuration, planner.get_configuration_input_port())
        builder.Connect(ports.velocity, planner.get_velocity_input_port())
        if contact and self.planner_scene_graph is not None:
            add_geometry_poses(builder, robot, self.planner_scene_graph, ports.configuration, ports.wheel_angles,
                               prefix="planner_")
        if scenario.obstacles:
            builder.Connect(self.planner_scene_graph.get_query_output_port(), planner.get_geometry_query_input_port())

        ports_by_signal = {
            "q": ports.configuration,
            "qdot_v": command,
            "qddot_v": planner.get_acceleration_output_port(),
            "u": planner.get_stability_twists_output_port(),
            "u_predicted": planner.get_predicted_stability_twists_output_port(),
            "zmp": planner.get_zmp_output_port(),
            "margin": planner.get_margin_output_port(),
            "replan": planner.get_replan_output_port(),
            "status": planner.get_status_output_port(),
            "ee_desired": planner.get_end_effector_desired_position_output_port(),
            "wheel_angles": ports.wheel_angles,
            **ports.signals,
        }
        self.loggers = {}
        for name in [signal.name for signal in signals(contact)] + ([PLANT_STATE] if contact else []):
            port = ports_by_signal[name]
            logger = LogVectorOutput(port, builder, scenario.log_period)
            logger.set_name(f"log_{name}")
            self.loggers[name] = logger
            builder.ExportOutput(port, name)
        builder.ExportOutput(self.scene_graph.get_query_output_port(), "query_object")
        if meshcat is not None:
            self._add_meshcat(builder, meshcat, ports.configuration, start)
        builder.BuildInto(self)

    def _add_meshcat(self, builder, meshcat, configuration, start):
        period = self.scenario.log_period
        MeshcatVisualizer.AddToBuilder(
            builder, self.scene_graph, meshcat, MeshcatVisualizerParams(publish_period=period))
        stability = builder.AddNamedSystem(
            "stability_visualizer", StabilityVisualizer(meshcat, self.robot, period))
        builder.Connect(configuration, stability.get_configuration_input_port())
        builder.Connect(self.planner.get_zmp_output_port(), stability.get_zmp_input_port())
        path = CosinePath(self.scenario.path, start)
        times = np.linspace(0.0, path.duration, PATH_DRAWING_SAMPLES)
        points = np.array([path.position(t) for t in times])
        draw_path(meshcat, "desired_path", points, DESIRED_PATH_COLOUR)
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        meshcat.SetCameraPose(centre + CAMERA_OFFSET, [centre[0], centre[1], 0.3])

    def _check_start_clearance(self, q0):
        """Refuses a start inside an obstacle; warns of one nearer than the safety distance."""
        clearance = least_clearance(self.robot, self.planner_scene_graph, [q0])[0]
        safety = self.scenario.controller.obstacles.safety_distance
        if clearance < 0:
            raise ScenarioError(f"obstacles: the robot starts {-1e3 * clearance:.1f} mm inside an obstacle")
        if clearance < safety:
            warnings.warn(UnstableStartWarning(
                f"the robot starts {1e3 * clearance:.1f} mm from an obstacle, inside the safety distance "
                f"({1e3 * safety:.0f} mm): the controller moves it away first"), stacklevel=4)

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


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None) -> StcDiagram:
    """The StcDiagram of `scenario`; its default context holds the initial state.

    Pass a Meshcat to watch the run or record it.
    """
    return StcDiagram(scenario, meshcat)
