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
from stc_drake.simulation.run import DONE_DISTANCE, REST_SPEED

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


STOPS = (ControllerStatus.SAFE_STOP, ControllerStatus.LEAST_TIPPING_STOP)


def stopped_periods(result) -> int:
    """How many control periods of the run braked to rest (SAFE_STOP or LEAST_TIPPING_STOP)."""
    return int(sum(result.periods_by_status[status] for status in STOPS))


def stop_causes(result) -> str:
    """The families whose moving rows a run's stopped periods' commands missed, most often first,
    with their counts (`StcQpResult.unmet`): the rows that no braking command met as a moving one,
    a pointer to what took the room, not a proof of which row alone did."""
    if result.binding_families is None or result.stopped_periods_by_cause is None:
        return "not counted"
    counts = Counter({family_name(family): int(count)
                      for family, count in zip(result.binding_families, result.stopped_periods_by_cause) if count})
    return ", ".join(f"{cause} ({count})" for cause, count in counts.most_common()) if counts else "none"


def family_name(family: str) -> str:
    """How a row family reads in a sentence."""
    return FAMILY_NAMES.get(family, family.replace("_", " "))


def outcome_warning(result) -> str | None:
    """The headline of a run whose end effector ends further than DONE_DISTANCE (1 cm) from the
    path's end: where it ends, and, where it stopped, for how many periods, from when and the
    moving rows its brake missed (`stop_causes`); None for a run that got there.

    Args:
        result: The run's SimulationResult.

    Returns:
        The line, or None.
    """
    if result.tracking_error()[-1] <= DONE_DISTANCE:
        return None
    end_error = 1e3 * float(result.tracking_error()[-1])
    moving = float(np.max(np.abs(result.velocity_command[-1]))) >= REST_SPEED
    ends = f"its end effector ends {end_error:.1f} mm from the path's end{', still moving' if moving else ''}"
    stopped = stopped_periods(result)
    if not stopped:
        return f"the robot did not do its task: {ends}"
    logged = result.t[np.isin(result.status, STOPS)]  # none where the log's samples miss every stop
    since = f", from t = {float(logged[0]):.3f} s," if logged.size else ""
    return (f"the robot stopped and did not follow its path: it braked towards rest in {stopped} of "
            f"{int(np.sum(result.periods_by_status))} control periods{since} and {ends}; the "
            f"moving rows its braking commands missed, in periods: {stop_causes(result)}")


def relaxation_warning(result, robot, controller) -> str | None:
    """One line on a run whose task gave way (TASK_RELAXED or stopped periods): for how many
    periods, the largest tracking error, what was binding while it relaxed and the moving rows
    missed while it stopped (`stop_causes`), most often first; None for a run that never gave way.

    Args:
        result: The run's SimulationResult.
        robot: Its RobotModel.
        controller: The run's ControllerConfig.

    Returns:
        The line, or None.
    """
    relaxed = int(result.periods_by_status[ControllerStatus.TASK_RELAXED])
    stopped = stopped_periods(result)
    if not relaxed + stopped:
        return None
    total = int(np.sum(result.periods_by_status))
    error = f"largest tracking error {1e3 * np.max(result.tracking_error()):.1f} mm"
    stops = f"; the moving rows missed while it stopped, in periods: {stop_causes(result)}" if stopped else ""
    if not relaxed:
        return f"the task gave way in {stopped} of {total} control periods, all of them stopped ({error}){stops}"
    # The logs sample every log period, which may span several control periods.
    per_sample = max(1.0, float(np.median(np.diff(result.t))) / controller.period) if result.t.size > 1 else 1.0
    causes = Counter({f"{limit} of {joint}": round(count * per_sample)
                      for (limit, joint), count in joint_limits_binding(result, robot, controller).items()})
    if result.binding_families is not None:
        causes.update({family_name(family): int(count)
                       for family, count in zip(result.binding_families, result.relaxed_periods_by_binding)
                       if family != JOINT_LIMITS and count})
    binding = (", ".join(f"{cause} ({count})" for cause, count in causes.most_common()) if causes
               else "no row met with equality")
    noise = result.relaxed_periods_within_noise or 0
    within = f", {noise} of them by no more than the state's own noise asks" if noise else ""
    split = f" ({relaxed} relaxed{within}, {stopped} stopped)" if stopped else within
    return (f"the task gave way in {relaxed + stopped} of {total} control periods{split} ({error}); binding while "
            f"it {'relaxed' if stopped else 'did'}, in periods: {binding}{stops}")
