"""The ROS-free core of the TIAGo bridge: twists, trajectories, statuses and the watchdog."""

import dataclasses
import importlib.util
import itertools
import math
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from stc_drake.errors import ModelWarning
from stc_drake.geometry.differential_drive import DifferentialDriveGeometry
from stc_drake.hardware.messages import (
    APPLYING,
    BRAKING,
    HOLDING,
    command_problem,
    robot_command,
    robot_status,
    status_problem,
    to_utime,
)
from stc_drake.hardware.tiago_bridge import (
    ZERO_TWIST,
    BaseOdometry,
    BridgeSettings,
    CommandWatchdog,
    JointReadings,
    arm_trajectory,
    controller_trajectory,
    status_from_ros,
    torso_trajectory,
    twist_from_command,
    yaw_from_quaternion,
)

RADIUS, SEPARATION, PERIOD = 0.0985, 0.4044, 0.02  # m, m, s: TIAGo's wheels, the planner's period
WHEELS = ["wheel_left_joint", "wheel_right_joint"]
ARM = [f"arm_{i}_joint" for i in range(1, 8)]
JOINTS = [*WHEELS, "torso_lift_joint", *ARM]
SETTINGS = BridgeSettings(joint_names=JOINTS, arm_controller_joints=ARM, torso_controller_joints=["torso_lift_joint"],
                          wheel_radius=RADIUS, wheel_separation=SEPARATION, period=PERIOD)
START = 1_000_000_000  # µs, the bridge's clock
FOREVER = START + 3_600_000_000  # µs: a valid_until that does not end a test


SEQUENCE = itertools.count(1)  # every test command numbered after the last


def command(velocity=None, position=None, names=JOINTS, valid_until=FOREVER):
    message = robot_command()
    message.sequence = next(SEQUENCE)
    message.num_joints, message.joint_name = len(names), list(names)
    message.velocity = list(np.zeros(len(names)) if velocity is None else velocity)
    message.position = list(np.zeros(len(names)) if position is None else position)
    message.acceleration = [0.0] * len(names)
    message.valid_until = valid_until
    return message


def wheel_command(left, right):
    return command(velocity=[left, right] + [0.0] * len(ARM + ["torso_lift_joint"]))


def test_a_straight_drive_moves_at_r_omega_without_turning():
    twist = twist_from_command(wheel_command(3.0, 3.0), SETTINGS)
    assert twist.forward_speed == pytest.approx(RADIUS * 3.0)
    assert twist.yaw_rate == pytest.approx(0.0, abs=1e-15)


def test_a_spin_on_the_spot_turns_at_2_r_omega_over_the_separation():
    twist = twist_from_command(wheel_command(-2.0, 2.0), SETTINGS)
    assert twist.forward_speed == pytest.approx(0.0, abs=1e-15)
    assert twist.yaw_rate == pytest.approx(2.0 * RADIUS * 2.0 / SEPARATION)


def test_the_twist_is_the_planners_axle_speed_and_yaw_rate():
    geometry = DifferentialDriveGeometry(wheel_radius=RADIUS, half_track=SEPARATION / 2, axle_offset=0.0)
    for left, right in ((1.0, 4.0), (-3.0, 0.5), (2.5, -7.0)):
        assert tuple(twist_from_command(wheel_command(left, right), SETTINGS)) == pytest.approx(
            geometry.axle_speed_and_yaw_rate([left, right]))


def test_the_twist_of_a_malformed_command_is_refused():
    with pytest.raises(ValueError, match="9 joints"):
        twist_from_command(command(names=JOINTS[:-1]), SETTINGS)


def planned_values(offset):
    return [offset + 0.1 * i for i in range(len(JOINTS))]


