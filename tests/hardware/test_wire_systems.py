"""The wire's systems one at a time: the robot's CommandGuard, the planner's StatusReader and
CommandSender, each in a Simulator of its own with its message input fixed by hand."""

import ast
import math
import warnings

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from stc_drake.config.loading import load_scenario
from stc_drake.config.wire import OutageConfig, WireConfig, WireFaultsConfig
from stc_drake.errors import WireWarning
from stc_drake.hardware import messages
from stc_drake.hardware.messages import APPLYING, BRAKING, HOLDING, robot_command, robot_status, to_utime
from stc_drake.hardware.planner_side import CommandSender, StatusReader
from stc_drake.hardware.rates import acceleration_reach
from stc_drake.hardware.robot_side import CommandGuard, StatusSender, planned_joint_names
from stc_drake.planning.decision import ControllerStatus
from stc_drake.simulation.resolve import resolve

PERIOD = 0.02  # s
STEP = 0.001  # s, the plant's
TAKE = 0.75 * STEP  # the guard's offset into each period


@pytest.fixture(scope="module")
def robot():
    return resolve(load_scenario("paper_sim2")).robot


def command(robot, sequence, status_time, velocity, acceleration=None, lifetime=2 * PERIOD, **changes):
    """A well-formed command answering the status of `status_time` (s)."""
    message = robot_command()
    message.utime, message.sequence, message.status_sequence = to_utime(status_time), sequence, sequence
    message.status_utime, message.valid_until = to_utime(status_time), to_utime(status_time + lifetime)
    names = planned_joint_names(robot)
    message.num_joints, message.joint_name = len(names), list(names)
    message.velocity = list(velocity)
    message.position = [0.0] * len(names)
    message.acceleration = list(np.zeros(len(names)) if acceleration is None else acceleration)
    message.controller_status = 0
    for name, value in changes.items():
        setattr(message, name, value)
    return message


def status(robot, sequence, time, q=None, velocity=None, applied=None, driver_state=APPLYING, **changes):
    """A well-formed status of the state at `time` (s)."""
    names = planned_joint_names(robot)
    nv = len(names)
    q = np.zeros(robot.configuration_size) if q is None else np.asarray(q, dtype=float)
    message = robot_status()
    message.utime, message.sequence = to_utime(time), sequence
    message.num_joints, message.joint_name = nv, list(names)
    message.position = [0.0, 0.0, *q[3:]]
    message.velocity = list(np.zeros(nv) if velocity is None else velocity)
    message.effort = [0.0] * nv
    message.applied_velocity = list(np.zeros(nv) if applied is None else applied)
    message.driver_state = driver_state
    message.base_pose, message.base_twist = list(q[:3]), [0.0, 0.0, 0.0]
    message.trunk_tilt = [0.0] * 4
    for name, value in changes.items():
        setattr(message, name, value)
    return message


class GuardRig:
    """A CommandGuard in a Simulator: `send` puts a message on its input, `period` runs to the
    next period's take-in."""

    def __init__(self, robot, faults=WireFaultsConfig()):
        self.guard = CommandGuard(robot, PERIOD, TAKE, faults)
        self.simulator = Simulator(self.guard)
        self.context = self.simulator.get_mutable_context()
        self.k = -1
        self.send(robot_command())

    def send(self, message):
        self.guard.get_command_message_input_port().FixValue(self.context, AbstractValue.Make(message))

    def period(self):
        self.k += 1
        self.simulator.AdvanceTo(self.k * PERIOD + TAKE + 1e-6)
        return (self.guard.get_velocity_command_output_port().Eval(self.context).copy(),
                self.guard.get_acceleration_output_port().Eval(self.context).copy(),
                int(self.guard.GetOutputPort("driver_state").Eval(self.context)[0]))

    def counts(self):
        return self.guard.counts(self.context)


def test_the_guard_applies_a_fresh_command_exactly_and_holds_it_one_period(robot):
    rig = GuardRig(robot)
    v, a = np.array([0.1, -0.1, 0.02, 0.0, -0.03]), np.array([5.0, -5.0, 1.0, 0.0, -1.5])
    rig.send(command(robot, 1, 0.0, v, a))
    rates, acceleration, state = rig.period()
    np.testing.assert_array_equal(rates, v)
    np.testing.assert_array_equal(acceleration, a)
    assert state == APPLYING
    rates, acceleration, state = rig.period()  # no new command; the last one is 1.75 periods old
    np.testing.assert_array_equal(rates, v)
    np.testing.assert_array_equal(acceleration, np.zeros(5))
    assert state == HOLDING
    assert rig.counts()["applied"] == 1 and rig.counts()["held"] == 1


