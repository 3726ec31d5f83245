"""The planner's side of the wire: the robot's status in, as the ports a simulated robot gives,
and the planner's command out, replaced by a safe stop when the status is stale.

Times are the planner's clock (its simulation time, s); the wire's are the robot's, and the
reader keeps the offset between the two from the robot's first status (0 in one process,
where they share a clock). In each
control period the reader takes the newest status in a quarter plant step before kΔt, the
planner plans at kΔt, and the sender makes the command a quarter step after it.
"""

import math
import warnings

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, InputPort, LeafSystem

from stc_drake.config.wire import WireConfig, WireFaultsConfig
from stc_drake.errors import WireWarning
from stc_drake.geometry.differential_drive import BASE_POSE_SIZE, WHEEL_COUNT, advance_base_pose
from stc_drake.hardware.delay_line import DelayLine
from stc_drake.hardware.messages import APPLYING, robot_command, robot_status, status_problem, to_seconds, to_utime
from stc_drake.hardware.rates import acceleration_reach, brake_step, exceeds_limits, limited_step
from stc_drake.hardware.robot_side import named_counts, planned_joint_names, poll_point
from stc_drake.planning.decision import ControllerStatus
from stc_drake.planning.tilt import TILT_SIZE
from stc_drake.robots.robot_model import RobotModel

READER_COUNTS = ("received", "refused", "lost", "out_of_sequence", "missed", "jumps")
SENDER_COUNTS = ("sent", "safe_stops", "ramped")


