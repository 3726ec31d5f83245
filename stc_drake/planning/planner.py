"""The STC-QP planner as one composable unit: path, controller and ZMP monitor.

    (end_effector_desired_position, end_effector_desired_velocity) ─┐  or the path source
    configuration ──┬──────────────────────────────▶ stc_controller ─▶ velocity_command, …
                    └─▶ zmp_monitor ◀── velocity, acceleration, status ─▶ zmp, margin, …

`add_stc_planner(builder, robot, config)` adds it to a user's DiagramBuilder, in
the manner of manipulation's `AddIiwaDifferentialIK`, and returns it; the
caller connects the robot's configuration and reduced velocity, from
kinematic integrators or from a plant, and takes the command.
"""

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.systems.framework import Diagram, DiagramBuilder, InputPort, OutputPort, System
from pydrake.systems.primitives import ConstantVectorSource, PassThrough

from stc_drake.config import checks
from stc_drake.config.planner import ControllerConfig, MonitorConfig, PathConfig
from stc_drake.errors import scenario_error
from stc_drake.planning.controller import StcQpController
from stc_drake.planning.joint_box import braking_time
from stc_drake.planning.monitor import ZmpMonitor
from stc_drake.planning.names import system_prefix
from stc_drake.planning.path import EndEffectorPathSource
from stc_drake.planning.planner_ports import (
    CONTROLLER_INPUTS,
    CONTROLLER_OUTPUTS,
    OPTIONAL_PLANNER_OUTPUTS,
    PATH_INPUTS,
    PLANNER_OUTPUTS,
    StatusCounter,
    missing_ports,
)
from stc_drake.planning.rows import RowFamily
from stc_drake.robots.robot_model import RobotModel


