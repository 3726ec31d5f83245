"""The joint box of the paper's eqs. 10–11, and the brake's share of it.

The command v = q̇_v lies within the velocity limits, within Δt α q̈ of the
previous command (the acceleration limits), at speeds the brake of time
constant T_b can take off within them (|v| ≤ α q̈_max T_b), and, for the arm,
where the brake's travel v·T_b stays within the position limits.
"""

import numpy as np
from numpy.typing import ArrayLike

from stc_drake.geometry.differential_drive import BASE_POSE_SIZE, WHEEL_COUNT


def acceleration_scale(config, reduced_velocity_count: int) -> np.ndarray:
    """α of `config` (a ControllerConfig), 1 for every entry of q̇_v when it gives none.

    Args:
        config: The controller's settings.
        reduced_velocity_count: The number of entries of q̇_v.

    Returns:
        α, one scale per entry of q̇_v.
    """
    return np.asarray(config.acceleration_scale or [1.0] * reduced_velocity_count, dtype=float)


def braking_time(config, velocity_limits, acceleration_limits) -> float:
    """T_b (s): `config.braking_time`, or when that is 0 the longest any joint takes to stop.

    A joint stops from its velocity limit at α times its acceleration limit.

    Args:
        config: The controller's settings (a ControllerConfig).
        velocity_limits: (lower, upper) of q̇_v (rad/s).
        acceleration_limits: (lower, upper) of q̈_v (rad/s²).

    Returns:
        T_b (s).
    """
    if config.braking_time > 0:
        return float(config.braking_time)
    (v_lower, v_upper), (a_lower, a_upper) = velocity_limits, acceleration_limits
    alpha = acceleration_scale(config, v_lower.size)
    return float(np.max(np.maximum(v_upper / (alpha * -a_lower), -v_lower / (alpha * a_upper))))


class JointBox:
    """The boxes on q̇_v of one robot (a RobotModel) and controller configuration.

    Args:
        robot: The RobotModel, which gives the velocity, acceleration and arm position limits.
        config: The controller's settings (a ControllerConfig): Δt, α and T_b.

    Attributes:
        braking_time: T_b (s), as `braking_time` gives it.
        step_lower: The largest decrease of q̇_v in one period, Δt α q̈_l (rad/s; eq. 11).
        step_upper: The largest increase, Δt α q̈_u (rad/s).
    """

    def __init__(self, robot, config):
        nv = robot.reduced_velocity_count
        self.period = float(config.period)
        alpha = acceleration_scale(config, nv)
        self.velocity_limits = robot.velocity_limits()
        self.acceleration_limits = robot.acceleration_limits()
        self.position_limits = robot.arm_position_limits()
        self.braking_time = braking_time(config, self.velocity_limits, self.acceleration_limits)
        acc_lower, acc_upper = self.acceleration_limits
        # Largest change of q̇_v in one period (eq. 11).
        self.step_lower = self.period * alpha * acc_lower
        self.step_upper = self.period * alpha * acc_upper
        # The brake decelerates by |v|/T_b: within the limits while |v| ≤ α q̈_max T_b; a command
        # also keeps within the velocity limits.
        self._speed_lower = np.maximum(self.velocity_limits[0], alpha * acc_upper * -self.braking_time)
        self._speed_upper = np.minimum(self.velocity_limits[1], alpha * -acc_lower * self.braking_time)

    def command_box(self, q: ArrayLike, previous_command: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper q̇_v (rad/s) of a command: eqs. 10–11 and the brake.

        The intersection of the velocity limits, the acceleration limits
        q̇_v,prev + Δt α q̈_l ≤ q̇_v ≤ q̇_v,prev + Δt α q̈_u, the speeds the brake can
        take off within them (|q̇_v| ≤ α q̈_max T_b), and for the arm the
        position limits: the brake moves a joint by q̇·T_b in all, so
        (q_l − q)/T_b ≤ q̇ ≤ (q_u − q)/T_b. Eq. 11's (q_u − q)/Δt would let a
        joint meet its limit at speed, where no command is left.

        Args:
            q: The configuration (x_t, y_t, θ_t, q_m…) (m, rad).
            previous_command: q̇_v,prev, the command of the last period (rad/s).

        Returns:
            (lower, upper) of q̇_v (rad/s); no command lies in it where some lower > upper.
        """
        lower = np.maximum(self._speed_lower, previous_command + self.step_lower)
        upper = np.minimum(self._speed_upper, previous_command + self.step_upper)
        arm = q[BASE_POSE_SIZE:]
        pos_lower, pos_upper = self.position_limits
        np.minimum(upper[WHEEL_COUNT:], (pos_upper - arm) / self.braking_time, out=upper[WHEEL_COUNT:])
        np.maximum(lower[WHEEL_COUNT:], (pos_lower - arm) / self.braking_time, out=lower[WHEEL_COUNT:])
        return lower, upper

    def braking_box(self, previous_command: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """The q̇_v (rad/s) a stop may command.

        Within the velocity and acceleration limits, and no joint faster than before or
        turned round.

        Args:
            previous_command: The command of the last period (rad/s).

        Returns:
            (lower, upper) of q̇_v (rad/s); no command lies in it where some lower > upper.
        """
        return self._limit_box(previous_command, np.minimum(previous_command, 0.0),
                               np.maximum(previous_command, 0.0))

    def decelerate(self, previous_command: ArrayLike) -> np.ndarray:
        """The command one period closer to rest, each joint braked on its own (rad/s).

        Args:
            previous_command: The command of the last period (rad/s).

        Returns:
            Each joint's rate taken towards 0 by the most the acceleration limits allow in one
            period, and not past it (rad/s).
        """
        previous = previous_command
        return np.where(previous > 0, np.maximum(previous + self.step_lower, 0.0),
                        np.minimum(previous + self.step_upper, 0.0))

    def _limit_box(self, previous_command, lower_bound, upper_bound):
        """The velocity limits ∩ the acceleration limits from the previous command ∩ [lower_bound, upper_bound]."""
        lower = np.maximum.reduce([self.velocity_limits[0], previous_command + self.step_lower, lower_bound])
        upper = np.minimum.reduce([self.velocity_limits[1], previous_command + self.step_upper, upper_bound])
        return lower, upper