def test_the_first_point_is_the_commands_and_the_second_one_period_further_at_its_rates():
    velocity, position = planned_values(-0.4), planned_values(1.0)
    arm = arm_trajectory(command(velocity, position), SETTINGS)
    assert arm.joint_names == tuple(ARM)
    first, second = arm.points
    arm_indices = range(3, 10)
    assert first.seconds == pytest.approx(PERIOD) and second.seconds == pytest.approx(2 * PERIOD)
    assert first.positions == pytest.approx([position[i] for i in arm_indices])
    assert first.velocities == pytest.approx([velocity[i] for i in arm_indices])
    assert second.positions == pytest.approx([position[i] + PERIOD * velocity[i] for i in arm_indices])
    assert second.velocities == first.velocities


def test_the_torso_gets_its_own_joint_and_one_point_ahead_gives_one_point():
    velocity, position = planned_values(0.05), planned_values(0.3)
    one_ahead = dataclasses.replace(SETTINGS, points_ahead=1)
    torso = torso_trajectory(command(velocity, position), one_ahead)
    assert torso.joint_names == ("torso_lift_joint",)
    (point,) = torso.points
    assert point.seconds == pytest.approx(PERIOD)
    assert point.positions == pytest.approx([position[2]]) and point.velocities == pytest.approx([velocity[2]])


def test_a_controller_in_another_order_gets_its_joints_by_name():
    position = planned_values(0.0)
    trajectory = controller_trajectory(command(position=position), ["arm_3_joint", "arm_1_joint"], SETTINGS)
    assert trajectory.points[0].positions == pytest.approx([position[JOINTS.index("arm_3_joint")],
                                                            position[JOINTS.index("arm_1_joint")]])


def test_a_trajectory_of_a_command_with_a_nan_is_refused():
    with pytest.raises(ValueError, match="non-finite value in position"):
        arm_trajectory(command(position=[math.nan] * len(JOINTS)), SETTINGS)


def shuffled_joint_state(efforts=True):
    """The planned joints in another order among two others; joint i has position i, rate 10 i, effort 100 i."""
    names = ["head_1_joint", *reversed(JOINTS), "gripper_joint"]
    values = [JOINTS.index(name) if name in JOINTS else -1.0 for name in names]
    return JointReadings(names, values, [10.0 * v for v in values], [100.0 * v for v in values] if efforts else [])


STILL = BaseOdometry(0.0, 0.0, 0.0, 0.0, 0.0)
BRAKED = {"applied_velocity": [0.0] * 10, "driver_state": BRAKING}  # what a status before any command carries


def test_a_shuffled_joint_state_gives_the_status_in_the_planners_order():
    status = status_from_ros(shuffled_joint_state(), STILL, JOINTS, utime=START, sequence=7, **BRAKED)
    assert status.joint_name == JOINTS and status.num_joints == 10
    assert status.position == pytest.approx(range(10))
    assert status.velocity == pytest.approx([10.0 * i for i in range(10)])
    assert status.effort == pytest.approx([100.0 * i for i in range(10)])
    assert (status.utime, status.sequence) == (START, 7)
    assert status.trunk_tilt == [0.0] * 4


def test_no_efforts_give_zero_efforts_and_a_tilt_is_carried():
    tilt = [0.01, -0.02, 0.3, -0.4]
    status = status_from_ros(shuffled_joint_state(efforts=False), STILL, JOINTS, START, 1, trunk_tilt=tilt,
                             **BRAKED)
    assert status.effort == [0.0] * 10 and status.trunk_tilt == tilt


def test_a_planned_joint_missing_from_the_joint_state_is_named():
    names, positions, velocities, efforts = shuffled_joint_state()
    index = names.index("arm_4_joint")
    short = JointReadings(names[:index] + names[index + 1:], positions[:index] + positions[index + 1:],
                          velocities[:index] + velocities[index + 1:], efforts[:index] + efforts[index + 1:])
    with pytest.raises(ValueError, match="arm_4_joint"):
        status_from_ros(short, STILL, JOINTS, START, 1, **BRAKED)