class StcPlanner(Diagram):
    """The controller, the monitor and, given a path, its source, wired together.

    Inputs: `configuration` q = (x_t, y_t, θ_t, q_m…) (m, rad) and `velocity`
    q̇_v = (ω_L, ω_R, q̇_m…) (rad/s), both of the robot as it is; without a
    path, also `end_effector_desired_position` (m) and
    `end_effector_desired_velocity` (m/s), world frame; optionally
    `end_effector_external_force` (world frame, 3 or `external_force_size`
    components; see StcQpController), to both the controller and the monitor;
    optionally `geometry_query`, a SceneGraph's QueryObject with the robot
    among obstacles, for the controller's velocity dampers; optionally
    `trunk_tilt` (φ, ϑ, ω_x, ω_y) (rad, rad/s), the trunk's tilt as an IMU
    measures it, to both (a robot tilted off a support recovers, `recovery`).
    Outputs: the controller's `velocity_command` (rad/s), `acceleration`
    (rad/s²), `predicted_stability_twists` (N·m), `status`,
    `periods_by_status`, `periods_by_binding`, `relaxed_periods_by_binding`,
    `relaxed_periods_within_noise`, `stopped_periods_by_cause`; the monitor's
    `support_wrench`, `stability_twists`, `zmp`, `margin`, `measured_tilt`, `support_heights`
    and `replan` (trunk frame; see ZmpMonitor); with a path,
    `end_effector_desired_position` (m).

    Args:
        robot: The planner's RobotModel.
        controller_config: The controller's settings.
        monitor_config: The monitor's settings; None for the defaults.
        path: A PathConfig for the planner's own end-effector path source, starting at
            `start`; None to export the desired position and velocity inputs instead.
        start: The path's start (m, world frame); None for the origin.
        duration: The path's duration (s), which shapes λ(t), when the planner has no path
            (with a path, the path's own is used).
        external_force_size: 3 (a force, N) or 6 (a spatial force [τ; f]) components of
            the `end_effector_external_force` input.
        recipe: The controller's row families (`stc_drake.planning.rows`); None for those of
            `controller_config` (`stc_drake.planning.recipe`).
        controller: A controller of one's own in place of the StcQpController: a system with
            its `configuration`, `end_effector_desired_position` and
            `end_effector_desired_velocity` inputs and its `velocity_command`, `acceleration` and
            `status` outputs (`planner_ports`); its other ports are taken where it has them.
            Without `predicted_stability_twists` the planner gives the monitor's twists; without
            its counts, a StatusCounter counts the statuses, and the binding counts (of its
            `binding_families` attribute, if any) are zeros.

    Raises:
        ValueError: If there is neither a path nor a duration, `external_force_size` is
            neither 3 nor 6, `controller` lacks a port it needs, or both `recipe` and
            `controller` are given.

    Attributes:
        controller: The StcQpController, or the controller of one's own.
        binding_families: The names the controller's binding counts are in.
        monitor: The ZmpMonitor.
        path: The EndEffectorPathSource, or None.

    .. pydrake_system::

        name: StcPlanner
        input_ports:
        - configuration
        - velocity
        - end_effector_desired_position (optional)
        - end_effector_desired_velocity (optional)
        - end_effector_external_force (optional)
        - geometry_query (optional)
        - trunk_tilt (optional)
        - applied_command (optional)
        output_ports:
        - velocity_command
        - acceleration
        - predicted_stability_twists
        - status
        - periods_by_status
        - periods_by_binding
        - relaxed_periods_by_binding
        - relaxed_periods_within_noise
        - stopped_periods_by_cause
        - support_wrench
        - stability_twists
        - zmp
        - margin
        - measured_tilt
        - support_heights
        - replan
        - end_effector_desired_position (optional)
    """

    def __init__(self, robot: RobotModel, controller_config: ControllerConfig,
                 monitor_config: MonitorConfig | None = None, *, path: PathConfig | None = None,
                 start: ArrayLike | None = None, duration: float | None = None,
                 external_force_size: int = 3, recipe: Sequence[RowFamily] | None = None,
                 controller: System | None = None):
        super().__init__()
        self.set_name("stc_planner")
        if path is None and duration is None:
            raise ValueError("the planner needs the path's duration (s) for λ(t) when it has no path of its own")
        duration = path.duration if path is not None else duration
        builder = DiagramBuilder()
        self.path = None if path is None else builder.AddNamedSystem(
            "end_effector_path", EndEffectorPathSource(path, np.zeros(3) if start is None else start))
        if controller is None:
            controller = StcQpController(robot, controller_config, duration, external_force_size, recipe)
        elif recipe is not None:
            raise ValueError("give a recipe or a controller of your own, not both: a recipe is the StcQpController's")
        else:
            missing = missing_ports(controller, CONTROLLER_INPUTS, CONTROLLER_OUTPUTS)
            if missing:
                raise ValueError(f"the controller '{controller.get_name()}' lacks {', '.join(missing)} "
                                 "(stc_drake.planning.planner_ports)")
        self.controller = builder.AddNamedSystem("stc_controller", controller)
        self.monitor = builder.AddNamedSystem("zmp_monitor", ZmpMonitor(robot, monitor_config, external_force_size))
        self.binding_families = (controller.qp.binding_families if isinstance(controller, StcQpController)
                                 else tuple(getattr(controller, "binding_families", ())))
        configuration = builder.AddNamedSystem("configuration", PassThrough(robot.configuration_size))
        builder.Connect(configuration.get_output_port(), controller.GetInputPort("configuration"))
        builder.Connect(configuration.get_output_port(), self.monitor.get_configuration_input_port())
        builder.Connect(controller.GetOutputPort("acceleration"), self.monitor.get_acceleration_input_port())
        builder.Connect(controller.GetOutputPort("status"), self.monitor.get_controller_status_input_port())
        builder.ExportInput(configuration.get_input_port(), "configuration")
        self._export_inputs(builder)
        self._export_outputs(builder, controller_config.period)
        builder.BuildInto(self)

    def _export_inputs(self, builder):
        """The inputs but `configuration`: each to the controller and the monitor that take it."""
        controller, monitor = self.controller, self.monitor
        builder.ExportInput(monitor.get_velocity_input_port(), "velocity")
        builder.ExportInput(monitor.get_end_effector_external_force_input_port(), "end_effector_external_force")
        if controller.HasInputPort("geometry_query"):
            builder.ExportInput(controller.GetInputPort("geometry_query"), "geometry_query")
        else:  # a controller that keeps no clearance: the port is there, and read by nothing
            builder.ExportInput(builder.AddNamedSystem("geometry_query", PassThrough(
                AbstractValue.Make(QueryObject()))).get_input_port(), "geometry_query")
        builder.ExportInput(monitor.get_trunk_tilt_input_port(), "trunk_tilt")
        for name in ("end_effector_external_force", "trunk_tilt"):
            if controller.HasInputPort(name):
                builder.ConnectInput(name, controller.GetInputPort(name))
        if controller.HasInputPort("applied_command"):  # optional: a robot across a wire
            builder.ExportInput(controller.GetInputPort("applied_command"), "applied_command")
        if self.path is None:
            for name in PATH_INPUTS:
                builder.ExportInput(controller.GetInputPort(name), name)
        else:
            builder.Connect(self.path.get_position_output_port(),
                            controller.GetInputPort("end_effector_desired_position"))
            builder.Connect(self.path.get_velocity_output_port(),
                            controller.GetInputPort("end_effector_desired_velocity"))

    def _export_outputs(self, builder, period):
        """PLANNER_OUTPUTS: the controller's where it has them (else the monitor's twists, a
        StatusCounter, zero counts), the monitor's, and with a path the desired position."""
        controller, monitor = self.controller, self.monitor
        outputs = {name: controller.GetOutputPort(name) for name in PLANNER_OUTPUTS if controller.HasOutputPort(name)}
        outputs.setdefault("predicted_stability_twists", monitor.get_stability_twists_output_port())
        if "periods_by_status" not in outputs:
            counter = builder.AddNamedSystem("status_counter", StatusCounter(period))
            builder.Connect(controller.GetOutputPort("status"), counter.get_input_port())
            outputs["periods_by_status"] = counter.get_periods_by_status_output_port()
        for name in OPTIONAL_PLANNER_OUTPUTS:
            if controller.HasOutputPort(name):
                outputs[name] = controller.GetOutputPort(name)
        for name, size in (("periods_by_binding", len(self.binding_families)),
                           ("relaxed_periods_by_binding", len(self.binding_families)),
                           ("relaxed_periods_within_noise", 1),
                           ("stopped_periods_by_cause", len(self.binding_families))):
            if name not in outputs:  # a controller that counts none: zeros
                outputs[name] = builder.AddNamedSystem(name, ConstantVectorSource(np.zeros(size))).get_output_port()
        for port in (monitor.get_support_wrench_output_port(), monitor.get_stability_twists_output_port(),
                     monitor.get_zmp_output_port(), monitor.get_margin_output_port(),
                     monitor.get_measured_tilt_output_port(), monitor.get_support_heights_output_port(),
                     monitor.get_replan_output_port()):
            outputs[port.get_name()] = port
        for name in PLANNER_OUTPUTS + OPTIONAL_PLANNER_OUTPUTS:
            builder.ExportOutput(outputs[name], name)
        if self.path is not None:
            builder.ExportOutput(self.path.get_position_output_port(), "end_effector_desired_position")

    # Inputs.

    def get_configuration_input_port(self) -> InputPort:
        return self.GetInputPort("configuration")

    def get_velocity_input_port(self) -> InputPort:
        return self.GetInputPort("velocity")

    def get_end_effector_desired_position_input_port(self) -> InputPort:
        return self.GetInputPort("end_effector_desired_position")

    def get_end_effector_desired_velocity_input_port(self) -> InputPort:
        return self.GetInputPort("end_effector_desired_velocity")

    def get_end_effector_external_force_input_port(self) -> InputPort:
        return self.GetInputPort("end_effector_external_force")

    def get_trunk_tilt_input_port(self) -> InputPort:
        return self.GetInputPort("trunk_tilt")

    def get_geometry_query_input_port(self) -> InputPort:
        return self.GetInputPort("geometry_query")

    # Outputs.

    def get_velocity_command_output_port(self) -> OutputPort:
        return self.GetOutputPort("velocity_command")

    def get_acceleration_output_port(self) -> OutputPort:
        return self.GetOutputPort("acceleration")

    def get_predicted_stability_twists_output_port(self) -> OutputPort:
        return self.GetOutputPort("predicted_stability_twists")

    def get_status_output_port(self) -> OutputPort:
        return self.GetOutputPort("status")

    def get_periods_by_status_output_port(self) -> OutputPort:
        return self.GetOutputPort("periods_by_status")

    def get_periods_by_binding_output_port(self) -> OutputPort:
        return self.GetOutputPort("periods_by_binding")

    def get_relaxed_periods_by_binding_output_port(self) -> OutputPort:
        return self.GetOutputPort("relaxed_periods_by_binding")

    def get_relaxed_periods_within_noise_output_port(self) -> OutputPort:
        return self.GetOutputPort("relaxed_periods_within_noise")

    def get_stopped_periods_by_cause_output_port(self) -> OutputPort:
        return self.GetOutputPort("stopped_periods_by_cause")

    def get_support_wrench_output_port(self) -> OutputPort:
        return self.GetOutputPort("support_wrench")

    def get_stability_twists_output_port(self) -> OutputPort:
        return self.GetOutputPort("stability_twists")

    def get_zmp_output_port(self) -> OutputPort:
        return self.GetOutputPort("zmp")

    def get_margin_output_port(self) -> OutputPort:
        return self.GetOutputPort("margin")

    def get_measured_tilt_output_port(self) -> OutputPort:
        return self.GetOutputPort("measured_tilt")

    def get_support_heights_output_port(self) -> OutputPort:
        return self.GetOutputPort("support_heights")

    def get_replan_output_port(self) -> OutputPort:
        return self.GetOutputPort("replan")

    def get_end_effector_desired_position_output_port(self) -> OutputPort:
        return self.GetOutputPort("end_effector_desired_position")


