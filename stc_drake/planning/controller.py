"""The STC-QP planner as a discrete Drake system: every control period it solves the
StcQp (`stc_drake.planning.stc_qp`, where the maths and its description live) on its inputs.
"""

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.systems.framework import Context, DiscreteValues, InputPort, LeafSystem, OutputPort

from stc_drake.config.planner import ControllerConfig
from stc_drake.geometry.arrays import checked_vector
from stc_drake.planning.ports import check_external_force_size, eval_finite_inputs, spatial_force
from stc_drake.planning.rows import RowFamily
from stc_drake.planning.scratch import Scratch
from stc_drake.planning.stc_qp import ControllerStatus, StcQp, StcQpResult
from stc_drake.planning.tilt import TILT_SIZE
from stc_drake.planning.workspace import Workspace
from stc_drake.robots.robot_model import RobotModel


class StcQpController(LeafSystem):
    """Tracks an end-effector path with reduced velocities that keep the ZMP inside.

    Inputs: `configuration` q = (x_t, y_t, θ_t, q_m…) (m, rad);
    `end_effector_desired_position` (m) and `end_effector_desired_velocity`
    (m/s), world frame; optionally `end_effector_external_force`, a force on
    the end effector at its origin, world frame: 3 components f (N), or 6 of a
    spatial force [τ; f] (N·m, N) with `external_force_size=6`; unconnected, it
    is zero; optionally `geometry_query`, the QueryObject of a SceneGraph in
    which the robot's plant places its geometry at q among anchored obstacles,
    for the velocity dampers of `clearance`; optionally `trunk_tilt` (φ, ϑ, ω_x, ω_y), the trunk's
    roll and pitch (rad) and their rates (rad/s) as an IMU measures them (`planning.tilt`), from
    which a robot tilted off a support recovers (`recovery`); unconnected, it stands; optionally
    `applied_command` (rad/s, order of q̇_v), the rates the robot runs at where they may differ
    from the last command (a robot across a wire that braked, `stc_drake.hardware`), from which
    the next period starts; unconnected, it starts from the last command. Outputs,
    all from state (no direct feedthrough):
    `velocity_command` q̇_v = (ω_L, ω_R, q̇_m…) (rad/s), `acceleration` q̈_v of the
    last step (rad/s²), `predicted_stability_twists` ū (N·m), `status` (a
    ControllerStatus), `periods_by_status`: how many periods so far ended
    in each status, in the order of ControllerStatus, and `periods_by_binding`:
    how many periods so far had rows of each family binding at the command, in
    the order of `qp.binding_families`; `relaxed_periods_by_binding`: the same, of the
    TASK_RELAXED periods alone (what held the task back); `stopped_periods_by_cause`: how many
    SAFE_STOP and LEAST_TIPPING_STOP periods could not meet each family's moving rows
    (`StcQpResult.unmet`: what kept the robot from moving on).

    A thin periodic wrapper: the maths is `qp`, an StcQp, which plans every
    period from the inputs and the last command held in the state.

    Args:
        robot: The RobotModel.
        config: The controller's settings; its `period` Δt (s) is the update period.
        duration: T (s), the path's duration, which shapes λ(t).
        external_force_size: The components of `end_effector_external_force`: 3 (a force f,
            N) or 6 (a spatial force [τ; f], N·m and N).
        recipe: The StcQp's row families; None for those of `config` (`planning.recipe`).

    Raises:
        ValueError: If `external_force_size` is neither 3 nor 6.

    .. pydrake_system::

        name: StcQpController
        input_ports:
        - configuration
        - end_effector_desired_position
        - end_effector_desired_velocity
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
    """

    def __init__(self, robot: RobotModel, config: ControllerConfig, duration: float,
                 external_force_size: int = 3, recipe: Sequence[RowFamily] | None = None):
        super().__init__()
        check_external_force_size(external_force_size)
        self.qp = StcQp(robot, config, duration, recipe)
        self.robot, self.config, self.duration = robot, config, self.qp.duration
        nv = robot.reduced_velocity_count
        ne = robot.polygon.vertex_count

        self._configuration_input = self.DeclareVectorInputPort("configuration", robot.configuration_size)
        self._position_input = self.DeclareVectorInputPort("end_effector_desired_position", 3)
        self._velocity_input = self.DeclareVectorInputPort("end_effector_desired_velocity", 3)
        self._force_input = self.DeclareVectorInputPort("end_effector_external_force", external_force_size)
        self._query_input = self.DeclareAbstractInputPort("geometry_query", AbstractValue.Make(QueryObject()))
        self._tilt_input = self.DeclareVectorInputPort("trunk_tilt", TILT_SIZE)
        self._applied_input = self.DeclareVectorInputPort("applied_command", nv)

        self._command_state = self.DeclareDiscreteState(nv)
        self._acceleration_state = self.DeclareDiscreteState(nv)
        self._twist_state = self.DeclareDiscreteState(ne)
        self._status_state = self.DeclareDiscreteState(1)
        self._status_count_state = self.DeclareDiscreteState(len(ControllerStatus))
        self._binding_count_state = self.DeclareDiscreteState(len(self.qp.binding_families))
        self._relaxed_binding_count_state = self.DeclareDiscreteState(len(self.qp.binding_families))
        self._within_noise_count_state = self.DeclareDiscreteState(1)
        self._stopped_cause_count_state = self.DeclareDiscreteState(len(self.qp.binding_families))
        self.DeclarePeriodicDiscreteUpdateEvent(float(config.period), 0.0, self._update)
        self._command_output = self.DeclareStateOutputPort("velocity_command", self._command_state)
        self._acceleration_output = self.DeclareStateOutputPort("acceleration", self._acceleration_state)
        self._twist_output = self.DeclareStateOutputPort("predicted_stability_twists", self._twist_state)
        self._status_output = self.DeclareStateOutputPort("status", self._status_state)
        self._status_count_output = self.DeclareStateOutputPort("periods_by_status", self._status_count_state)
        self._binding_count_output = self.DeclareStateOutputPort("periods_by_binding", self._binding_count_state)
        self._relaxed_binding_count_output = self.DeclareStateOutputPort(
            "relaxed_periods_by_binding", self._relaxed_binding_count_state)
        self._within_noise_count_output = self.DeclareStateOutputPort(
            "relaxed_periods_within_noise", self._within_noise_count_state)
        self._stopped_cause_count_output = self.DeclareStateOutputPort(
            "stopped_periods_by_cause", self._stopped_cause_count_state)
        # Per context, so that two contexts never share numbers: what the StcQp overwrites every
        # period (its plant contexts, the programs it solves).
        self._workspace = Scratch(self, "workspace", self.qp.new_workspace)

    # Ports.

    def get_configuration_input_port(self) -> InputPort:
        return self._configuration_input

    def get_end_effector_desired_position_input_port(self) -> InputPort:
        return self._position_input

    def get_end_effector_desired_velocity_input_port(self) -> InputPort:
        return self._velocity_input

    def get_end_effector_external_force_input_port(self) -> InputPort:
        return self._force_input

    def get_geometry_query_input_port(self) -> InputPort:
        return self._query_input

    def get_trunk_tilt_input_port(self) -> InputPort:
        return self._tilt_input

    def get_velocity_command_output_port(self) -> OutputPort:
        return self._command_output

    def get_acceleration_output_port(self) -> OutputPort:
        return self._acceleration_output

    def get_predicted_stability_twists_output_port(self) -> OutputPort:
        return self._twist_output

    def get_status_output_port(self) -> OutputPort:
        return self._status_output

    def get_periods_by_status_output_port(self) -> OutputPort:
        return self._status_count_output

    def get_periods_by_binding_output_port(self) -> OutputPort:
        return self._binding_count_output

    def get_relaxed_periods_by_binding_output_port(self) -> OutputPort:
        return self._relaxed_binding_count_output

    def get_stopped_periods_by_cause_output_port(self) -> OutputPort:
        return self._stopped_cause_count_output

    def get_relaxed_periods_within_noise_output_port(self) -> OutputPort:
        return self._within_noise_count_output

    def workspace(self, context: Context) -> Workspace:
        """The Workspace this controller solves in, in `context` (its own per context): its
        programs hold the numbers of the last period solved there.

        Args:
            context: A context of this controller.

        Returns:
            The Workspace.
        """
        return self._workspace.get(context)

    def next_update(self, context: Context) -> StcQpResult:
        """What the next periodic update of `context` would set, as an StcQpResult.

        Args:
            context: A context of this controller.

        Returns:
            The StcQpResult of the update (its `linearisation` None).
        """
        return self.update_of(self.EvalUniquePeriodicDiscreteUpdate(context))

    def update_of(self, values: DiscreteValues) -> StcQpResult:
        """The StcQpResult held by this controller's DiscreteValues `values`.

        Args:
            values: DiscreteValues of this controller, as its context or an update holds them.

        Returns:
            Copies of the command, acceleration, predicted twists and status (its
            `linearisation` None).
        """
        return StcQpResult(
            command=values.get_vector(self._command_state).get_value().copy(),
            acceleration=values.get_vector(self._acceleration_state).get_value().copy(),
            predicted_stability_twists=values.get_vector(self._twist_state).get_value().copy(),
            status=ControllerStatus(int(values.get_vector(self._status_state).GetAtIndex(0))))

    def set_previous_command(self, context: Context, command: ArrayLike) -> None:
        """Sets the command of the last period (rad/s), from which the next one starts.

        Args:
            context: A context of this controller.
            command: q̇_v = (ω_L, ω_R, q̇_m…) (rad/s).

        Raises:
            ValueError: If `command` has the wrong shape or an entry that is NaN or ±inf.
        """
        command = checked_vector(command, self.robot.reduced_velocity_count, "StcQpController.set_previous_command: "
                                 "command", "the robot's velocities q̇_v in rad/s")
        context.SetDiscreteState(self._command_state, command)

    def _update(self, context, discrete_state):
        q, desired_position, desired_velocity, force, tilt = eval_finite_inputs(
            self, context, (self._configuration_input, self._position_input, self._velocity_input),
            optional=(self._force_input, self._tilt_input))
        if self._applied_input.HasValue(context):  # a robot across a wire: where it is, not where we sent it
            (previous,) = eval_finite_inputs(self, context, (self._applied_input,))
        else:
            previous = context.get_discrete_state(self._command_state).get_value()
        last_status = context.get_discrete_state(self._status_state).GetAtIndex(0)
        result = self.qp.solve_unchecked(  # the inputs are sized by their ports and checked finite above
            context.get_time(), q, previous, desired_position, desired_velocity,
            external_force=None if force is None else spatial_force(force),
            query_object=self._query_input.Eval(context) if self._query_input.HasValue(context) else None,
            workspace=self._workspace.get(context), tilt=tilt,
            was_recovering=last_status == ControllerStatus.RECOVERING)
        status = int(result.status)
        discrete_state.set_value(self._command_state, result.command)
        discrete_state.set_value(self._acceleration_state, result.acceleration)
        discrete_state.set_value(self._twist_state, result.predicted_stability_twists)
        discrete_state.set_value(self._status_state, [status])
        counts = discrete_state.get_mutable_vector(self._status_count_state)
        counts.SetAtIndex(status, counts.GetAtIndex(status) + 1.0)
        if result.within_noise:
            within = discrete_state.get_mutable_vector(self._within_noise_count_state)
            within.SetAtIndex(0, within.GetAtIndex(0) + 1.0)
        if result.binding:
            bound = np.array([name in result.binding for name in self.qp.binding_families], dtype=float)
            binding = discrete_state.get_mutable_vector(self._binding_count_state)
            binding.SetFromVector(binding.get_value() + bound)
            if status == ControllerStatus.TASK_RELAXED:
                relaxed = discrete_state.get_mutable_vector(self._relaxed_binding_count_state)
                relaxed.SetFromVector(relaxed.get_value() + bound)
        if result.unmet:
            unmet = np.array([name in result.unmet for name in self.qp.binding_families], dtype=float)
            stopped = discrete_state.get_mutable_vector(self._stopped_cause_count_state)
            stopped.SetFromVector(stopped.get_value() + unmet)