def test_an_expired_command_is_braked_to_rest_at_the_acceleration_limits(robot):
    """Built up to 2.7 a_max Δt over three commands, then none: the last is held a period, and
    once the status it answers is more than two periods old the rates fall by a_max Δt a period
    to 0, at the limits' acceleration."""
    rig = GuardRig(robot)
    reach = acceleration_reach(robot) * PERIOD
    direction = np.array([1.0, -1.0, 1.0, -0.5, 0.0])
    for k in range(3):
        rig.send(command(robot, k + 1, k * PERIOD, 0.9 * (k + 1) * reach * direction, lifetime=10.0))
        rig.period()
    expected = 2.7 * reach * direction
    rates, _, state = rig.period()
    np.testing.assert_array_equal(rates, expected)
    assert state == HOLDING
    for _ in range(3):
        rates, acceleration, state = rig.period()
        braked = np.sign(expected) * np.maximum(np.abs(expected) - reach, 0.0)
        np.testing.assert_allclose(rates, braked, rtol=0, atol=1e-12)
        np.testing.assert_allclose(acceleration, (braked - expected) / PERIOD, rtol=0, atol=1e-9)
        assert state == BRAKING
        expected = braked
    np.testing.assert_array_equal(rates, np.zeros(5))
    assert rig.counts()["applied"] == 3 and rig.counts()["braked"] == 3


def test_a_command_past_its_valid_until_is_not_applied(robot):
    rig = GuardRig(robot)
    rig.send(command(robot, 1, 0.0, np.full(5, 0.01), lifetime=0.5 * TAKE))
    rates, _, state = rig.period()
    np.testing.assert_array_equal(rates, np.zeros(5))
    assert state == BRAKING and rig.counts()["expired"] == 1 and rig.counts()["applied"] == 0


@pytest.mark.parametrize("fault", ["count", "unknown", "order", "nan_velocity", "inf_position", "nan_acceleration",
                                   "short_velocity", "undecodable"])
def test_a_malformed_command_is_refused_counted_and_nothing_of_it_applied(robot, fault):
    rig = GuardRig(robot)
    v = np.array([0.1, 0.1, 0.0, 0.0, 0.0])  # within a period's reach from rest, 0.12 rad/s
    rig.send(command(robot, 1, 0.0, v))
    rig.period()
    names = planned_joint_names(robot)
    bad = {"count": dict(num_joints=4, joint_name=names[:4]),
           "unknown": dict(joint_name=names[:4] + ["elbow"]),
           "order": dict(joint_name=[names[1], names[0], *names[2:]]),
           "nan_velocity": dict(velocity=[0.2, math.nan, 0.0, 0.0, 0.0]),
           "inf_position": dict(position=[0.0, 0.0, math.inf, 0.0, 0.0]),
           "nan_acceleration": dict(acceleration=[math.nan] * 5),
           "short_velocity": dict(velocity=[0.2, 0.2]),
           "undecodable": dict(num_joints=-1)}[fault]  # what the serializer makes of bytes it cannot read
    malformed = command(robot, 2, PERIOD, [0.2] * 5)
    for name, value in bad.items():
        setattr(malformed, name, value)
    rig.send(malformed)
    with pytest.warns(WireWarning, match="refused command 2"):
        rates, acceleration, state = rig.period()
    # Nothing of the bad command (0.2 rad/s): the brake, from the last good one's 0.1 rad/s.
    braked = np.maximum(v - acceleration_reach(robot) * PERIOD, 0.0)
    np.testing.assert_allclose(rates, braked, rtol=0, atol=1e-12)
    np.testing.assert_allclose(acceleration, (braked - v) / PERIOD, rtol=0, atol=1e-9)
    assert state == BRAKING and rig.counts()["refused"] == 1 and rig.counts()["applied"] == 1
    rig.send(command(robot, 3, 2 * PERIOD, braked))  # a good one again: applied
    assert rig.period()[2] == APPLYING