def test_a_joint_state_with_a_nan_gives_no_status():
    names, positions, velocities, _ = shuffled_joint_state()
    with pytest.raises(ValueError, match="non-finite value in effort"):
        status_from_ros(JointReadings(names, positions, velocities, [math.nan] * len(names)), STILL, JOINTS, START, 1,
                        **BRAKED)


def test_the_yaw_of_a_quaternion_of_30_degrees_is_30_degrees():
    half = math.radians(30.0) / 2
    assert yaw_from_quaternion(0.0, 0.0, math.sin(half), math.cos(half)) == pytest.approx(math.radians(30.0))


def test_the_yaw_of_a_tilted_unnormalised_quaternion_is_its_heading():
    quaternion = RotationMatrix(RollPitchYaw(0.2, -0.1, 2.5)).ToQuaternion()
    w, x, y, z = 3.0 * quaternion.wxyz()
    assert yaw_from_quaternion(x, y, z, w) == pytest.approx(2.5)
    with pytest.raises(ValueError, match="not an orientation"):
        yaw_from_quaternion(0.0, 0.0, 0.0, 0.0)


def test_a_base_heading_90_degrees_moving_forward_moves_along_world_y():
    odometry = BaseOdometry(1.0, 2.0, math.pi / 2, 0.4, -0.3)
    status = status_from_ros(shuffled_joint_state(), odometry, JOINTS, START, 1, **BRAKED)
    assert status.base_pose == pytest.approx([1.0, 2.0, math.pi / 2])
    assert status.base_twist == pytest.approx([0.0, 0.4, -0.3], abs=1e-15)


def status_of(watchdog, utime):
    """The status a bridge with `watchdog` sends at `utime`, through the wire's encoding."""
    applied = watchdog.applied_at(utime)
    status = status_from_ros(shuffled_joint_state(), STILL, JOINTS, utime, 1, applied_velocity=applied.velocity,
                             driver_state=applied.driver_state)
    return decoded(status.encode())


def decoded(data):
    """The robot_status of the wire's bytes, its applied rates as a list (LCM decodes tuples)."""
    status = robot_status.decode(data)
    status.applied_velocity = list(status.applied_velocity)
    return status


def test_the_driver_states_are_the_wires_numbers():
    assert (APPLYING, HOLDING, BRAKING) == (0, 1, 2)


def test_a_status_before_any_command_reports_zero_rates_and_braking():
    status = status_of(CommandWatchdog(SETTINGS), START)
    assert status.applied_velocity == [0.0] * 10 and status.driver_state == 2


def test_a_status_while_the_command_is_fresh_reports_its_rates_and_applying():
    watchdog = CommandWatchdog(SETTINGS)
    rates = [-0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5]  # planned_values(-0.4), written out
    assert watchdog.accept(command(velocity=planned_values(-0.4), position=planned_values(1.0)), START) is None
    for seconds in (0.0, 0.1, 0.2499):
        status = status_of(watchdog, START + to_utime(seconds))
        assert status.applied_velocity == pytest.approx(rates, abs=1e-12) and status.driver_state == 0
        # The applied rates are the command's, not the measured ones (10 i) nor the positions.
        assert status.velocity == pytest.approx([10.0 * i for i in range(10)])


def test_a_status_a_quarter_second_after_the_last_command_reports_zeros_and_braking():
    watchdog = CommandWatchdog(SETTINGS)
    watchdog.accept(wheel_command(2.0, 2.5), START)
    assert status_of(watchdog, START + to_utime(0.2499)).applied_velocity == [2.0, 2.5] + [0.0] * 8
    late = status_of(watchdog, START + to_utime(0.2501))
    assert late.applied_velocity == [0.0] * 10 and late.driver_state == 2