def add_stc_planner(builder: DiagramBuilder, robot: RobotModel, controller_config: ControllerConfig, *,
                    monitor_config: MonitorConfig | None = None, path: PathConfig | None = None,
                    start: ArrayLike | None = None, duration: float | None = None,
                    external_force_size: int = 3, recipe: Sequence[RowFamily] | None = None,
                    controller: System | None = None, name: str | None = None) -> StcPlanner:
    """Adds an StcPlanner for `robot` to `builder` and returns it.

    Connect the robot's configuration and reduced velocity (for a kinematic robot, the
    planner's own command) to the inputs of the same names, and any force on the end
    effector to `end_effector_external_force`. The settings are checked here, as
    `resolve` checks a scenario's: this is where a diagram of your own meets them.

    Args:
        builder: The DiagramBuilder to add the planner to.
        robot: The planner's RobotModel.
        controller_config: The controller's settings.
        monitor_config: The monitor's settings; None for the defaults.
        path: A PathConfig for the planner's own end-effector path source, starting at
            `start`; None to connect the desired position and velocity inputs instead.
        start: The path's start (m, world frame); None for the origin.
        duration: The path's duration (s), which shapes λ(t), when the planner has no path.
        external_force_size: 3 (a force, N) or 6 (a spatial force [τ; f]) components of
            the `end_effector_external_force` input.
        recipe: The controller's row families; None for those of `controller_config`.
        controller: A controller of one's own in place of the StcQpController (StcPlanner).
        name: The robot's name, prefixed as "NAME." to the planner's system name ("stc_planner"),
            so that several planners share one diagram; None for none. Give the robot's
            entry point (`add_kinematic_robot`, `add_contact_robot`) the same.

    Returns:
        The StcPlanner, added to `builder`.

    Raises:
        ScenarioError: A setting out of range, named by its scenario key.
        ValueError: If `external_force_size` is neither 3 nor 6.
    """
    try:
        check_planner_settings(robot, controller_config, monitor_config or MonitorConfig(), path=path,
                               duration=duration)
    except ValueError as error:
        raise scenario_error(error) from None
    prefix = system_prefix(name)
    planner = StcPlanner(robot, controller_config, monitor_config, path=path, start=start, duration=duration,
                         external_force_size=external_force_size, recipe=recipe, controller=controller)
    return builder.AddNamedSystem(prefix + "stc_planner", planner)


def check_planner_settings(robot: RobotModel, controller_config: ControllerConfig, monitor_config: MonitorConfig,
                           *, path: PathConfig | None = None, duration: float | None = None) -> None:
    """Raises ValueError naming the first setting of the planner out of range for `robot`.

    Args:
        robot: The planner's RobotModel.
        controller_config: The controller's settings.
        monitor_config: The monitor's.
        path: The planner's own path, or None.
        duration: The path's duration (s) when there is no path.

    Raises:
        ValueError: The setting at fault, named by its scenario key.
    """
    if path is None and duration is None:
        raise ValueError("the planner needs the path's duration (s) for λ(t) when it has no path of its own")
    if path is not None:
        checks.check_path_config(path)
    else:
        checks.check_duration(duration)
    checks.check_monitor_config(monitor_config)
    checks.check_controller_config(controller_config, robot.reduced_velocity_count)
    brake = braking_time(controller_config, robot.velocity_limits(), robot.acceleration_limits())
    checks.check_braking_time(brake, controller_config.period, controller_config.braking_time > 0)
    checks.check_obstacle_avoidance_config(controller_config.obstacles, brake)
