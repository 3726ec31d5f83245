"""A ROS 2 node between PAL Robotics' TIAGo and the planner's LCM messages.

This node is not tested here (rclpy is not on PyPI); its ROS-free core,
`stc_drake.hardware.tiago_bridge`, is.

    /joint_states, /mobile_base_controller/odom ─▶ robot_status on STC_STATUS (every period)
    robot_command on STC_COMMAND ─▶ watchdog ─▶ /mobile_base_controller/cmd_vel_unstamped (every period)
                                 └▶ /arm_controller/joint_trajectory, /torso_controller/joint_trajectory

Start the planner and the node on one LCM URL (ROS 2 humble sourced, `pip install lcm`):

    stc-drake plan tiago_reach --lcm 'udpm://239.255.76.67:7667?ttl=0'
    python examples/ros2_bridge.py tiago_reach --lcm 'udpm://239.255.76.67:7667?ttl=0'

The planned joints, the wheel radius and separation and the control period come from the
scenario; the status is stamped with the node's clock (µs), which is the clock the command's
valid_until is read in. The base gets a zero twist once no command came for 0.25 s or its
valid_until passed; the arm and torso hold the last trajectory point they were sent. Each
status's applied_velocity and driver_state are the watchdog's at the status's stamp: the
fresh command's rates and APPLYING, or zeros and BRAKING. The trunk tilt is sent as zeros:
TIAGo's base IMU is not read.
"""

import argparse
import struct
import sys

from stc_drake import WireConfig, load_robot, load_scenario
from stc_drake.hardware.messages import robot_command
from stc_drake.hardware.tiago_bridge import (
    TIAGO_COMMAND_TIMEOUT,
    BaseOdometry,
    BridgeSettings,
    CommandWatchdog,
    JointReadings,
    arm_trajectory,
    status_from_ros,
    torso_trajectory,
    yaw_from_quaternion,
)

STATUS_CHANNEL = WireConfig().status_channel  # the planner's defaults, before a bus's channel_suffix
COMMAND_CHANNEL = WireConfig().command_channel
DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"
TORSO_JOINTS = ("torso_lift_joint",)
JOINT_STATES_TOPIC = "/joint_states"
ODOMETRY_TOPIC = "/mobile_base_controller/odom"
TWIST_TOPIC = "/mobile_base_controller/cmd_vel_unstamped"
ARM_TOPIC = "/arm_controller/joint_trajectory"
TORSO_TOPIC = "/torso_controller/joint_trajectory"
LCM_POLL_PERIOD = 0.002  # s, how often the node takes the commands LCM has received
NANOSECONDS_PER_MICROSECOND = 1000