def test_a_status_after_valid_until_reports_zeros_and_braking():
    valid_until = START + to_utime(0.05)
    watchdog = CommandWatchdog(SETTINGS)
    watchdog.accept(command(velocity=[1.0, 1.5, 0.25] + [-0.5] * 7, valid_until=valid_until), START)
    last = status_of(watchdog, valid_until)
    assert last.applied_velocity == [1.0, 1.5, 0.25] + [-0.5] * 7 and last.driver_state == 0
    after = status_of(watchdog, valid_until + 1)
    assert after.applied_velocity == [0.0] * 10 and after.driver_state == 2


def test_a_new_command_after_a_stop_is_applied_again_and_a_refused_one_stops_the_base():
    watchdog = CommandWatchdog(SETTINGS)
    watchdog.accept(wheel_command(1.0, 1.0), START)
    assert watchdog.applied_at(START + to_utime(0.3)).driver_state == BRAKING
    watchdog.accept(wheel_command(-1.0, 3.0), START + to_utime(0.3))
    assert tuple(watchdog.applied_at(START + to_utime(0.305))) == ((-1.0, 3.0) + (0.0,) * 8, 0)
    watchdog.accept(command(velocity=[math.nan] + [0.0] * 9), START + to_utime(0.31))
    assert tuple(watchdog.applied_at(START + to_utime(0.32))) == ((0.0,) * 10, BRAKING)
    assert watchdog.twist_at(START + to_utime(0.32)) == ZERO_TWIST


def test_asking_for_the_applied_rates_counts_no_ticks():
    watchdog = CommandWatchdog(SETTINGS)
    watchdog.applied_at(START)
    assert (watchdog.ticks, watchdog.stale_ticks) == (0, 0)


@pytest.mark.parametrize("rates", [[0.0] * 9, [0.0] * 11, [], 0.0, [[0.0] * 10]],
                         ids=["9", "11", "none", "a number", "nested"])
def test_applied_rates_not_one_per_joint_are_named(rates):
    with pytest.raises(ValueError, match="^applied_velocity"):
        status_from_ros(shuffled_joint_state(), STILL, JOINTS, START, 1, applied_velocity=rates,
                        driver_state=APPLYING)


@pytest.mark.parametrize("state", [3, -1, True, None])
def test_a_driver_state_not_of_the_three_is_named(state):
    with pytest.raises(ValueError, match="^driver_state"):
        status_from_ros(shuffled_joint_state(), STILL, JOINTS, START, 1, applied_velocity=[0.0] * 10,
                        driver_state=state)


def test_a_nan_in_the_applied_rates_gives_no_status():
    with pytest.raises(ValueError, match=r"^applied_velocity must be finite .*got nan at entry 0"):
        status_from_ros(shuffled_joint_state(), STILL, JOINTS, START, 1, applied_velocity=[math.nan] * 10,
                        driver_state=APPLYING)


@pytest.mark.parametrize("state", [APPLYING, HOLDING, BRAKING])
def test_the_statuses_of_the_bridge_are_well_formed(state):
    status = status_from_ros(shuffled_joint_state(), BaseOdometry(1.0, -2.0, 0.5, 0.3, 0.1), JOINTS, START, 3,
                             applied_velocity=planned_values(0.2), driver_state=state)
    assert status_problem(status, JOINTS) is None
    assert status.driver_state == state and status_problem(robot_status.decode(status.encode()), JOINTS) is None


def test_the_watchdog_gives_zero_before_any_command_and_counts_it_stale():
    watchdog = CommandWatchdog(SETTINGS)
    assert watchdog.twist_at(START) == ZERO_TWIST
    assert (watchdog.ticks, watchdog.stale_ticks, watchdog.accepted) == (1, 1, 0)


def test_the_watchdog_zeroes_the_twist_a_quarter_second_after_the_last_command():
    watchdog = CommandWatchdog(SETTINGS)
    assert watchdog.accept(wheel_command(2.0, 2.0), START) is None
    assert watchdog.twist_at(START + to_utime(0.2499)).forward_speed == pytest.approx(RADIUS * 2.0)
    assert watchdog.twist_at(START + to_utime(0.2501)) == ZERO_TWIST
    assert (watchdog.accepted, watchdog.ticks, watchdog.stale_ticks) == (1, 2, 1)


