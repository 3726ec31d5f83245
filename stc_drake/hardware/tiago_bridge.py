"""The ROS-free core of a ROS 2 bridge between PAL Robotics' TIAGo and the planner's LCM messages::

        /joint_states, odometry ─▶ status_from_ros ─▶ robot_status ─▶ planner
        planner ─▶ robot_command ─▶ CommandWatchdog ─▶ Twist ─▶ mobile_base_controller
                                 └▶ arm_trajectory, torso_trajectory ─▶ joint_trajectory_controllers

The base's `diff_drive_controller` takes a forward speed v (m/s) and a yaw rate ω (rad/s) in
the base frame; the planner commands wheel rates ω_L, ω_R (rad/s), so v = r(ω_L + ω_R)/2 and
ω = r(ω_R − ω_L)/s with wheel radius r and wheel separation s (m). The arm and the torso take
position-only joint trajectories: the command's positions one control period ahead and, with
two points ahead, those positions integrated at the command's rates for one period more.
The watchdog sends a zero twist once no command has come for longer than its timeout or the
command's `valid_until` (the bridge's clock) has passed. Each status carries what the watchdog
says the joints run at (`CommandWatchdog.applied_at`): the fresh command's rates and APPLYING,
or zeros and BRAKING, so that the planner resumes from rest after a stop.

Plain Python and numpy: `examples/ros2_bridge.py` is the rclpy node that turns this module's
plain data into ROS messages and back.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from stc_drake.geometry.arrays import checked_vector
from stc_drake.geometry.differential_drive import (  # the first planned joints: left, then right
    WHEEL_COUNT,
    DifferentialDriveGeometry,
)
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
from stc_drake.planning.tilt import TILT_SIZE

__all__ = ["BridgeSettings", "BaseTwist", "ZERO_TWIST", "TrajectoryPoint", "ControllerTrajectory", "JointReadings",
           "BaseOdometry", "AppliedRates", "twist_from_command", "controller_trajectory", "arm_trajectory",
           "torso_trajectory", "yaw_from_quaternion", "world_base_twist", "status_from_ros", "CommandWatchdog",
           "TIAGO_COMMAND_TIMEOUT"]

TIAGO_COMMAND_TIMEOUT = 0.25  # s, mobile_base_controller's cmd_vel_timeout


@dataclass(frozen=True)
class BridgeSettings:
    """What the bridge needs to know of the robot and the planner.

    Attributes:
        joint_names: The planned joints in the planner's order: the wheels (left, right), then
            the arm's joints (the torso lift among them).
        arm_controller_joints: The joints of the arm's joint_trajectory_controller, in its order.
        torso_controller_joints: The joints of the torso's joint_trajectory_controller, in its order.
            Every planned joint after the wheels belongs to exactly one of the two controllers.
        wheel_radius: r (m).
        wheel_separation: s, the distance between the wheels' contact points (m).
        period: The planner's control period Δt (s).
        watchdog_timeout: How long (s) a command keeps the base moving without a newer one;
            TIAGo's cmd_vel_timeout by default. At least one control period.
        points_ahead: Trajectory points per command: 1 (the period's end) or 2 (and one
            period more at the command's rates).

    Raises:
        ValueError: Naming the field whose value is wrong.
    """

    joint_names: Sequence[str]
    arm_controller_joints: Sequence[str]
    torso_controller_joints: Sequence[str]
    wheel_radius: float
    wheel_separation: float
    period: float
    watchdog_timeout: float = TIAGO_COMMAND_TIMEOUT
    points_ahead: int = 2

    def __post_init__(self):
        for name in ("joint_names", "arm_controller_joints", "torso_controller_joints"):
            object.__setattr__(self, name, _joint_tuple(name, getattr(self, name)))
        if len(self.joint_names) < WHEEL_COUNT:
            raise ValueError(f"joint_names: the two wheels (left, right) come first, got {list(self.joint_names)}")
        for name in ("arm_controller_joints", "torso_controller_joints"):
            self._check_controller_joints(name)
        self._check_every_joint_controlled()
        for name in ("wheel_radius", "wheel_separation", "period", "watchdog_timeout"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be positive and finite (s or m), got {value}")
        if self.watchdog_timeout < self.period:
            raise ValueError(f"watchdog_timeout ({self.watchdog_timeout} s) must be at least the control period "
                             f"({self.period} s)")
        if isinstance(self.points_ahead, bool) or self.points_ahead not in (1, 2):
            raise ValueError(f"points_ahead must be 1 or 2, got {self.points_ahead!r}")

    @property
    def geometry(self) -> DifferentialDriveGeometry:
        """The base as the planner has it: the wheels' radius and half the separation (m); the
        axle's offset does not change the base frame's twist."""
        return DifferentialDriveGeometry(self.wheel_radius, 0.5 * self.wheel_separation, 0.0)

    @property
    def wheel_joints(self) -> tuple[str, str]:
        """The planned wheel joints: left, right."""
        return self.joint_names[0], self.joint_names[1]

    def _check_controller_joints(self, name: str) -> None:
        for joint in getattr(self, name):
            if joint not in self.joint_names:
                raise ValueError(f"{name}: '{joint}' is not a planned joint (joint_names)")
            if joint in self.wheel_joints:
                raise ValueError(f"{name}: '{joint}' is a wheel, which the base controller drives")

    def _check_every_joint_controlled(self) -> None:
        for joint in self.torso_controller_joints:
            if joint in self.arm_controller_joints:
                raise ValueError(f"torso_controller_joints: '{joint}' is in arm_controller_joints too")
        controlled = set(self.arm_controller_joints) | set(self.torso_controller_joints)
        for joint in self.joint_names[WHEEL_COUNT:]:
            if joint not in controlled:
                raise ValueError(f"joint_names: '{joint}' is in neither arm_controller_joints nor "
                                 "torso_controller_joints")


def _joint_tuple(name: str, joints) -> tuple[str, ...]:
    if isinstance(joints, str):
        raise ValueError(f"{name} must be a sequence of joint names, not the string '{joints}'")
    joints = tuple(joints)
    for joint in joints:
        if not isinstance(joint, str) or not joint:
            raise ValueError(f"{name}: {joint!r} is not a joint name")
    repeated = sorted({joint for joint in joints if joints.count(joint) > 1})
    if repeated:
        raise ValueError(f"{name}: {repeated} appear more than once")
    return joints


class BaseTwist(NamedTuple):
    """What the base controller's Twist carries, in the base frame: linear.x and angular.z."""

    forward_speed: float  # v (m/s), along the base's x
    yaw_rate: float  # ω (rad/s), about the base's z


ZERO_TWIST = BaseTwist(0.0, 0.0)


class TrajectoryPoint(NamedTuple):
    """One point of a JointTrajectory, in its controller's joint order."""

    seconds: float  # time_from_start (s)
    positions: tuple[float, ...]  # rad, m
    velocities: tuple[float, ...]  # rad/s, m/s


class ControllerTrajectory(NamedTuple):
    """A joint_trajectory_controller's JointTrajectory as plain data; no joints, no trajectory."""

    joint_names: tuple[str, ...]
    points: tuple[TrajectoryPoint, ...]


def _checked(command: robot_command, settings: BridgeSettings) -> robot_command:
    problem = command_problem(command, settings.joint_names)
    if problem:
        raise ValueError(f"malformed robot_command: {problem}")
    return command


def twist_from_command(command: robot_command, settings: BridgeSettings) -> BaseTwist:
    """The base's forward speed v = r(ω_L + ω_R)/2 (m/s) and yaw rate ω = r(ω_R − ω_L)/s (rad/s),
    base frame, from the command's wheel rates ω_L, ω_R (rad/s, positive drives forward).

    Raises:
        ValueError: If `command_problem` finds the command malformed.
    """
    return BaseTwist(*settings.geometry.axle_speed_and_yaw_rate(_checked(command, settings).velocity))


def controller_trajectory(command: robot_command, controller_joints: Sequence[str],
                          settings: BridgeSettings) -> ControllerTrajectory:
    """The trajectory of one controller's joints from a command.

    Point 1 at time_from_start Δt: the command's positions (rad, m) and rates (rad/s, m/s) at the
    period's end. Point 2 (with settings.points_ahead 2) at 2Δt: those positions plus the rates
    times Δt, the rates held one period more, so that the controller does not stop at point 1
    before the next command comes.

    Raises:
        ValueError: If `command_problem` finds the command malformed, or a joint is not planned.
    """
    _checked(command, settings)
    missing = [joint for joint in controller_joints if joint not in settings.joint_names]
    if missing:
        raise ValueError(f"{missing} are not planned joints")
    indices = [settings.joint_names.index(joint) for joint in controller_joints]
    if not indices:
        return ControllerTrajectory((), ())
    positions = np.asarray(command.position, dtype=float)[indices]
    velocities = np.asarray(command.velocity, dtype=float)[indices]
    period = settings.period
    points = [TrajectoryPoint(period, tuple(positions.tolist()), tuple(velocities.tolist()))]
    if settings.points_ahead == 2:
        points.append(TrajectoryPoint(2.0 * period, tuple((positions + velocities * period).tolist()),
                                      tuple(velocities.tolist())))
    return ControllerTrajectory(tuple(controller_joints), tuple(points))


def arm_trajectory(command: robot_command, settings: BridgeSettings) -> ControllerTrajectory:
    """The arm controller's trajectory from a command (`controller_trajectory`)."""
    return controller_trajectory(command, settings.arm_controller_joints, settings)


def torso_trajectory(command: robot_command, settings: BridgeSettings) -> ControllerTrajectory:
    """The torso controller's trajectory from a command (`controller_trajectory`)."""
    return controller_trajectory(command, settings.torso_controller_joints, settings)


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """The heading (rad, about world z, in (−π, π]) of an orientation quaternion in ROS's
    (x, y, z, w) order; it need not be of unit length.

    Raises:
        ValueError: If the quaternion is zero or not finite.
    """
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not (math.isfinite(norm) and norm > 0):
        raise ValueError(f"the quaternion ({x}, {y}, {z}, {w}) is not an orientation")
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


class JointReadings(NamedTuple):
    """A sensor_msgs/JointState's arrays: names, positions (rad, m), rates (rad/s, m/s) and
    efforts (N m, N; may be empty)."""

    names: Sequence[str]
    positions: Sequence[float]
    velocities: Sequence[float]
    efforts: Sequence[float] = ()


class BaseOdometry(NamedTuple):
    """A nav_msgs/Odometry of the base: its pose in the odometry (world) frame and its twist in
    the base frame."""

    x: float  # m
    y: float  # m
    yaw: float  # heading θ (rad)
    forward_speed: float  # v, twist.linear.x (m/s)
    yaw_rate: float  # ω, twist.angular.z (rad/s)


def world_base_twist(yaw: float, forward_speed: float, yaw_rate: float) -> tuple[float, float, float]:
    """(ẋ, ẏ, θ̇) in the world frame (m/s, rad/s) of a base heading `yaw` (rad) that moves at
    `forward_speed` (m/s, base frame x) and turns at `yaw_rate` (rad/s)."""
    return forward_speed * math.cos(yaw), forward_speed * math.sin(yaw), yaw_rate


def _planned_values(readings: JointReadings, joint_names: Sequence[str]) -> tuple[list, list, list]:
    names = list(readings.names)
    for field in ("positions", "velocities"):
        if len(getattr(readings, field)) != len(names):
            raise ValueError(f"the JointState has {len(getattr(readings, field))} {field} for {len(names)} names")
    efforts = list(readings.efforts) or [0.0] * len(names)
    if len(efforts) != len(names):
        raise ValueError(f"the JointState has {len(efforts)} efforts for {len(names)} names")
    missing = [joint for joint in joint_names if joint not in names]
    if missing:
        raise ValueError(f"the JointState lacks the planned joints {missing}")
    indices = [names.index(joint) for joint in joint_names]
    return ([float(readings.positions[i]) for i in indices], [float(readings.velocities[i]) for i in indices],
            [float(efforts[i]) for i in indices])


class AppliedRates(NamedTuple):
    """What the robot's driver runs the joints at, as a robot_status reports it."""

    velocity: tuple[float, ...]  # applied_velocity: rad/s, m/s, in the planner's joint order
    driver_state: int  # messages.APPLYING (a fresh command's rates) or BRAKING (zeros)


def _applied_velocity(applied_velocity: Sequence[float], joint_names: Sequence[str]) -> list[float]:
    return checked_vector(applied_velocity, len(joint_names), "applied_velocity",
                          "one rate for each planned joint, rad/s or m/s").tolist()


def _driver_state(driver_state: int) -> int:
    if isinstance(driver_state, bool) or driver_state not in (APPLYING, HOLDING, BRAKING):
        raise ValueError(f"driver_state must be APPLYING ({APPLYING}), HOLDING ({HOLDING}) or BRAKING ({BRAKING}), "
                         f"got {driver_state!r}")
    return int(driver_state)


def status_from_ros(readings: JointReadings, odometry: BaseOdometry, joint_names: Sequence[str], utime: int,
                    sequence: int, trunk_tilt: Sequence[float] | None = None, *,
                    applied_velocity: Sequence[float], driver_state: int) -> robot_status:
    """The robot_status of a JointState, an odometry and what the bridge has the joints run at.

    Args:
        readings: The JointState's arrays, in any order, with other joints among them.
        odometry: The base's odometry; its base-frame twist becomes the world-frame base_twist
            (ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω).
        joint_names: The planned joints, whose values the status carries in this order.
        utime: When the state was measured (µs, the bridge's clock).
        sequence: One more than the last status's.
        trunk_tilt: Roll, pitch (rad) and their rates (rad/s) of the trunk; zeros if None.
        applied_velocity: The rates (rad/s, m/s; one per planned joint, in joint_names' order)
            the bridge has the controllers run the joints at: the fresh command's, or zeros
            once the watchdog has stopped the base (`CommandWatchdog.applied_at`). Not the
            measured rates, which are the JointState's.
        driver_state: messages.APPLYING (0, a fresh command's rates), HOLDING (1, the last
            command's held) or BRAKING (2, zeros: the command is stale, or none arrived). The
            planner plans from applied_velocity where it is not APPLYING.

    Returns:
        The status.

    Raises:
        ValueError: If a planned joint is missing from the JointState (naming it), its arrays'
            sizes disagree, applied_velocity is not one rate per planned joint or driver_state
            not one of the three (naming them), or `status_problem` finds the status malformed
            (a value not finite).
    """
    applied = _applied_velocity(applied_velocity, joint_names)
    state = _driver_state(driver_state)
    positions, velocities, efforts = _planned_values(readings, joint_names)
    status = robot_status()
    status.utime, status.sequence = int(utime), int(sequence)
    status.num_joints, status.joint_name = len(joint_names), list(joint_names)
    status.position, status.velocity, status.effort = positions, velocities, efforts
    status.base_pose = [float(odometry.x), float(odometry.y), float(odometry.yaw)]
    status.base_twist = list(world_base_twist(odometry.yaw, odometry.forward_speed, odometry.yaw_rate))
    status.applied_velocity, status.driver_state = applied, state
    status.trunk_tilt = [0.0] * TILT_SIZE if trunk_tilt is None else [float(value) for value in trunk_tilt]
    problem = status_problem(status, joint_names)
    if problem:
        raise ValueError(f"malformed robot_status: {problem}")
    return status


class CommandWatchdog:
    """Which twist the base gets: the last accepted command's while it is fresh, zero otherwise;
    and which rates a status reports the joints run at (`applied_at`).

    A command is fresh at time t (µs, the bridge's clock) while t − (when it was accepted) is
    at most settings.watchdog_timeout and t is at most its valid_until. Before any command,
    and once the last one is stale, the twist is zero. A malformed command (`command_problem`)
    is refused: counted, its problem kept, nothing of it applied, and the base stops until a good
    one comes; one stale on arrival or out of order is refused too (`accept`). The node sends
    the arm and torso only the commands accepted.

    Attributes:
        settings: The BridgeSettings.
        command: The last accepted robot_command, or None.
        accepted_utime: When it was accepted (µs), or None.
        twist: Its BaseTwist (ZERO_TWIST before any).
        accepted: How many commands were accepted.
        refused: How many were refused.
        last_problem: What was wrong with the last refused one, or None.
        ticks: How many times `twist_at` was asked.
        stale_ticks: How many of those gave a zero twist for want of a fresh command.
    """

    def __init__(self, settings: BridgeSettings):
        self.settings = settings
        self.command: robot_command | None = None
        self.accepted_utime: int | None = None
        self.twist = ZERO_TWIST
        self.accepted = 0
        self.refused = 0
        self.last_problem: str | None = None
        self.ticks = 0
        self.stale_ticks = 0

    def accept(self, command: robot_command, utime: int) -> str | None:
        """Takes a command received at `utime` (µs); returns None, or the problem it was refused for.

        Refused: a malformed one (and the base then stops, as the planner's robot-side guard
        brakes, until a good one comes), one past its valid_until on arrival, and one older than
        the last accepted (a lower sequence number answering no later a status). A repeat of the
        last is ignored.
        """
        last = self.command
        if last is not None and command.sequence == last.sequence and command.status_utime == last.status_utime:
            return None
        problem = command_problem(command, self.settings.joint_names)
        if problem:
            self.command, self.accepted_utime, self.twist = None, None, ZERO_TWIST
        elif utime > command.valid_until:
            problem = f"it arrived past its valid_until, {(utime - command.valid_until) / 1e3:.1f} ms late"
        elif last is not None and command.sequence < last.sequence and command.status_utime <= last.status_utime:
            problem = f"command {command.sequence} came after command {last.sequence}: out of sequence"
        if problem:
            self.refused += 1
            self.last_problem = problem
            return problem
        self.command, self.accepted_utime = command, int(utime)
        self.twist = twist_from_command(command, self.settings)
        self.accepted += 1
        return None

    def is_fresh(self, utime: int) -> bool:
        """Whether the last accepted command still drives the base at `utime` (µs)."""
        if self.command is None:
            return False
        recent = utime - self.accepted_utime <= to_utime(self.settings.watchdog_timeout)
        return recent and utime <= self.command.valid_until

    def applied_at(self, utime: int) -> AppliedRates:
        """The rates the joints run at at `utime` (µs) and the driver_state a status reports.

        While the last accepted command is fresh: its velocity (rad/s, m/s, the planner's joint
        order) and APPLYING. Before any command, or once it is stale: zeros and BRAKING, since
        the base then gets a zero twist and the arm and torso controllers hold their last
        point. Unlike `twist_at`, this counts no ticks.
        """
        if self.is_fresh(utime):
            return AppliedRates(tuple(float(rate) for rate in self.command.velocity), APPLYING)
        return AppliedRates((0.0,) * len(self.settings.joint_names), BRAKING)

    def twist_at(self, utime: int) -> BaseTwist:
        """The twist to send at `utime` (µs): the command's while fresh, else ZERO_TWIST."""
        self.ticks += 1
        if self.is_fresh(utime):
            return self.twist
        self.stale_ticks += 1
        return ZERO_TWIST