def parse_arguments(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description="Bridge TIAGo's ROS 2 controllers and the planner's LCM messages.",
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("scenario", nargs="?", default="tiago_reach", help="the scenario the planner runs")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scenario key, as `stc-drake plan --set` (repeatable)")
    parser.add_argument("--lcm", default=DEFAULT_LCM_URL, help="the LCM URL")
    parser.add_argument("--channel-suffix", default="", help="appended to STC_STATUS and STC_COMMAND")
    parser.add_argument("--torso-joints", nargs="*", default=list(TORSO_JOINTS),
                        help="the planned joints of the torso controller; the other arm joints are the arm's")
    parser.add_argument("--timeout", type=float, default=TIAGO_COMMAND_TIMEOUT,
                        help="seconds without a command before the base gets a zero twist")
    parser.add_argument("--points-ahead", type=int, choices=(1, 2), default=2,
                        help="trajectory points per command sent to the arm and torso controllers")
    return parser.parse_args(argv)


def bridge_settings(args: argparse.Namespace) -> BridgeSettings:
    """The BridgeSettings of the scenario: its joints, its model's wheels, its control period."""
    scenario = load_scenario(args.scenario, overrides=args.set)
    geometry = load_robot(scenario).geometry
    arm_joints = list(scenario.robot.arm_joints)
    return BridgeSettings(
        joint_names=[*scenario.robot.wheel_joints, *arm_joints],
        arm_controller_joints=[joint for joint in arm_joints if joint not in args.torso_joints],
        torso_controller_joints=[joint for joint in arm_joints if joint in args.torso_joints],
        wheel_radius=geometry.wheel_radius, wheel_separation=2.0 * geometry.half_track,
        period=scenario.controller.period, watchdog_timeout=args.timeout, points_ahead=args.points_ahead)


class TiagoBridge:
    """The node's callbacks: ROS messages to statuses, commands to ROS messages."""

    def __init__(self, node, lcm_connection, settings: BridgeSettings, channel_suffix: str):
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        from trajectory_msgs.msg import JointTrajectory

        self.node, self.lcm, self.settings = node, lcm_connection, settings
        self.watchdog = CommandWatchdog(settings)
        self.status_channel = STATUS_CHANNEL + channel_suffix
        self.twist_type = Twist
        self.joint_state, self.odometry, self.sequence = None, None, 0
        node.create_subscription(JointState, JOINT_STATES_TOPIC, self.on_joint_state, 10)
        node.create_subscription(Odometry, ODOMETRY_TOPIC, self.on_odometry, 10)
        self.twist_publisher = node.create_publisher(Twist, TWIST_TOPIC, 10)
        self.arm_publisher = node.create_publisher(JointTrajectory, ARM_TOPIC, 10)
        self.torso_publisher = node.create_publisher(JointTrajectory, TORSO_TOPIC, 10)
        lcm_connection.subscribe(COMMAND_CHANNEL + channel_suffix, self.on_command)
        node.create_timer(settings.period, self.publish_status)
        node.create_timer(settings.period, self.publish_twist)
        node.create_timer(LCM_POLL_PERIOD, self.poll_lcm)

    def now_utime(self) -> int:
        """The node's clock (µs): the statuses' stamps and the commands' valid_until."""
        return self.node.get_clock().now().nanoseconds // NANOSECONDS_PER_MICROSECOND

    def on_joint_state(self, message):
        self.joint_state = message

    def on_odometry(self, message):
        self.odometry = message

    def poll_lcm(self):
        while self.lcm.handle_timeout(0) > 0:
            pass

    def publish_status(self):
        if self.joint_state is None or self.odometry is None:
            return
        state, pose, twist = self.joint_state, self.odometry.pose.pose, self.odometry.twist.twist
        readings = JointReadings(state.name, state.position, state.velocity, state.effort)
        quaternion = pose.orientation
        odometry = BaseOdometry(pose.position.x, pose.position.y,
                                yaw_from_quaternion(quaternion.x, quaternion.y, quaternion.z, quaternion.w),
                                twist.linear.x, twist.angular.z)
        utime = self.now_utime()
        applied = self.watchdog.applied_at(utime)
        try:
            status = status_from_ros(readings, odometry, self.settings.joint_names, utime, self.sequence + 1,
                                     applied_velocity=applied.velocity, driver_state=applied.driver_state)
        except ValueError as error:
            self.node.get_logger().warning(f"no status sent: {error}", throttle_duration_sec=1.0)
            return
        self.sequence += 1
        self.lcm.publish(self.status_channel, status.encode())

    def publish_twist(self):
        forward_speed, yaw_rate = self.watchdog.twist_at(self.now_utime())
        message = self.twist_type()
        message.linear.x, message.angular.z = float(forward_speed), float(yaw_rate)
        self.twist_publisher.publish(message)

    def on_command(self, channel, data):
        try:
            command = robot_command.decode(data)
        except (ValueError, struct.error) as error:
            self.node.get_logger().warning(f"undecodable robot_command: {error}", throttle_duration_sec=1.0)
            return
        problem = self.watchdog.accept(command, self.now_utime())
        if problem:
            self.node.get_logger().warning(f"robot_command refused: {problem}", throttle_duration_sec=1.0)
            return
        for publisher, trajectory in ((self.arm_publisher, arm_trajectory(command, self.settings)),
                                      (self.torso_publisher, torso_trajectory(command, self.settings))):
            if trajectory.points:
                publisher.publish(joint_trajectory_message(trajectory))

    def stop_base(self):
        self.twist_publisher.publish(self.twist_type())


def joint_trajectory_message(trajectory):
    """A trajectory_msgs/JointTrajectory of a ControllerTrajectory, to start on arrival."""
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    message = JointTrajectory()
    message.joint_names = list(trajectory.joint_names)
    for seconds, positions, velocities in trajectory.points:
        point = JointTrajectoryPoint()
        point.positions, point.velocities = list(positions), list(velocities)
        whole = int(seconds)
        point.time_from_start = Duration(sec=whole, nanosec=int(round((seconds - whole) * 1e9)))
        message.points.append(point)
    return message


def main(argv: list[str] | None = None) -> None:
    """Runs the node until interrupted; `argv` as sys.argv (the program first), ROS arguments among them."""
    import lcm
    import rclpy
    from rclpy.utilities import remove_ros_args

    argv = sys.argv if argv is None else argv
    args = parse_arguments(remove_ros_args(argv)[1:])
    settings = bridge_settings(args)
    rclpy.init(args=argv)
    node = rclpy.create_node("stc_tiago_bridge")
    bridge = TiagoBridge(node, lcm.LCM(args.lcm), settings, args.channel_suffix)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        bridge.stop_base()
        node.get_logger().info(f"commands accepted {bridge.watchdog.accepted}, refused {bridge.watchdog.refused}, "
                               f"stale ticks {bridge.watchdog.stale_ticks} of {bridge.watchdog.ticks}")
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