class StatusReader(LeafSystem):
    """The robot's newest well-formed status, once per control period, as a simulated robot's
    ports.

    At each period (at `offset` into it) it takes the status that arrived, if it is new: one
    with a wrong joint count or name or a non-finite value is refused (counted, a warning), one
    numbered at or below the last is out of sequence (counted; the sender then stops), one arriving
    in the fault's `drop_status` outage is lost, and every one waits the fault's
    `status_latency_periods` before it is taken. A period with no new status is missed, and the
    planner plans from the last. A status whose pose or joints lie further from where the
    robot's driver took the previous one (at the mean of the two statuses' applied rates, the
    last command's where the driver applied it) than `wire.jump_position` (m) or
    `wire.jump_angle_deg` is a jump (counted, a warning): reported, and planned from.

    Input `status_message` (a robot_status, from an LcmSubscriberSystem). Outputs
    `configuration` q, `velocity` q̇_v, `wheel_angles` (rad), `trunk_tilt` (roll, pitch, their
    rates), `joint_positions` (the wheels' angles and the arm's, order of q̇_v), `stamp` (the
    status's utime (s), its sequence number, 1 if the period's status came out of sequence, and
    its driver_state), `applied_velocity` (the rates the robot's driver runs at) and `counts`
    (of READER_COUNTS).

    Args:
        robot: The planner's RobotModel.
        period: Δt (s).
        offset: When in each period the status is taken (s).
        wire: The wire's settings (WireConfig).
        faults: The wire's faults (WireFaultsConfig).
        poll_offset: A time in each period (s) before `offset` at which the simulation stops
            for nothing, so that an LcmInterfaceSystem polls the bus there: at real time, a
            status that arrived while the simulation waited is then taken this period.

    .. pydrake_system::

        name: StatusReader
        input_ports:
        - status_message
        output_ports:
        - configuration
        - velocity
        - wheel_angles
        - trunk_tilt
        - joint_positions
        - stamp
        - applied_velocity
        - counts
    """

    def __init__(self, robot: RobotModel, period: float, offset: float, wire: WireConfig,
                 faults: WireFaultsConfig, poll_offset: float | None = None):
        super().__init__()
        self._names, self._period, self._faults = planned_joint_names(robot), float(period), faults
        self._geometry = robot.geometry
        nq, nv = self._nq, self._nv = robot.configuration_size, robot.reduced_velocity_count
        prismatic = np.asarray(robot.arm_scenario_scale) == 1.0
        angle = math.radians(wire.jump_angle_deg)
        self._arm_jump = np.where(prismatic, wire.jump_position, angle)
        self._jump_position, self._jump_angle = wire.jump_position, angle
        self._message_input = self.DeclareAbstractInputPort("status_message", AbstractValue.Make(robot_status()))
        self._configuration = self.DeclareDiscreteState(nq)
        self._velocity = self.DeclareDiscreteState(nv)
        self._wheel_angles = self.DeclareDiscreteState(WHEEL_COUNT)
        self._tilt = self.DeclareDiscreteState(TILT_SIZE)
        # The status in use: its utime on the planner's clock (s), sequence, 1 if the period's came out of
        # sequence, driver_state; and the robot's clock less the planner's (s), from the first status.
        self._stamp = self.DeclareDiscreteState([-np.inf, 0.0, 0.0, float(APPLYING), 0.0])
        self._applied = self.DeclareDiscreteState(nv)
        self._arrived = self.DeclareDiscreteState([0.0])  # the sequence number of the last status to arrive
        self._counts = self.DeclareDiscreteState(len(READER_COUNTS))
        latency = faults.status_latency_periods
        self._line = DelayLine(latency + 1, self._record_size()) if latency else None
        if self._line is not None:  # the statuses on their way, as records
            self._queue = self.DeclareDiscreteState(self._line.initial())
        self.DeclareInitializationDiscreteUpdateEvent(self._take_first)  # after the subscriber's
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, float(offset), self._take)
        if poll_offset is not None:  # a step boundary there, after which the bus is polled
            self.DeclarePeriodicPublishEvent(self._period, float(poll_offset), poll_point)
        self.DeclareStateOutputPort("configuration", self._configuration)
        self.DeclareStateOutputPort("velocity", self._velocity)
        self.DeclareStateOutputPort("wheel_angles", self._wheel_angles)
        self.DeclareStateOutputPort("trunk_tilt", self._tilt)
        self.DeclareVectorOutputPort("joint_positions", nv, self._calc_joint_positions,
                                     {self.discrete_state_ticket(self._configuration),
                                      self.discrete_state_ticket(self._wheel_angles)})
        self.DeclareStateOutputPort("stamp", self._stamp)
        self.DeclareStateOutputPort("applied_velocity", self._applied)
        self.DeclareStateOutputPort("counts", self._counts)

    def get_status_message_input_port(self) -> InputPort:
        return self._message_input

    def counts(self, context: Context) -> dict[str, int]:
        """The counts of READER_COUNTS in this system's `context`."""
        return named_counts(context, self._counts, READER_COUNTS)

    def _calc_joint_positions(self, context, output: BasicVector):
        q = context.get_discrete_state(self._configuration).get_value()
        output.SetFromVector(np.concatenate([context.get_discrete_state(self._wheel_angles).get_value(),
                                             q[BASE_POSE_SIZE:]]))

    # A status as numbers: sequence, utime (s), driver_state, base pose, positions, rates, applied
    # rates, tilt.
    def _record_size(self) -> int:
        return 3 + BASE_POSE_SIZE + 3 * self._nv + TILT_SIZE

    def _record(self, message) -> np.ndarray:
        return np.concatenate([[message.sequence, to_seconds(message.utime), message.driver_state],
                               message.base_pose, message.position, message.velocity, message.applied_velocity,
                               message.trunk_tilt])

    def _fields(self, record) -> dict:
        nv, start = self._nv, 3 + BASE_POSE_SIZE
        return {"sequence": record[0], "time": record[1], "driver_state": record[2],
                "base_pose": record[3:start], "position": record[start:start + nv],
                "velocity": record[start + nv:start + 2 * nv], "applied": record[start + 2 * nv:start + 3 * nv],
                "tilt": record[start + 3 * nv:]}

    def _take_first(self, context, discrete_state):
        message = self._message_input.Eval(context)
        problem = status_problem(message, self._names) if message.sequence > 0 else "no status has arrived"
        if problem:
            raise RuntimeError(f"{self.get_name()}: the robot's first status is unusable: {problem}")
        offset = to_seconds(message.utime) - context.get_time()
        self._store(self._record(message), discrete_state, offset)
        discrete_state.get_mutable_vector(self._arrived).SetAtIndex(0, float(message.sequence))
        discrete_state.get_mutable_vector(self._counts).SetAtIndex(READER_COUNTS.index("received"), 1.0)

    def _take(self, context, discrete_state):
        t = context.get_time()
        k = int(round(t / self._period))
        counts = dict(zip(READER_COUNTS, context.get_discrete_state(self._counts).get_value()))
        utime, sequence, _, _, offset = context.get_discrete_state(self._stamp).get_value()
        arrived = self._message_input.Eval(context)
        record = None
        if arrived.sequence != context.get_discrete_state(self._arrived).GetAtIndex(0):
            discrete_state.get_mutable_vector(self._arrived).SetAtIndex(0, float(arrived.sequence))
            counts["received"] += 1
            if self._faults.drop_status.covers(t):
                counts["lost"] += 1
            elif problem := status_problem(arrived, self._names):
                counts["refused"] += 1
                warnings.warn(WireWarning(f"at t = {t:.3f} s the planner refused status {arrived.sequence}: "
                                          f"{problem}"), stacklevel=2)
            else:
                record = self._record(arrived)
        if self._line is not None:
            queue = context.get_discrete_state(self._queue).get_value()
            if record is not None:
                queue = self._line.push(queue, k + self._faults.status_latency_periods, record)
            record, queue = self._line.take_due(queue, k)
            discrete_state.get_mutable_vector(self._queue).SetFromVector(queue)
        out_of_sequence = False
        if record is None:
            counts["missed"] += 1
        elif record[0] <= sequence and record[1] - offset <= utime:  # older: a lower number, no later a stamp
            counts["out_of_sequence"] += 1
            counts["missed"] += 1
            out_of_sequence = True
            warnings.warn(WireWarning(f"at t = {t:.3f} s status {int(record[0])} came after status "
                                      f"{int(sequence)}: out of sequence; the planner stops safely"), stacklevel=2)
        else:
            if record[0] <= sequence:  # a lower number and a later stamp: the robot's driver started again
                warnings.warn(WireWarning(f"at t = {t:.3f} s status {int(record[0])} came after status "
                                          f"{int(sequence)}, stamped later: the robot's driver started again?"),
                              stacklevel=2)
            if self._jumped(context, self._fields(record), record[1] - offset - utime):
                counts["jumps"] += 1
                warnings.warn(WireWarning(
                    f"at t = {t:.3f} s the measured state jumped: status {int(record[0])} lies further from "
                    "where the robot's driver took the previous one than wire.jump_position or "
                    "wire.jump_angle_deg"), stacklevel=2)
            self._store(record, discrete_state, offset)
        discrete_state.get_mutable_vector(self._stamp).SetAtIndex(2, float(out_of_sequence))
        discrete_state.get_mutable_vector(self._counts).SetFromVector([counts[name] for name in READER_COUNTS])

    def _jumped(self, context, status, elapsed):
        """Whether `status` (a record's fields) lies beyond the jump tolerances from the last
        status moved on `elapsed` seconds at the mean of the two statuses' applied rates."""
        q = context.get_discrete_state(self._configuration).get_value()
        rates = 0.5 * (context.get_discrete_state(self._applied).get_value() + status["applied"])
        pose = advance_base_pose(q[:BASE_POSE_SIZE], rates[:WHEEL_COUNT], elapsed, self._geometry)
        arm = q[BASE_POSE_SIZE:] + rates[WHEEL_COUNT:] * elapsed
        measured = status["base_pose"]
        heading = math.remainder(measured[2] - pose[2], math.tau)
        return bool(np.hypot(*(measured[:2] - pose[:2])) > self._jump_position or abs(heading) > self._jump_angle
                    or np.any(np.abs(status["position"][WHEEL_COUNT:] - arm) > self._arm_jump))

    def _store(self, record, discrete_state, offset):
        """Holds the status of `record` as the one in use; `offset` is the robot's clock less the
        planner's (s)."""
        status = self._fields(record)
        position = status["position"]
        discrete_state.get_mutable_vector(self._configuration).SetFromVector(
            np.concatenate([status["base_pose"], position[WHEEL_COUNT:]]))
        discrete_state.get_mutable_vector(self._velocity).SetFromVector(status["velocity"])
        discrete_state.get_mutable_vector(self._wheel_angles).SetFromVector(position[:WHEEL_COUNT])
        discrete_state.get_mutable_vector(self._tilt).SetFromVector(status["tilt"])
        discrete_state.get_mutable_vector(self._applied).SetFromVector(status["applied"])
        discrete_state.get_mutable_vector(self._stamp).SetFromVector(
            [status["time"] - offset, status["sequence"], 0.0, status["driver_state"], offset])