def test_commands_in_the_outage_are_lost_and_the_latency_delays_each_by_its_periods(robot):
    lost = GuardRig(robot, WireFaultsConfig(drop_commands=OutageConfig(time=0.0, duration=PERIOD)))
    lost.send(command(robot, 1, 0.0, np.full(5, 0.01)))
    assert np.all(lost.period()[0] == 0.0) and lost.counts()["lost"] == 1
    late = GuardRig(robot, WireFaultsConfig(command_latency_periods=1))
    v = np.full(5, 0.01)
    late.send(command(robot, 1, 0.0, v, lifetime=10.0))
    assert np.all(late.period()[0] == 0.0)  # on the wire for a period
    rates, _, state = late.period()  # now 1.75 periods after its status: applied
    np.testing.assert_array_equal(rates, v)
    assert state == APPLYING


def test_a_command_out_of_reach_is_approached_at_the_limits_and_counted(robot):
    rig = GuardRig(robot)
    target = np.array([1.0, 1.0, 0.0, 0.0, 0.0])
    rig.send(command(robot, 1, 0.0, target))
    rates, acceleration, _ = rig.period()
    np.testing.assert_allclose(rates, acceleration_reach(robot) * PERIOD * np.array([1, 1, 0, 0, 0]), atol=1e-12)
    assert rig.counts()["ramped"] == 1


class ReaderRig:
    """A StatusReader in a Simulator, started on the status at t = 0."""

    def __init__(self, robot, first, wire=WireConfig(), faults=WireFaultsConfig()):
        self.reader = StatusReader(robot, PERIOD, PERIOD - 0.25 * STEP, wire, faults)
        self.context = self.reader.CreateDefaultContext()
        self.send(first)
        self.simulator = Simulator(self.reader, self.context)
        self.simulator.Initialize()
        self.k = 0

    def send(self, message):
        self.reader.get_status_message_input_port().FixValue(self.context, AbstractValue.Make(message))

    def period(self):
        self.k += 1
        self.simulator.AdvanceTo(self.k * PERIOD)
        return {name: self.reader.GetOutputPort(name).Eval(self.context).copy()
                for name in ("configuration", "velocity", "stamp", "applied_velocity")}

    def counts(self):
        return self.reader.counts(self.context)


def test_the_reader_decodes_a_status_into_the_planners_configuration_and_velocity(robot):
    q = np.array([0.3, -0.2, 0.1, 1.0, -0.5, -1.7])
    v = np.array([1.0, 2.0, 0.1, 0.2, 0.3])
    rig = ReaderRig(robot, status(robot, 1, 0.0, q=q))
    rig.send(status(robot, 2, PERIOD, q=q, velocity=v))
    out = rig.period()
    np.testing.assert_array_equal(out["configuration"], q)
    np.testing.assert_array_equal(out["velocity"], v)
    assert tuple(out["stamp"][:3]) == (PERIOD, 2.0, 0.0)
    assert rig.counts() == {"received": 2, "refused": 0, "lost": 0, "out_of_sequence": 0, "missed": 0, "jumps": 0}


@pytest.mark.parametrize("bad", [dict(num_joints=4), dict(joint_name=["a", "b", "c", "d", "e"]),
                                 dict(velocity=[0.0, math.nan, 0.0, 0.0, 0.0]), dict(base_pose=[0.0, math.inf, 0.0]),
                                 dict(driver_state=7), dict(applied_velocity=[0.0] * 3),
                                 dict(num_joints=-1)])
def test_a_malformed_status_is_refused_and_the_last_one_kept(robot, bad):
    q = np.array([0.3, -0.2, 0.1, 1.0, -0.5, -1.7])
    rig = ReaderRig(robot, status(robot, 1, 0.0, q=q))
    rig.send(status(robot, 2, PERIOD, q=q + 0.01, **bad))
    with pytest.warns(WireWarning, match="refused status 2"):
        out = rig.period()
    np.testing.assert_array_equal(out["configuration"], q)
    assert rig.counts()["refused"] == 1 and rig.counts()["missed"] == 1 and out["stamp"][1] == 1.0


def test_a_status_out_of_sequence_is_flagged_for_the_sender_and_a_missing_one_counted(robot):
    rig = ReaderRig(robot, status(robot, 5, 0.0))
    rig.period()  # status 5 again: none new
    assert rig.counts()["missed"] == 1
    rig.send(status(robot, 3, 0.0))  # a lower number, stamped no later: an old status
    with pytest.warns(WireWarning, match="out of sequence"):
        out = rig.period()
    assert out["stamp"][2] == 1.0 and out["stamp"][1] == 5.0 and rig.counts()["out_of_sequence"] == 1
    rig.send(status(robot, 6, 3 * PERIOD))
    assert rig.period()["stamp"][2] == 0.0
    rig.send(status(robot, 1, 4 * PERIOD))  # a lower number stamped later: a driver started again
    with pytest.warns(WireWarning, match="started again"):
        out = rig.period()
    assert tuple(out["stamp"][:3]) == (4 * PERIOD, 1.0, 0.0) and rig.counts()["out_of_sequence"] == 1


