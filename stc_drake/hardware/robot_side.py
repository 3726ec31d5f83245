"""The robot's side of the wire: its status out, and the guard that lets only fresh, well-formed
commands reach its actuators.

Times are the robot's clock (its simulation time, s); on the wire they are microseconds. A
control period Δt begins at kΔt; the status of the state at kΔt goes out half a plant step
before it, and the guard takes the period's command in three quarters of a step after it, so
that the plant's next step runs on it as it would on the planner's own output.
"""

import warnings

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, EventStatus, InputPort, LeafSystem, OutputPort

from stc_drake.config.wire import WireFaultsConfig
from stc_drake.errors import WireWarning
from stc_drake.geometry.differential_drive import BASE_POSE_SIZE, WHEEL_COUNT, base_velocity
from stc_drake.hardware.delay_line import DelayLine
from stc_drake.hardware.messages import (
    APPLYING,
    BRAKING,
    HOLDING,
    UNREADABLE,
    command_problem,
    robot_command,
    robot_status,
    to_seconds,
    to_utime,
)
from stc_drake.hardware.rates import acceleration_reach, brake_step, exceeds_limits, limited_step
from stc_drake.planning.tilt import TILT_SIZE
from stc_drake.robots.robot_model import RobotModel

COMMAND_AGE_PERIODS = 2.0  # by default, a command answering a status older than this many periods is not applied
GUARD_COUNTS = ("received", "applied", "held", "braked", "refused", "expired", "lost", "ramped")


def poll_point(context) -> EventStatus:
    """A publish event that does nothing: the step boundary it makes is where the simulator polls
    its LCM buses (an LcmInterfaceSystem does, as the simulator looks for its next event)."""
    return EventStatus.DidNothing()


def wire_delay_periods(largest_age: float, period: float) -> int:
    """The `controller.estimator.delay_periods` a wire gives: the whole control periods (s) in the
    largest age (s) of the commands the robot applied. A command applied in the period whose
    state it answers is `largest_age` < Δt old (three quarters of a plant step in one process),
    which is the timing of a run without a wire: 0."""
    return int(np.floor(largest_age / period + 1e-9))


def named_counts(context: Context, index, names) -> dict[str, int]:
    """A system's counts, held in its discrete state `index` of `context`, by their `names`."""
    return {name: int(round(value)) for name, value in zip(names, context.get_discrete_state(index).get_value())}


def planned_joint_names(robot: RobotModel) -> list[str]:
    """The names of the planned joints in the order of q̇_v: the wheels, then the arm's."""
    return [joint.name() for joint in robot.wheel_joints + robot.arm_joints]


class StatusSender(LeafSystem):
    """The robot's `robot_status` of its measured state, for an LcmPublisherSystem.

    Inputs: `configuration` q and `velocity` q̇_v (as measured), `wheel_angles` (rad),
    `joint_torques` (the actuators', order of q̇_v; N·m, N; `add_robot_driver` gives those of
    the plant's last step before the status), `trunk_tilt` (roll, pitch (rad)
    and their rates (rad/s)), and the CommandGuard's `applied_velocity` (its velocity_command)
    and `driver_state`. Output `status_message`: the status of the state at the control
    period boundary nearest the time it is evaluated, numbered from 1 at t = 0.

    Args:
        robot: The planner's RobotModel of the robot.
        period: Δt (s).

    .. pydrake_system::

        name: StatusSender
        input_ports:
        - configuration
        - velocity
        - wheel_angles
        - joint_torques
        - trunk_tilt
        - applied_velocity
        - driver_state
        output_ports:
        - status_message
    """

    def __init__(self, robot: RobotModel, period: float):
        super().__init__()
        self._names, self._period, self._geometry = planned_joint_names(robot), float(period), robot.geometry
        nv = robot.reduced_velocity_count
        self._inputs = {name: self.DeclareVectorInputPort(name, size) for name, size in (
            ("configuration", robot.configuration_size), ("velocity", nv), ("wheel_angles", WHEEL_COUNT),
            ("joint_torques", nv), ("trunk_tilt", TILT_SIZE), ("applied_velocity", nv), ("driver_state", 1))}
        self.DeclareAbstractOutputPort("status_message", lambda: AbstractValue.Make(robot_status()), self._calc)

    def get_input(self, name: str) -> InputPort:
        return self._inputs[name]

    def get_status_message_output_port(self) -> OutputPort:
        return self.GetOutputPort("status_message")

    def _calc(self, context, output):
        q, v = self._inputs["configuration"].Eval(context), self._inputs["velocity"].Eval(context)
        index = int(np.floor(context.get_time() / self._period + 0.5 + 1e-9))  # the period boundary ahead
        message = robot_status()
        message.utime = to_utime(index * self._period)
        message.sequence = index + 1
        message.num_joints = len(self._names)
        message.joint_name = list(self._names)
        message.position = [*self._inputs["wheel_angles"].Eval(context), *q[BASE_POSE_SIZE:]]
        message.velocity = list(v)
        message.effort = list(self._inputs["joint_torques"].Eval(context))
        message.base_pose = list(q[:BASE_POSE_SIZE])
        message.base_twist = list(base_velocity(q[2], v[:WHEEL_COUNT], self._geometry))
        message.applied_velocity = list(self._inputs["applied_velocity"].Eval(context))
        message.driver_state = int(self._inputs["driver_state"].Eval(context)[0])
        message.trunk_tilt = list(self._inputs["trunk_tilt"].Eval(context))
        output.set_value(message)