class CommandSender(LeafSystem):
    """The planner's `robot_command` of each control period, made at `offset` into it.

    It sends the planner's velocity_command, acceleration and status, answering the reader's
    status (its utime, and valid_until, on the robot's clock, which the reader's stamp relates to
    the planner's), valid until that status's utime plus `wire.command_lifetime_periods`
    periods. When
    that status is older than `wire.max_status_age_periods` periods, or came out of sequence,
    it sends a safe stop instead (the rates braked towards rest at the acceleration limits,
    status SAFE_STOP; counted, a warning at the first of a stretch); a command the limits
    cannot reach in one period from the last one sent (the first after a stop) is approached at
    them (counted as ramped). The positions it sends are the status's, moved on at the last
    rates to the period's start and at the mean of the last and the new rates over the period
    (the constant acceleration's): where the joints reach at the period's end, anchored on what
    the robot measured each period.

    Where a status measured after the robot took the last command in says its driver did not
    apply it (it held the one before, or braked), the robot's own rates replace the last one
    sent, here and at the
    `applied_command` output, from which the planner's next period starts: after a stop on the
    wire the planner plans on from where the robot is, within its limits and its STC.

    Inputs: `velocity_command`, `acceleration` and `status` (the planner's), `stamp`,
    `joint_positions` and `applied_velocity` (the reader's). Outputs `command_message` (for an
    LcmPublisherSystem), `applied_command` (the rates the robot runs at, for the planner),
    `sent_status` (the ControllerStatus of the last command sent) and `counts` (of SENDER_COUNTS).

    Args:
        robot: The planner's RobotModel.
        period: Δt (s).
        offset: When in each period the command is made (s).
        wire: The wire's settings (WireConfig).

    .. pydrake_system::

        name: CommandSender
        input_ports:
        - velocity_command
        - acceleration
        - status
        - stamp
        - joint_positions
        - applied_velocity
        output_ports:
        - command_message
        - applied_command
        - sent_status
        - counts
    """

    def __init__(self, robot: RobotModel, period: float, offset: float, wire: WireConfig):
        super().__init__()
        self._names, self._period, self._wire = planned_joint_names(robot), float(period), wire
        self._limits = acceleration_reach(robot)
        nv = self._nv = robot.reduced_velocity_count
        self._inputs = {name: self.DeclareVectorInputPort(name, size) for name, size in (
            ("velocity_command", nv), ("acceleration", nv), ("status", 1), ("stamp", 5), ("joint_positions", nv),
            ("applied_velocity", nv))}
        self._rates = self.DeclareDiscreteState(nv)  # the last sent
        self._positions = self.DeclareDiscreteState(nv)
        self._acceleration = self.DeclareDiscreteState(nv)
        # sequence, the status answered (sequence, utime (s)), valid until (s), controller status, sent at (s),
        # stopping (1 while it sends safe stops)
        self._header = self.DeclareDiscreteState(7)
        self._counts = self.DeclareDiscreteState(len(SENDER_COUNTS))
        self._offset = float(offset)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, self._offset, self._send)
        self.DeclareAbstractOutputPort("command_message", lambda: AbstractValue.Make(robot_command()),
                                       self._calc_message, {self.all_state_ticket()})
        self.DeclareVectorOutputPort("applied_command", nv, self._calc_applied,
                                     {self.all_state_ticket(), self._inputs["stamp"].ticket(),
                                      self._inputs["applied_velocity"].ticket()})
        self.DeclareVectorOutputPort("sent_status", 1, self._calc_sent_status,
                                     {self.discrete_state_ticket(self._header)})
        self.DeclareStateOutputPort("counts", self._counts)

    def get_input(self, name: str) -> InputPort:
        return self._inputs[name]

    def _calc_sent_status(self, context, output: BasicVector):
        output.SetAtIndex(0, context.get_discrete_state(self._header).GetAtIndex(4))

    def counts(self, context: Context) -> dict[str, int]:
        """The counts of SENDER_COUNTS in this system's `context`."""
        return named_counts(context, self._counts, SENDER_COUNTS)

    def _send(self, context, state):
        t = context.get_time()
        header = context.get_discrete_state(self._header).get_value().copy()
        counts = dict(zip(SENDER_COUNTS, context.get_discrete_state(self._counts).get_value()))
        last = self._applied_rates(context)
        status_time, status_sequence, out_of_sequence, _, offset = self._inputs["stamp"].Eval(context)
        age = t - status_time
        if age > self._wire.max_status_age_periods * self._period or out_of_sequence:
            rates = brake_step(last, self._limits, self._period)
            acceleration = (rates - last) / self._period
            status = ControllerStatus.SAFE_STOP
            counts["safe_stops"] += 1
            if not header[6]:
                why = "came out of sequence" if out_of_sequence else f"is {age * 1e3:.0f} ms old"
                warnings.warn(WireWarning(f"at t = {t:.3f} s the robot's status {why}: the planner stops "
                                          "safely until a fresh one arrives"), stacklevel=2)
            header[6] = 1.0
        else:
            rates = self._inputs["velocity_command"].Eval(context)
            status = self._inputs["status"].Eval(context)[0]
            if exceeds_limits(last, rates, self._limits, self._period):
                rates = limited_step(last, rates, self._limits, self._period)
                counts["ramped"] += 1
            acceleration = (rates - last) / self._period  # the planner's own, where it planned from `last`
            header[6] = 0.0
        # From the status's positions: at the last rates to the period's start, then at the mean of the
        # last and the new ones over the period (its constant acceleration).
        start = t - self._offset
        positions = (self._inputs["joint_positions"].Eval(context) + last * max(start - status_time, 0.0)
                     + 0.5 * (last + rates) * self._period)
        robot_status_time = status_time + offset  # on the robot's clock
        header[:6] = [header[0] + 1, status_sequence, robot_status_time,
                      robot_status_time + self._wire.command_lifetime_periods * self._period, float(status),
                      t + offset]
        counts["sent"] += 1
        state.get_mutable_vector(self._rates).SetFromVector(rates)
        state.get_mutable_vector(self._positions).SetFromVector(positions)
        state.get_mutable_vector(self._acceleration).SetFromVector(acceleration)
        state.get_mutable_vector(self._header).SetFromVector(header)
        state.get_mutable_vector(self._counts).SetFromVector([counts[name] for name in SENDER_COUNTS])

    def _applied_rates(self, context) -> np.ndarray:
        """The rates the robot runs at: the last command sent, or, where a status measured after
        the robot took that command in says its driver did not apply it (holding or braking),
        the driver's own."""
        status_time, _, _, driver_state, offset = self._inputs["stamp"].Eval(context)
        sent_at = context.get_discrete_state(self._header).GetAtIndex(5) - offset  # on the planner's clock
        if driver_state != APPLYING and status_time > sent_at:
            return self._inputs["applied_velocity"].Eval(context)
        return context.get_discrete_state(self._rates).get_value()

    def _calc_applied(self, context, output: BasicVector):
        output.SetFromVector(self._applied_rates(context))

    def _calc_message(self, context, output):
        header = context.get_discrete_state(self._header).get_value()
        message = robot_command()
        message.utime = to_utime(header[5])
        message.sequence = int(header[0])
        message.status_sequence = int(header[1])
        message.status_utime = to_utime(header[2]) if np.isfinite(header[2]) else 0
        message.valid_until = to_utime(header[3]) if np.isfinite(header[3]) else 0
        message.num_joints = len(self._names)
        message.joint_name = list(self._names)
        message.velocity = list(context.get_discrete_state(self._rates).get_value())
        message.position = list(context.get_discrete_state(self._positions).get_value())
        message.acceleration = list(context.get_discrete_state(self._acceleration).get_value())
        message.controller_status = int(header[4])
        output.set_value(message)