def test_the_planner_reads_the_robots_clock_from_its_first_status(robot):
    """A robot whose clock reads 1000 s at the planner's start: the statuses' times come on the
    planner's clock, and the commands' answer and valid_until go back on the robot's."""
    rig = ReaderRig(robot, status(robot, 1, 1000.0))
    rig.send(status(robot, 2, 1000.0 + PERIOD))
    out = rig.period()
    assert out["stamp"][0] == pytest.approx(PERIOD, abs=1e-9) and out["stamp"][4] == pytest.approx(1000.0)
    sender = SenderRig(robot)
    sender.set(np.zeros(5), np.zeros(5), 0, stamp=(0.0, 1.0, 0.0, APPLYING, 1000.0))
    message = sender.period()
    assert (message.status_utime, message.valid_until) == (to_utime(1000.0), to_utime(1000.0 + 2 * PERIOD))
    assert message.controller_status == ControllerStatus.OK  # a quarter step old, on the planner's clock


def test_lost_and_late_statuses(robot):
    lost = ReaderRig(robot, status(robot, 1, 0.0), faults=WireFaultsConfig(drop_status=OutageConfig(0.0, 1.0)))
    lost.send(status(robot, 2, PERIOD, q=np.full(6, 0.001)))
    assert lost.period()["stamp"][1] == 1.0 and lost.counts()["lost"] == 1
    late = ReaderRig(robot, status(robot, 1, 0.0), faults=WireFaultsConfig(status_latency_periods=1))
    late.send(status(robot, 2, PERIOD))
    assert late.period()["stamp"][1] == 1.0  # on the wire for a period
    late.send(status(robot, 3, 2 * PERIOD))
    assert late.period()["stamp"][1] == 2.0  # status 2, a period late


def test_a_jump_beyond_what_the_applied_rates_allow_is_reported(robot):
    """At 2 rad/s on both wheels (r = 5 cm) the base moves 2 mm in a period: a status 2 mm on is
    none, one 60 mm on (beyond jump_position, 50 mm) is a jump."""
    rates = np.array([2.0, 2.0, 0.0, 0.0, 0.0])
    speed = robot.geometry.wheel_radius * 2.0
    rig = ReaderRig(robot, status(robot, 1, 0.0, applied=rates))
    rig.send(status(robot, 2, PERIOD, q=[speed * PERIOD, 0, 0, 0, 0, 0], applied=rates))
    rig.period()
    assert rig.counts()["jumps"] == 0
    rig.send(status(robot, 3, 2 * PERIOD, q=[2 * speed * PERIOD + 0.06, 0, 0, 0, 0, 0], applied=rates))
    with pytest.warns(WireWarning, match="jumped"):
        rig.period()
    assert rig.counts()["jumps"] == 1


class SenderRig:
    """A CommandSender in a Simulator with the planner's and the reader's ports fixed."""

    def __init__(self, robot, wire=WireConfig()):
        self.nv = robot.reduced_velocity_count
        self.sender = CommandSender(robot, PERIOD, 0.25 * STEP, wire)
        self.context = self.sender.CreateDefaultContext()
        self.set(np.zeros(self.nv), np.zeros(self.nv), 0, stamp=(0.0, 1.0, 0.0, APPLYING, 0.0))
        self.sender.get_input("joint_positions").FixValue(self.context, np.arange(self.nv, dtype=float))
        self.simulator = Simulator(self.sender, self.context)
        self.simulator.Initialize()
        self.k = -1

    def set(self, velocity, acceleration, controller_status, stamp, applied=None):
        for name, value in (("velocity_command", velocity), ("acceleration", acceleration),
                            ("status", [controller_status]), ("stamp", stamp),
                            ("applied_velocity", np.zeros(self.nv) if applied is None else applied)):
            self.sender.get_input(name).FixValue(self.context, np.asarray(value, dtype=float))

    def period(self):
        self.k += 1
        self.simulator.AdvanceTo(self.k * PERIOD + 0.5 * STEP)
        return self.sender.GetOutputPort("command_message").Eval(self.context)


