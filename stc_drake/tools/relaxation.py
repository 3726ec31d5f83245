"""What held a run's task back: where the path asked more than the robot could give.

A TASK_RELAXED period follows the path as closely as the hard constraints allow. The
controller counts, of those periods, the ones whose command met each row family
(`SimulationResult.relaxed_periods_by_binding`); the joint box is told apart here, from
the logged commands, by joint and by limit: the velocity limit, the acceleration limit, the
speed the brake can take off, and an arm joint's position limit (its brake's travel v·T_b).
"""

from collections import Counter

import numpy as np

from stc_drake.geometry.differential_drive import BASE_POSE_SIZE, WHEEL_COUNT
from stc_drake.planning.joint_box import JointBox, acceleration_scale
from stc_drake.planning.qp import BINDING_TOLERANCE, JOINT_LIMITS
from stc_drake.planning.stc_qp import ControllerStatus

# How each row family reads in a sentence.
FAMILY_NAMES = {
    "zmp": "the STC (the ZMP δ inside)",
    "rest_centre_of_mass": "the brake (the static margin at rest)",
    "static_centre_of_mass": "the static stability (the centre of mass δ inside)",
    "support_floor": "the support-force floor",
    "traction": "traction",
    "wheel_torque": "a wheel motor's torque",
    "joint_torque": "an arm joint's torque",
    "obstacle": "an obstacle",
}


def joint_limits_binding(result, robot, controller) -> Counter:
    """How many TASK_RELAXED samples had each joint at each of its limits.

    Args:
        result: The run's SimulationResult.
        robot: Its RobotModel.
        controller: The run's ControllerConfig (Δt, α and T_b).

    Returns:
        A Counter of (limit, joint name) → samples, the limit one of "velocity limit",
        "acceleration limit", "braking speed" and "position limit".
    """
    box = JointBox(robot, controller)
    names = robot.description.wheel_joints + robot.description.arm_joints
    alpha = acceleration_scale(controller, robot.reduced_velocity_count)
    v_lower, v_upper = box.velocity_limits
    a_lower, a_upper = box.acceleration_limits
    brake_upper = alpha * -a_lower * box.braking_time
    brake_lower = alpha * a_upper * -box.braking_time
    p_lower, p_upper = box.position_limits
    counts = Counter()
    tolerance = BINDING_TOLERANCE
    for k in np.flatnonzero(result.status == ControllerStatus.TASK_RELAXED):
        v, a = result.velocity_command[k], result.acceleration[k]
        arm = result.configuration[k, BASE_POSE_SIZE:]
        at = {
            "velocity limit": (v >= v_upper - tolerance) | (v <= v_lower + tolerance),
            "acceleration limit": ((a >= alpha * a_upper - tolerance / box.period)
                                   | (a <= alpha * a_lower + tolerance / box.period)),
            "braking speed": (v >= brake_upper - tolerance) | (v <= brake_lower + tolerance),
            "position limit": np.concatenate([np.zeros(WHEEL_COUNT, dtype=bool),
                                              (v[WHEEL_COUNT:] >= (p_upper - arm) / box.braking_time - tolerance)
                                              | (v[WHEEL_COUNT:] <= (p_lower - arm) / box.braking_time + tolerance)]),
        }
        for limit, joints in at.items():
            counts.update((limit, names[j]) for j in np.flatnonzero(joints))
    return counts


def relaxation_warning(result, robot, controller) -> str | None:
    """One line on a run whose task gave way: for how many periods, the largest tracking error,
    and what was binding while it did, most often first; None for a run that never gave way.

    Args:
        result: The run's SimulationResult.
        robot: Its RobotModel.
        controller: The run's ControllerConfig.

    Returns:
        The line, or None.
    """
    relaxed = int(result.periods_by_status[ControllerStatus.TASK_RELAXED])
    if not relaxed:
        return None
    # The logs sample every log period, which may span several control periods.
    per_sample = max(1.0, float(np.median(np.diff(result.t))) / controller.period) if result.t.size > 1 else 1.0
    causes = Counter({f"{limit} of {joint}": round(count * per_sample)
                      for (limit, joint), count in joint_limits_binding(result, robot, controller).items()})
    if result.binding_families is not None:
        causes.update({FAMILY_NAMES.get(family, family.replace("_", " ")): int(count)
                       for family, count in zip(result.binding_families, result.relaxed_periods_by_binding)
                       if family != JOINT_LIMITS and count})
    binding = (", ".join(f"{cause} ({count})" for cause, count in causes.most_common()) if causes
               else "no row met with equality")
    noise = result.relaxed_periods_within_noise or 0
    within = f", {noise} of them by no more than the state's own noise asks" if noise else ""
    return (f"the task gave way in {relaxed} of {int(np.sum(result.periods_by_status))} control periods{within} "
            f"(largest tracking error {1e3 * np.max(result.tracking_error()):.1f} mm); binding while it did, "
            f"in periods: {binding}")