class CommandGuard(LeafSystem):
    """What of the planner's commands reaches the robot's actuators: once per control period
    (at `offset` into it) the newest command that arrived, if it is well-formed and fresh;
    else the last one's rates held while it is valid; else a brake to rest.

    A command is refused (counted, nothing of it applied, and the brake applies until a good
    one comes, those on the wire behind it dropped) if its joints are not the robot's planned
    joints by name and order, a value is not finite, or its bytes do not decode as a
    robot_command. It has expired past its `valid_until`, or once the status it answers is
    more than `age_limit_periods` old; the rates then brake to rest at the acceleration limits.
    The joints' reference always accelerates at (the new rates − the last)/Δt, whatever the
    command's `acceleration` says; rates the limits cannot reach in one period from the applied
    ones (the first after a brake) are approached at them, and the status says HOLDING. A
    command numbered below the last (a planner started again) is warned of, and applied if
    fresh.
    The wire faults act here: commands arriving in `drop_commands` are lost, and every command
    waits `command_latency_periods` periods before it is taken.

    Input `command_message` (a robot_command, from an LcmSubscriberSystem). Outputs
    `velocity_command` and `acceleration` (order of q̇_v) for the robot, `driver_state` (what it
    did this period: messages.APPLYING, HOLDING or BRAKING), and `counts`, the
    periods or commands of each of GUARD_COUNTS: received (new commands), applied, held,
    braked, refused, expired (periods a command was too old), lost (to the fault), ramped.
    `command_ages` gives how old the applied commands were: the delay the wire gives the planner
    (`wire_delay_periods`).

    Args:
        robot: The planner's RobotModel of the robot.
        period: Δt (s).
        offset: When in each period the command is taken (s).
        faults: The wire's faults (WireFaultsConfig).
        age_limit_periods: The oldest status (in periods) a command applied may answer.
        poll_offset: A time in each period (s) before `offset` at which the simulation stops for
            nothing, so that an LcmInterfaceSystem polls the bus there (`StatusReader`'s).

    .. pydrake_system::

        name: CommandGuard
        input_ports:
        - command_message
        output_ports:
        - velocity_command
        - acceleration
        - driver_state
        - counts
    """

    def __init__(self, robot: RobotModel, period: float, offset: float, faults: WireFaultsConfig,
                 age_limit_periods: float = COMMAND_AGE_PERIODS, poll_offset: float | None = None):
        super().__init__()
        self._names, self._period, self._faults = planned_joint_names(robot), float(period), faults
        self._age_limit = float(age_limit_periods) * self._period
        self._limits = acceleration_reach(robot)
        nv = self._nv = robot.reduced_velocity_count
        self._input = self.DeclareAbstractInputPort("command_message", AbstractValue.Make(robot_command()))
        # The applied rates and acceleration, and the last applied command's status utime (s) and
        # valid_until (s), and the last sequence number seen.
        self._rates = self.DeclareDiscreteState(nv)
        self._acceleration = self.DeclareDiscreteState(nv)
        self._applied = self.DeclareDiscreteState([-np.inf, -np.inf, 0.0, 0.0])  # and the last unreadable one's
        self._counts = self.DeclareDiscreteState(len(GUARD_COUNTS))
        self._driver_state = self.DeclareDiscreteState([float(BRAKING)])
        self._ages = self.DeclareDiscreteState(2)  # the sum and the largest of the applied commands' ages (s)
        latency = faults.command_latency_periods
        # The commands on their way, as records: status utime (s), valid_until (s), rates.
        self._line = DelayLine(latency + 1, 2 + nv) if latency else None
        if self._line is not None:
            self._queue = self.DeclareDiscreteState(self._line.initial())
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, float(offset), self._update)
        if poll_offset is not None:  # a step boundary there, after which the bus is polled
            self.DeclarePeriodicPublishEvent(self._period, float(poll_offset), poll_point)
        self.DeclareStateOutputPort("velocity_command", self._rates)
        self.DeclareStateOutputPort("acceleration", self._acceleration)
        self.DeclareStateOutputPort("driver_state", self._driver_state)
        self.DeclareStateOutputPort("counts", self._counts)

    def get_command_message_input_port(self) -> InputPort:
        return self._input

    def get_velocity_command_output_port(self) -> OutputPort:
        return self.GetOutputPort("velocity_command")

    def get_acceleration_output_port(self) -> OutputPort:
        return self.GetOutputPort("acceleration")

    def get_counts_output_port(self) -> OutputPort:
        return self.GetOutputPort("counts")

    def counts(self, context: Context) -> dict[str, int]:
        """The counts of GUARD_COUNTS in this system's `context`."""
        return named_counts(context, self._counts, GUARD_COUNTS)

    def command_ages(self, context: Context) -> tuple[float, float]:
        """(the mean, the largest) age (s) of the commands applied so far in this system's
        `context`: how long after the state of the status they answer the robot took them in."""
        total, largest = context.get_discrete_state(self._ages).get_value()
        applied = self.counts(context)["applied"]
        return (total / applied if applied else 0.0), float(largest)

    def _update(self, context, discrete_state):
        t = context.get_time()
        k = int(np.floor(t / self._period + 1e-9))
        nv = self._nv
        counts = dict(zip(GUARD_COUNTS, context.get_discrete_state(self._counts).get_value()))
        status_time, valid_until, last_seen, last_unreadable = context.get_discrete_state(self._applied).get_value()
        message = self._input.Eval(context)
        unreadable = message.num_joints == UNREADABLE
        record = None
        if (unreadable and message.sequence != last_unreadable) or (not unreadable and message.sequence != last_seen):
            if unreadable:
                last_unreadable = message.sequence
            else:
                if message.sequence < last_seen:  # a planner started again, or one out of order: fresh or not
                    warnings.warn(WireWarning(f"at t = {t:.3f} s command {message.sequence} came after command "
                                              f"{int(last_seen)}: out of sequence (a planner started again?)"),
                                  stacklevel=2)
                last_seen = message.sequence
            counts["received"] += 1
            if self._faults.drop_commands.covers(t):
                counts["lost"] += 1
            elif problem := command_problem(message, self._names):
                counts["refused"] += 1
                status_time = valid_until = -np.inf  # the last command is not held past a bad one: a brake
                warnings.warn(WireWarning(f"at t = {t:.3f} s the robot refused command {message.sequence}: "
                                          f"{problem}; nothing of it is applied, and the robot brakes"),
                              stacklevel=2)
            else:
                record = np.concatenate([[to_seconds(message.status_utime), to_seconds(message.valid_until)],
                                         message.velocity])
        if self._line is not None:
            refused_now = counts["refused"] > context.get_discrete_state(self._counts).GetAtIndex(
                GUARD_COUNTS.index("refused"))  # nor are those on the wire behind a bad one
            queue = self._line.initial() if refused_now else context.get_discrete_state(self._queue).get_value()
            if record is not None:
                queue = self._line.push(queue, k + self._faults.command_latency_periods, record)
            record, queue = self._line.take_due(queue, k)
            discrete_state.get_mutable_vector(self._queue).SetFromVector(queue)
        rates = context.get_discrete_state(self._rates).get_value()
        if record is not None:
            status_time, valid_until = record[:2]
        fresh = t <= valid_until and t - status_time <= self._age_limit
        if record is not None and fresh:
            target = record[2:]
            driver_state = APPLYING
            if exceeds_limits(rates, target, self._limits, self._period):
                target = limited_step(rates, target, self._limits, self._period)
                counts["ramped"] += 1
                driver_state = HOLDING  # not the command as sent: the planner plans on from these rates
            # The acceleration the joints' reference integrates is the one that takes the rates to the
            # command's: the command's own is not trusted to agree with them.
            acceleration = (target - rates) / self._period
            counts["applied"] += 1
            total, largest = context.get_discrete_state(self._ages).get_value()
            discrete_state.get_mutable_vector(self._ages).SetFromVector(
                [total + t - status_time, max(largest, t - status_time)])
        elif fresh:
            target, acceleration = rates.copy(), np.zeros(nv)
            counts["held"] += 1
            driver_state = HOLDING
        else:
            target = brake_step(rates, self._limits, self._period)
            acceleration = (target - rates) / self._period
            counts["braked"] += 1
            counts["expired"] += record is not None
            driver_state = BRAKING
        discrete_state.get_mutable_vector(self._driver_state).SetAtIndex(0, float(driver_state))
        discrete_state.get_mutable_vector(self._rates).SetFromVector(target)
        discrete_state.get_mutable_vector(self._acceleration).SetFromVector(acceleration)
        discrete_state.get_mutable_vector(self._applied).SetFromVector(
            [status_time, valid_until, last_seen, last_unreadable])
        discrete_state.get_mutable_vector(self._counts).SetFromVector([counts[name] for name in GUARD_COUNTS])