def test_the_sender_passes_a_fresh_command_and_integrates_its_positions(robot):
    rig = SenderRig(robot)
    v, a = np.full(5, 0.02), np.full(5, 1.0)
    rig.set(v, a, ControllerStatus.TASK_RELAXED, stamp=(0.0, 1.0, 0.0, APPLYING, 0.0))
    message = rig.period()
    assert list(message.velocity) == list(v) and list(message.acceleration) == list(a)
    assert message.controller_status == ControllerStatus.TASK_RELAXED and message.sequence == 1
    assert (message.status_sequence, message.status_utime, message.valid_until) == (1, 0, to_utime(2 * PERIOD))
    # From rest to v at constant acceleration: the positions move v Δt / 2.
    np.testing.assert_allclose(message.position, np.arange(5) + 0.5 * v * PERIOD, rtol=0, atol=1e-15)


def test_a_stale_status_gives_a_safe_stop_braking_from_the_last_command(robot):
    """Commands of 0.1 and 0.2 rad/s on the wheels answer the status of t = 0; two periods on,
    that status is over wire.max_status_age_periods old and the sender brakes from 0.2 rad/s
    at a_max Δt = 0.12 rad/s a period instead."""
    rig = SenderRig(robot)
    wheels = np.array([1.0, 1.0, 0.0, 0.0, 0.0])
    for speed in (0.1, 0.2):  # the status of t = 0, a quarter step and a period and a quarter step old
        rig.set(speed * wheels, 0.1 * wheels / PERIOD, 0, stamp=(0.0, 1.0, 0.0, APPLYING, 0.0))
        assert rig.period().controller_status == ControllerStatus.OK
    with pytest.warns(WireWarning, match="stops safely"):
        message = rig.period()  # two periods and a quarter step: over the limit of two
    assert message.controller_status == ControllerStatus.SAFE_STOP
    reach = acceleration_reach(robot)[0] * PERIOD
    np.testing.assert_allclose(message.velocity, (0.2 - reach) * wheels, rtol=0, atol=1e-12)
    np.testing.assert_allclose(message.acceleration, -reach / PERIOD * wheels, rtol=0, atol=1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # one warning for a stretch of stops, not one a period
        np.testing.assert_allclose(rig.period().velocity, np.zeros(5), atol=1e-12)
    rig.set(wheels, wheels, 0, stamp=(5 * PERIOD, 2.0, 1.0, APPLYING, 0.0))  # fresh, but out of sequence
    assert rig.period().controller_status == ControllerStatus.SAFE_STOP
    assert rig.sender.counts(rig.context)["safe_stops"] == 3


def test_the_planner_resumes_from_the_robots_rates_where_its_driver_did_not_apply_the_last_command(robot):
    rig = SenderRig(robot)
    v = np.full(5, 0.02)
    rig.set(v, v / PERIOD, 0, stamp=(0.0, 1.0, 0.0, APPLYING, 0.0))
    rig.period()
    applied = rig.sender.GetOutputPort("applied_command")
    np.testing.assert_array_equal(applied.Eval(rig.context), v)  # the last command sent
    braked = np.full(5, 0.005)
    rig.set(v, v / PERIOD, 0, stamp=(0.0, 1.0, 0.0, BRAKING, 0.0), applied=braked)  # measured before it was sent
    np.testing.assert_array_equal(applied.Eval(rig.context), v)
    rig.set(v, v / PERIOD, 0, stamp=(PERIOD, 2.0, 0.0, BRAKING, 0.0), applied=braked)
    np.testing.assert_array_equal(applied.Eval(rig.context), braked)


def test_messages_round_trip_through_one_memq_bus():
    lcm = DrakeLcm("memq://")
    received = []
    lcm.Subscribe("STATUS", received.append)
    message = robot_status()
    message.utime, message.sequence, message.num_joints, message.joint_name = 20_000, 2, 1, ["j"]
    message.position, message.velocity, message.effort, message.applied_velocity = [1.5], [-0.25], [3.0], [0.1]
    message.base_pose, message.base_twist, message.trunk_tilt = [1.0, 2.0, 3.0], [0.1, 0.2, 0.3], [0.0, 0.1, 0.2, 0.3]
    message.driver_state = messages.BRAKING
    lcm.Publish("STATUS", message.encode())
    lcm.HandleSubscriptions(0)
    decoded = messages.ReadableStatus.decode(received[0])
    assert list(decoded.position) == [1.5] and list(decoded.base_pose) == [1.0, 2.0, 3.0]
    assert list(decoded.applied_velocity) == [0.1] and decoded.driver_state == messages.BRAKING
    assert list(decoded.trunk_tilt) == [0.0, 0.1, 0.2, 0.3] and decoded.utime == 20_000
    assert decoded.joint_name == ("j",)  # a value nothing changes: shared, not copied, as a context is cloned
    assert messages.status_problem(decoded, ["j"]) is None


def test_the_shipped_types_are_what_lcm_gen_makes_of_the_lcm_files(tmp_path):
    generated = messages.generate_python(tmp_path)
    shipped = messages.LCM_DIRECTORY / "stc_lcm"
    names = sorted(path.name for path in generated.glob("*.py"))
    assert names == sorted(path.name for path in shipped.glob("*.py")) == ["__init__.py", "robot_command.py",
                                                                         "robot_status.py"]
    for name in names:
        assert (generated / name).read_text() == (shipped / name).read_text(), f"{name} differs: regenerate it"


def test_the_shipped_types_import_only_the_standard_librarys_io_and_struct():
    for path in (messages.LCM_DIRECTORY / "stc_lcm").glob("robot_*.py"):
        tree = ast.parse(path.read_text())
        imported = {alias.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import)
                    for alias in node.names}
        imported |= {node.module.split(".")[0] for node in ast.walk(tree)
                     if isinstance(node, ast.ImportFrom) and node.module}
        assert imported <= {"io", "struct"}, f"{path.name} imports {imported}"