def test_the_watchdog_zeroes_the_twist_after_valid_until():
    valid_until = START + to_utime(0.05)
    moving = command(velocity=[1.0, 1.5] + [0.0] * 8, valid_until=valid_until)
    watchdog = CommandWatchdog(SETTINGS)
    watchdog.accept(moving, START)
    assert watchdog.twist_at(valid_until) != ZERO_TWIST
    assert watchdog.twist_at(valid_until + 1) == ZERO_TWIST


@pytest.mark.parametrize("malformed, problem", [
    (command(names=JOINTS[:-1]), "9 joints"),
    (command(names=[*JOINTS[:-1], "arm_8_joint"]), "unknown joints"),
    (command(velocity=[math.nan] + [0.0] * 9), "non-finite value in velocity"),
], ids=["joint count", "unknown name", "nan"])
def test_the_watchdog_refuses_a_malformed_command_and_stops_the_base(malformed, problem):
    """As the planner's robot-side guard brakes on a bad command, the base gets a zero twist."""
    watchdog = CommandWatchdog(SETTINGS)
    watchdog.accept(wheel_command(-1.0, 1.0), START)
    assert watchdog.twist_at(START) != ZERO_TWIST
    assert problem in watchdog.accept(malformed, START + to_utime(0.1))
    assert (watchdog.accepted, watchdog.refused) == (1, 1) and problem in watchdog.last_problem
    assert watchdog.twist_at(START + to_utime(0.1)) == ZERO_TWIST
    assert watchdog.applied_at(START + to_utime(0.1)).driver_state == BRAKING


def test_the_watchdog_refuses_a_command_stale_on_arrival_or_out_of_order_and_ignores_a_repeat():
    watchdog = CommandWatchdog(SETTINGS)
    late = command(velocity=[1.0, 1.0] + [0.0] * 8, valid_until=START - 1)
    assert "past its valid_until" in watchdog.accept(late, START)
    older, newer = wheel_command(1.0, 1.0), wheel_command(2.0, 2.0)  # numbered in this order
    assert watchdog.accept(older, START) is None and watchdog.accept(newer, START) is None
    assert "out of sequence" in watchdog.accept(older, START)  # a lower number, answering no later a status
    assert watchdog.accept(newer, START) is None and (watchdog.accepted, watchdog.refused) == (2, 2)
    assert watchdog.twist_at(START).forward_speed == pytest.approx(RADIUS * 2.0)


def test_the_test_commands_are_malformed_only_where_meant():
    assert command_problem(command(), JOINTS) is None and command_problem(wheel_command(1.0, 2.0), JOINTS) is None


@pytest.mark.parametrize("change, field", [
    ({"arm_controller_joints": [*ARM, "gripper_joint"]}, "arm_controller_joints"),
    ({"torso_controller_joints": ["wheel_left_joint"]}, "torso_controller_joints"),
    ({"torso_controller_joints": ["torso_lift_joint", "arm_1_joint"]}, "torso_controller_joints"),
    ({"torso_controller_joints": []}, "joint_names"),
    ({"joint_names": [*JOINTS, "arm_1_joint"]}, "joint_names"),
    ({"joint_names": "wheel_left_joint"}, "joint_names"),
    ({"wheel_radius": 0.0}, "wheel_radius"),
    ({"wheel_separation": -0.4}, "wheel_separation"),
    ({"period": math.nan}, "period"),
    ({"watchdog_timeout": 0.01}, "watchdog_timeout"),
    ({"points_ahead": 3}, "points_ahead"),
    ({"points_ahead": 0}, "points_ahead"),
])
def test_a_wrong_setting_is_named(change, field):
    with pytest.raises(ValueError, match=f"^{field}"):
        dataclasses.replace(SETTINGS, **change)


