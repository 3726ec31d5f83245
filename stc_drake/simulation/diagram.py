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

import dataclasses
from collections.abc import Callable

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, System
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from stc_drake.config.scenario import Scenario
from stc_drake.errors import ScenarioError, scenario_error
from stc_drake.planning.estimator import add_state_estimator
from stc_drake.planning.monitor import ZmpMonitor
from stc_drake.planning.path import end_effector_path
from stc_drake.planning.planner import StcPlanner
from stc_drake.planning.planner_ports import check_planner_ports
from stc_drake.planning.recipe import custom_planner, is_custom_planner
from stc_drake.robots.robot_parts import effort_limits
from stc_drake.simulation.contact_robot import build_contact_robot
from stc_drake.simulation.faults import perturb_plant
from stc_drake.simulation.kinematic_robot import add_geometry_poses, add_kinematic_robot
from stc_drake.simulation.resolve import resolve
from stc_drake.simulation.signals import PLANT_STATE, signals
from stc_drake.simulation.visualization import DESIRED_PATH_COLOUR, StabilityVisualizer, draw_path

PATH_DRAWING_SAMPLES = 200
CAMERA_OFFSET = np.array([-0.6, -2.2, 1.2])  # m, from the middle of the path




class StcDiagram(Diagram):
    """The whole planner for one scenario; `Simulator(diagram).AdvanceTo(scenario.end_time)`
    runs it (`simulate` does, and collects the logs).

    Attributes: scenario; resolved (the ResolvedScenario it is built from); robot (the planner's
    RobotModel) and its plant;
    planner (the StcPlanner) and its path, controller and monitor; in
    kinematic mode base and arm, in contact mode contact_plant (the dynamic
    plant); scene_graph; `loggers` maps a signal name to its VectorLogSink.
    Given a Meshcat, the diagram also draws the robot, its support polygon,
    the ZMP and the desired end-effector path. `connect_robot(builder, scenario, robot, planner)`,
    given, adds the contact robot and the planner's view of it, as `build_contact_robot` does
    (RobotPorts, plant, scene graph), its measured ports what the planner reads: a robot
    across a wire (`stc_drake.hardware.over_lcm`).

    .. pydrake_system::

        name: StcDiagram
        output_ports:
        - configuration
        - velocity_command
        - acceleration
        - stability_twists
        - predicted_stability_twists
        - zmp
        - margin
        - replan
        - status
        - end_effector_desired_position
        - wheel_angles
        - normal_forces (optional)
        - centre_of_pressure (optional)
        - tilt (optional)
        - wheel_slip (optional)
        - joint_torques (optional)
        - true_state_margin (optional)
        - measured_tilt (optional)
        - support_heights (optional)
        - plant_state (optional)
        - query_object
    """

    def __init__(self, scenario: Scenario, meshcat: Meshcat | None = None, *,
                 connect_robot: Callable | None = None):
        super().__init__()
        if connect_robot is None and scenario.simulation.faults.wire.any:
            raise ScenarioError("simulation.faults.wire: only a run over a wire has one to lose messages on "
                                "(stc-drake simulate --contact --over-lcm, or stc-drake robot)")
        resolved = resolve(scenario)  # every check, once; nothing below checks again
        self._connect_robot = connect_robot
        self.scenario = resolved.scenario
        self.resolved = resolved
        self.robot, self.plant = resolved.robot, resolved.robot.plant
        self.initial_margin = resolved.initial_margin
        builder = DiagramBuilder()
        self._add_planner_scene_graph(builder)
        self.planner = self._add_planner(builder)
        self.path, self.controller, self.monitor = (getattr(self.planner, name, None)
                                                    for name in ("path", "controller", "monitor"))
        ports = self._add_robot(builder)
        self._add_logs(builder, ports)
        if meshcat is not None:
            self._add_meshcat(builder, meshcat, ports.configuration, resolved.end_effector_start)
        builder.BuildInto(self)

    def _add_planner_scene_graph(self, builder):
        """The planner's own geometry world, its model of the robot level among the obstacles:
        in kinematic mode also the robot's SceneGraph; in contact mode kept only with obstacles."""
        contact = self.scenario.simulation.contact
        self.planner_scene_graph = None
        if self.scenario.obstacles or not contact:
            self.planner_scene_graph = self.resolved.scene_graph
            self.planner_scene_graph.set_name("planner_scene_graph" if contact else "scene_graph")
            builder.AddSystem(self.planner_scene_graph)
        self.scene_graph = None if contact else self.planner_scene_graph

    def _add_planner(self, builder):
        """The StcPlanner with its path from the end effector's start, or the planner of one's own
        that `controller.planner` names (`recipe.custom_planner`), and the end effector's push."""
        scenario, resolved = self.scenario, self.resolved
        if is_custom_planner(scenario.controller.planner):
            planner = own_planner(builder, resolved)
        else:
            planner = builder.AddSystem(StcPlanner(
                resolved.robot, scenario.controller, scenario.monitor, path=scenario.path,
                start=resolved.end_effector_start))
        self._external_force = None
        if np.any(scenario.external_force):
            push = builder.AddNamedSystem("end_effector_external_force",
                                          ConstantVectorSource(np.asarray(scenario.external_force, dtype=float)))
            builder.Connect(push.get_output_port(), planner.GetInputPort("end_effector_external_force"))
            self._external_force = push.get_output_port()
        return planner

    @property
    def contact_effort_limits(self) -> np.ndarray | None:
        """Each wheel and arm joint's actuator effort limit in the contact plant, in the order of q̇_v
        (N·m, N; inf where none), or None in kinematic mode."""
        if self.contact_plant is None:
            return None
        description = self.scenario.robot
        plant = self.contact_plant
        joints = [plant.GetJointByName(name) for name in description.wheel_joints + description.arm_joints]
        return effort_limits(plant, joints, dataclasses.replace(description, effort_limits={}))

    def set_true_robot(self, context: Context) -> None:
        """Gives the contact plant in the diagram's `context` the true masses of
        simulation.faults (nothing in kinematic mode, or without such faults); `simulate`
        does this, as should a Simulator of your own.

        Args:
            context: A context of this diagram.
        """
        if self.contact_plant is None:
            return
        plant = self.contact_plant
        instance = plant.GetBodyByName(self.scenario.robot.base_body).model_instance()
        perturb_plant(plant, plant.GetMyMutableContextFromRoot(context), instance, self.scenario.robot.base_body,
                      self.scenario.simulation.faults)

    def _add_robot(self, builder):
        """The robot the planner moves, kinematic or on contact physics, with its configuration
        and velocity fed back to the planner; returns its RobotPorts."""
        scenario, robot, planner = self.scenario, self.robot, self.planner
        command = planner.GetOutputPort("velocity_command")
        self.base = self.arm = self.contact_plant = None
        if self._connect_robot is not None:
            ports, self.contact_plant, scene_graph = self._connect_robot(builder, scenario, robot, planner)
            self.scene_graph = scene_graph or self.scene_graph
            if self.planner_scene_graph is not None:
                add_geometry_poses(builder, robot, self.planner_scene_graph, ports.configuration,
                                   ports.wheel_angles, prefix="planner_")
        elif scenario.simulation.contact:
            ports, self.contact_plant, self.scene_graph = build_contact_robot(
                builder, scenario, robot, command, planner.GetOutputPort("acceleration"))
            if self.planner_scene_graph is not None:
                add_geometry_poses(builder, robot, self.planner_scene_graph, ports.configuration,
                                   ports.wheel_angles, prefix="planner_")
        else:
            ports, self.base, self.arm = add_kinematic_robot(
                builder, robot, self.scene_graph, self.resolved.initial_configuration, scenario.controller.period,
                command)
        configuration, velocity = add_state_estimator(
            builder, robot, scenario.controller.estimator, scenario.controller.period,
            ports.measured_configuration or ports.configuration, ports.measured_velocity or ports.velocity, command,
            initial_configuration=self.resolved.initial_configuration)
        builder.Connect(configuration, planner.GetInputPort("configuration"))
        builder.Connect(velocity, planner.GetInputPort("velocity"))
        if ports.trunk_tilt is not None:
            builder.Connect(ports.trunk_tilt, planner.GetInputPort("trunk_tilt"))
        if scenario.obstacles:
            builder.Connect(self.planner_scene_graph.get_query_output_port(), planner.GetInputPort("geometry_query"))
        if scenario.simulation.contact:
            ports.signals["true_state_margin"] = self._add_true_state_monitor(builder, ports)
        return ports

    def _add_true_state_monitor(self, builder, ports):
        """A ZmpMonitor on the robot's true state (the planner's monitor reads what it is given);
        returns its margin port."""
        planner = self.planner
        monitor = builder.AddNamedSystem("true_state_monitor", ZmpMonitor(self.robot, self.scenario.monitor))
        builder.Connect(ports.configuration, monitor.get_configuration_input_port())
        builder.Connect(ports.velocity, monitor.get_velocity_input_port())
        builder.Connect(planner.GetOutputPort("acceleration"), monitor.get_acceleration_input_port())
        builder.Connect(planner.GetOutputPort("status"), monitor.get_controller_status_input_port())
        if self._external_force is not None:
            builder.Connect(self._external_force, monitor.get_end_effector_external_force_input_port())
        return monitor.get_margin_output_port()

    def _add_logs(self, builder, ports):
        """A VectorLogSink per signal, every log period, each signal also exported under its name."""
        planner, contact = self.planner, self.scenario.simulation.contact
        ports_by_signal = {
            "configuration": ports.configuration,
            "velocity_command": planner.GetOutputPort("velocity_command"),
            "acceleration": planner.GetOutputPort("acceleration"),
            "stability_twists": planner.GetOutputPort("stability_twists"),
            "predicted_stability_twists": planner.GetOutputPort("predicted_stability_twists"),
            "zmp": planner.GetOutputPort("zmp"),
            "margin": planner.GetOutputPort("margin"),
            "measured_tilt": planner.GetOutputPort("measured_tilt"),
            "support_heights": planner.GetOutputPort("support_heights"),
            "replan": planner.GetOutputPort("replan"),
            "status": planner.GetOutputPort("status"),
            "end_effector_desired_position": planner.GetOutputPort("end_effector_desired_position"),
            "wheel_angles": ports.wheel_angles,
            **ports.signals,
        }
        self.loggers = {}
        for name in [signal.name for signal in signals(contact)] + ([PLANT_STATE] if contact else []):
            port = ports_by_signal[name]
            logger = LogVectorOutput(port, builder, self.scenario.log_period)
            logger.set_name(f"log_{name}")
            self.loggers[name] = logger
            builder.ExportOutput(port, name)
        builder.ExportOutput(self.scene_graph.get_query_output_port(), "query_object")

    def _add_meshcat(self, builder, meshcat, configuration, start):
        period = self.scenario.log_period
        MeshcatVisualizer.AddToBuilder(
            builder, self.scene_graph, meshcat, MeshcatVisualizerParams(publish_period=period))
        stability = builder.AddNamedSystem(
            "stability_visualizer", StabilityVisualizer(meshcat, self.robot, period))
        builder.Connect(configuration, stability.get_configuration_input_port())
        builder.Connect(self.planner.GetOutputPort("zmp"), stability.get_zmp_input_port())
        path = end_effector_path(self.scenario.path, start)
        times = np.linspace(0.0, path.duration, PATH_DRAWING_SAMPLES)
        points = np.array([path.position(t) for t in times])
        draw_path(meshcat, "desired_path", points, DESIRED_PATH_COLOUR)
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        meshcat.SetCameraPose(centre + CAMERA_OFFSET, [centre[0], centre[1], 0.3])


def own_planner(builder: DiagramBuilder, resolved) -> System:
    """The planner of one's own that the resolved scenario's `controller.planner` names, added to
    `builder` by its function (`add_stc_planner`'s signature) and checked for the planner's ports.

    Raises:
        ScenarioError: If the function cannot be imported, adds no system, or its system lacks a port.
    """
    scenario, name = resolved.scenario, resolved.scenario.controller.planner
    try:
        factory = custom_planner(name)
        planner = factory(builder, resolved.robot, scenario.controller, monitor_config=scenario.monitor,
                          path=scenario.path, start=resolved.end_effector_start)
        if not isinstance(planner, System) or planner not in builder.GetSystems():
            raise ValueError(f"controller.planner: '{name}' returned {type(planner).__name__}, not the system it "
                             "added to the builder")
        check_planner_ports(planner, has_path=True, what=f"controller.planner: '{name}' gave")
    except ValueError as error:
        raise scenario_error(error) from None
    return planner


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None) -> StcDiagram:
    """The StcDiagram of `scenario`; its default context holds the initial state.

    Pass a Meshcat to watch the run or record it.
    """
    return StcDiagram(scenario, meshcat)