def sent_status(robot, q, rates, t=0.0):
    """The StatusSender's message of configuration `q` and rates `rates` at time `t`."""
    sender = StatusSender(robot, PERIOD)
    context = sender.CreateDefaultContext()
    context.SetTime(t)
    nv = robot.reduced_velocity_count
    for name, value in (("configuration", q), ("velocity", rates), ("wheel_angles", [0.3, -0.2]),
                        ("joint_torques", np.arange(nv, dtype=float)), ("trunk_tilt", [0.01, 0.02, 0.0, 0.0]),
                        ("applied_velocity", rates), ("driver_state", [APPLYING])):
        sender.get_input(name).FixValue(context, np.asarray(value, dtype=float))
    return sender.get_status_message_output_port().Eval(context)


def test_the_status_carries_the_bases_world_twist_worked_out_by_hand(robot):
    """Heading 30°. Straight at ω on both wheels: the base moves at r ω along its heading, not
    turning. Spinning (−ω, ω): the axle centre stays, the heading turns at r ω / b, and the trunk
    origin, d behind the axle, swings at d θ̇ sideways: (d θ̇ sin θ, −d θ̇ cos θ)."""
    geometry, theta, omega = robot.geometry, math.radians(30.0), 2.0
    r, b, d = geometry.wheel_radius, geometry.half_track, geometry.axle_offset
    q = np.array([0.4, -0.1, theta, 1.0, -0.5, -1.7])
    straight = sent_status(robot, q, [omega, omega, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(straight.base_twist, [r * omega * math.cos(theta), r * omega * math.sin(theta), 0.0],
                               rtol=0, atol=1e-15)
    yaw_rate = r * omega / b
    spin = sent_status(robot, q, [-omega, omega, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(spin.base_twist, [d * yaw_rate * math.sin(theta), -d * yaw_rate * math.cos(theta),
                                                 yaw_rate], rtol=0, atol=1e-15)
    assert list(spin.base_pose) == list(q[:3]) and list(spin.position) == [0.3, -0.2, *q[3:]]
    assert list(spin.effort) == [0.0, 1.0, 2.0, 3.0, 4.0] and spin.sequence == 1 and spin.utime == 0


def test_a_status_sent_half_a_step_before_a_period_is_the_state_of_that_period(robot):
    """Sent at kΔt − h/2 (`WireTiming.status_sent`), it is stamped kΔt and numbered k + 1, at any
    period of whole plant steps, one step among them."""
    for period, step in ((0.02, 0.001), (0.005, 0.001), (0.001, 0.001)):
        sender = StatusSender(robot, period)
        context = sender.CreateDefaultContext()
        nv = robot.reduced_velocity_count
        for name, size in (("configuration", 6), ("velocity", nv), ("wheel_angles", 2), ("joint_torques", nv),
                           ("trunk_tilt", 4), ("applied_velocity", nv), ("driver_state", 1)):
            sender.get_input(name).FixValue(context, np.zeros(size))
        for k in (1, 7, 250):
            context.SetTime(k * period - 0.5 * step)
            message = sender.get_status_message_output_port().Eval(context)
            assert (message.utime, message.sequence) == (to_utime(k * period), k + 1)