def test_the_settings_keep_their_defaults_and_joints_as_tuples():
    assert SETTINGS.watchdog_timeout == 0.25 and SETTINGS.points_ahead == 2
    assert SETTINGS.joint_names == tuple(JOINTS) and SETTINGS.wheel_joints == tuple(WHEELS)


def load_node():
    path = Path(__file__).resolve().parents[2] / "examples" / "ros2_bridge.py"
    spec = importlib.util.spec_from_file_location("ros2_bridge", path)
    node = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(node)
    return node


class FakeNode:
    """What TiagoBridge.publish_status asks of an rclpy node: its clock (ns) and a logger."""

    def __init__(self, utime):
        self.nanoseconds = 1000 * utime
        self.warnings = []

    def get_clock(self):
        return SimpleNamespace(now=lambda: SimpleNamespace(nanoseconds=self.nanoseconds))

    def get_logger(self):
        return SimpleNamespace(warning=lambda text, **_: self.warnings.append(text))


def ros_messages():
    """A sensor_msgs/JointState and a nav_msgs/Odometry as the node reads them."""
    names, positions, velocities, efforts = shuffled_joint_state()
    joint_state = SimpleNamespace(name=names, position=positions, velocity=velocities, effort=efforts)
    pose = SimpleNamespace(position=SimpleNamespace(x=0.5, y=0.25), orientation=SimpleNamespace(x=0.0, y=0.0, z=0.0,
                                                                                               w=1.0))
    twist = SimpleNamespace(linear=SimpleNamespace(x=0.0), angular=SimpleNamespace(z=0.0))
    return joint_state, SimpleNamespace(pose=SimpleNamespace(pose=pose), twist=SimpleNamespace(twist=twist))


def test_the_node_sends_the_watchdogs_applied_rates_and_driver_state():
    node = load_node()
    bridge = node.TiagoBridge.__new__(node.TiagoBridge)  # without rclpy: only what publish_status uses
    sent = []
    bridge.node, bridge.settings, bridge.sequence = FakeNode(START), SETTINGS, 0
    bridge.lcm = SimpleNamespace(publish=lambda channel, data: sent.append((channel, decoded(data))))
    bridge.watchdog, bridge.status_channel = CommandWatchdog(SETTINGS), "STC_STATUS"
    bridge.joint_state, bridge.odometry = ros_messages()
    bridge.publish_status()
    bridge.watchdog.accept(wheel_command(1.5, -0.5), START)
    bridge.node.nanoseconds = 1000 * (START + to_utime(0.1))
    bridge.publish_status()
    bridge.node.nanoseconds = 1000 * (START + to_utime(0.3))
    bridge.publish_status()
    assert bridge.node.warnings == [] and [status.sequence for _, status in sent] == [1, 2, 3]
    assert [status.driver_state for _, status in sent] == [2, 0, 2]
    assert [status.applied_velocity for _, status in sent] == [[0.0] * 10, [1.5, -0.5] + [0.0] * 8, [0.0] * 10]
    assert sent[1][1].utime == START + 100_000 and list(sent[1][1].base_pose) == [0.5, 0.25, 0.0]


@pytest.mark.slow  # reads TIAGo's model
def test_the_node_loads_without_rclpy_and_takes_its_settings_from_the_tiago_scenario():
    node = load_node()
    assert "rclpy" not in sys.modules
    with pytest.warns(ModelWarning):
        settings = node.bridge_settings(node.parse_arguments(["tiago_reach"]))
    assert settings.joint_names == tuple(JOINTS)
    assert settings.torso_controller_joints == ("torso_lift_joint",) and settings.arm_controller_joints == tuple(ARM)
    assert settings.wheel_radius == pytest.approx(RADIUS) and settings.wheel_separation == pytest.approx(SEPARATION)
    assert settings.period == pytest.approx(PERIOD) and settings.watchdog_timeout == 0.25
