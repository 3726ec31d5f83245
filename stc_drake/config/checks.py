"""Checks of a scenario's values, each raising ValueError (or ScenarioError) with one message
that names the field. `stc_drake.simulation.resolve` calls them, once, before anything is
built, and turns each error into a ScenarioError; construction checks nothing."""

import math
import re

import numpy as np

from stc_drake.config.planner import (
    PLANNER_NAMES,
    SOLVERS,
    ControllerConfig,
    EstimatorConfig,
    MonitorConfig,
    ObstacleAvoidanceConfig,
    PathConfig,
)
from stc_drake.config.robot import SHAPES, ObstacleConfig, PayloadConfig
from stc_drake.config.sensors import StateNoiseConfig
from stc_drake.config.simulation import MODES, PERIOD_TOLERANCE, FaultsConfig, SimulationConfig
from stc_drake.config.wire_checks import check_lcm_buses, check_wire_config, check_wire_faults
from stc_drake.errors import ScenarioError

CUSTOM_PLANNER = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")  # controller.planner's module:function


def check_simulation_config(config: SimulationConfig, period: float) -> None:
    """Raises ValueError naming the first field of `config` (a SimulationConfig) out of range.

    In contact mode the control period (s) must be a whole number of plant
    steps, so that every period's acceleration is integrated for exactly its
    length into the actuators' reference.
    """
    if config.mode not in MODES:
        raise ValueError(f"simulation.mode must be one of {', '.join(MODES)}, got '{config.mode}'")
    if not (np.isfinite(config.time_step) and config.time_step > 0.0):
        raise ValueError(f"simulation.time_step must be positive (s), got {config.time_step}")
    if not (np.isfinite(config.friction) and config.friction >= 0.0):
        raise ValueError(f"simulation.friction must be a finite number ≥ 0, got {config.friction}")
    if not (np.isfinite(config.hold) and config.hold >= 0.0):
        raise ValueError(f"simulation.hold must be a finite duration ≥ 0 (s), got {config.hold}")
    check_faults_config(config.faults)
    if not config.contact:
        if config.faults.any:
            raise ValueError("simulation.faults: only contact mode has a plant to perturb; set simulation.mode: "
                             "contact")
        return
    steps = period / config.time_step
    if steps < 1.0 - PERIOD_TOLERANCE or abs(steps - round(steps)) > PERIOD_TOLERANCE * steps:
        raise ValueError(f"simulation.time_step must divide the control period controller.period = {period} s "
                         f"into whole steps (and so be at most it), got {config.time_step} s")


def check_state_noise(noise: StateNoiseConfig, where: str) -> None:
    """Raises ValueError naming the first standard deviation of `noise` (at key `where`) below 0."""
    check_deviations(noise, ("position", "heading_deg", "joint_angle_deg", "joint_position", "velocity"), where)


def check_deviations(config, names, where: str) -> None:
    """Raises ValueError naming the first of `names` of `config` (at key `where`) that is no
    standard deviation (finite and ≥ 0)."""
    for name in names:
        value = getattr(config, name)
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{where}.{name} must be ≥ 0 (a standard deviation), got {value}")


def check_recovery_config(config) -> None:
    """Raises ValueError naming the first field of `config` (controller.recovery) out of range."""
    for name in ("tilt_deg", "resume_tilt_deg", "resume_rate_deg_s"):
        value = getattr(config, name)
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"controller.recovery.{name} must be finite and > 0, got {value}")
    if config.resume_tilt_deg >= config.tilt_deg:
        raise ValueError(f"controller.recovery.resume_tilt_deg must be below tilt_deg ({config.tilt_deg:g}°), "
                         f"got {config.resume_tilt_deg:g}°")


def check_delay_periods(delay, where: str) -> None:
    """Raises ValueError unless `delay` (at key `where`) is a whole number ≥ 0 of control periods."""
    if isinstance(delay, bool) or not float(delay).is_integer() or delay < 0:
        raise ValueError(f"{where} must be a whole number ≥ 0 of control periods, got {delay}")


def check_estimator_config(config: EstimatorConfig) -> None:
    """Raises ValueError naming the first field of `config` (controller.estimator) out of range."""
    if config.measurement_noise is not None:
        check_state_noise(config.measurement_noise, "controller.estimator.measurement_noise")
    if config.delay_periods is not None:
        check_delay_periods(config.delay_periods, "controller.estimator.delay_periods")
    for name in ("position", "angle_deg", "velocity"):
        value = getattr(config.drift, name)
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"controller.estimator.drift.{name} must be ≥ 0 (a standard deviation), got {value}")


def check_faults_config(faults: FaultsConfig) -> None:
    """Raises ValueError naming the first field of `faults` (a FaultsConfig) out of range."""
    if not (np.isfinite(faults.mass_scale) and faults.mass_scale > 0):
        raise ValueError(f"simulation.faults.mass_scale must be positive (1 is the nominal robot), "
                         f"got {faults.mass_scale}")
    if faults.payload_mass is not None and not (np.isfinite(faults.payload_mass) and faults.payload_mass >= 0):
        raise ValueError(f"simulation.faults.payload_mass must be ≥ 0 (kg), got {faults.payload_mass}")
    if len(faults.centre_of_mass_offset) != 3 or not np.all(np.isfinite(faults.centre_of_mass_offset)):
        raise ValueError(f"simulation.faults.centre_of_mass_offset needs 3 finite numbers (m, trunk frame), "
                         f"got {faults.centre_of_mass_offset}")
    if faults.friction is not None and not (np.isfinite(faults.friction) and faults.friction >= 0):
        raise ValueError(f"simulation.faults.friction must be ≥ 0, got {faults.friction}")
    check_state_noise(faults.state_noise, "simulation.faults.state_noise")
    check_deviations(faults.imu_noise, ("tilt_deg", "rate_deg_s"), "simulation.faults.imu_noise")
    check_delay_periods(faults.delay_periods, "simulation.faults.delay_periods")
    push = faults.push
    force = np.asarray(push.force, dtype=float)
    if force.shape != (3,) or not np.all(np.isfinite(force)):
        raise ValueError(f"simulation.faults.push.force needs 3 finite numbers (N, world frame), got {push.force}")
    if not (np.isfinite(push.time) and push.time >= 0):
        raise ValueError(f"simulation.faults.push.time must be ≥ 0 (s), got {push.time}")
    if not (np.isfinite(push.duration) and push.duration >= 0):
        raise ValueError(f"simulation.faults.push.duration must be ≥ 0 (s), got {push.duration}")
    if np.any(force) and push.duration == 0:
        raise ValueError("simulation.faults.push.duration: a push with a force needs a duration > 0 (s)")
    check_wire_faults(faults)


def check_payload_config(config: PayloadConfig) -> None:
    """Raises ValueError naming the payload field that is not a physical body."""
    if not (np.isfinite(config.mass) and config.mass >= 0):
        raise ValueError(f"payload.mass must be finite and ≥ 0 (kg; 0 is no payload), got {config.mass}")
    if len(config.centre_of_mass) != 3 or not np.all(np.isfinite(config.centre_of_mass)):
        raise ValueError("payload.centre_of_mass needs 3 finite numbers (m, end-effector frame), "
                         f"got {config.centre_of_mass}")
    moments = np.asarray(config.inertia, dtype=float)
    if moments.shape != (3,) or not np.all(np.isfinite(moments)) or np.any(moments < 0):
        raise ValueError(f"payload.inertia needs 3 finite moments ≥ 0 (Ixx, Iyy, Izz in kg·m²), got {config.inertia}")
    total = moments.sum()
    if np.any(2.0 * moments > total + 1e-12 * max(total, 1e-300)):
        raise ValueError(f"payload.inertia {config.inertia}: no moment may exceed the sum of the other two "
                         "(the triangle inequality of a rigid body)")


def check_obstacles(obstacles: list[ObstacleConfig]) -> None:
    """Raises ValueError naming the first obstacle entry that is not a shape in the world."""
    names = set()
    for i, obstacle in enumerate(obstacles):
        where = f"obstacles[{i}]"
        if not obstacle.name:
            raise ValueError(f"{where}.name: every obstacle needs a name")
        if obstacle.name in names:
            raise ValueError(f"{where}.name: '{obstacle.name}' names two obstacles")
        names.add(obstacle.name)
        if obstacle.shape not in SHAPES:
            raise ValueError(f"{where}.shape: must be one of {', '.join(SHAPES)}, got '{obstacle.shape}'")
        count = SHAPES[obstacle.shape]
        if len(obstacle.size) != count or not all(np.isfinite(obstacle.size)) or min(obstacle.size) <= 0:
            meaning = {"box": "[x, y, z] lengths", "sphere": "[radius]", "cylinder": "[radius, length]"}
            raise ValueError(f"{where}.size: a {obstacle.shape} needs {count} positive numbers "
                             f"({meaning[obstacle.shape]}, m), got {obstacle.size}")
        for key, value in (("position", obstacle.position), ("rpy_deg", obstacle.rpy_deg)):
            if len(value) != 3 or not all(np.isfinite(value)):
                raise ValueError(f"{where}.{key}: needs 3 finite numbers, got {value}")


def check_actuator_gains(gains: dict[str, list[float]], joint_names: list[str]) -> None:
    """Raises ValueError naming an entry of robot.actuator_gains that is no planned joint's, or
    not [p, d] with p > 0 and d ≥ 0."""
    for name, pair in gains.items():
        if name not in joint_names:
            raise ValueError(f"robot.actuator_gains.{name}: not a wheel or arm joint of the robot "
                             f"({', '.join(joint_names)})")
        if len(pair) != 2 or not all(math.isfinite(g) and g >= 0 for g in pair) or pair[0] == 0:
            raise ValueError(f"robot.actuator_gains.{name}: needs [p, d] with p > 0 and d ≥ 0, got {pair}")


def check_obstacle_avoidance_config(config: ObstacleAvoidanceConfig, braking_time: float) -> None:
    """Raises ValueError naming a field of `config` out of range, or a gain above what the brake of
    time constant `braking_time` (s) honours."""
    d_i, d_s = config.influence_distance, config.safety_distance
    if not (np.isfinite(d_s) and d_s >= 0):
        raise ValueError(f"controller.obstacles.safety_distance must be finite and ≥ 0 (m), got {d_s}")
    if not (np.isfinite(d_i) and d_i > d_s):
        raise ValueError(f"controller.obstacles.influence_distance must be finite and above the safety "
                         f"distance ({d_s} m), got {d_i}")
    if not (isinstance(config.max_pairs, int) and config.max_pairs >= 0):
        raise ValueError(f"controller.obstacles.max_pairs must be a whole number ≥ 0, got {config.max_pairs}")
    largest = (d_i - d_s) / braking_time
    if not (np.isfinite(config.gain) and config.gain >= 0):
        raise ValueError(f"controller.obstacles.gain must be finite and ≥ 0 (m/s; 0 takes (d_i − d_s)/T_b), "
                         f"got {config.gain}")
    if config.gain > largest * (1 + 1e-12):
        raise ValueError(
            f"controller.obstacles.gain {config.gain} m/s is above (d_i − d_s)/T_b = {largest:.6g} m/s: the brake "
            "that backs every command could then not keep the safety distance; raise influence_distance instead")


def check_scenario_values(scenario):
    """Raises ScenarioError or ValueError for a value of `scenario` that cannot be simulated,
    of those that need no robot model: the log period, the simulation section (against the
    control period), the sizes of the base position, external force and arm angles, the path,
    the monitor, the payload and the obstacles. `resolve` then checks the rest against the
    model.

    Args:
        scenario: the Scenario.

    Raises:
        ScenarioError: or ValueError, naming the field at fault.
    """
    _require(scenario.log_period > 0, "log_period", f"must be positive, got {scenario.log_period}")
    try:
        check_simulation_config(scenario.simulation, scenario.controller.period)
    except ValueError as error:
        raise ScenarioError(str(error)) from None
    _require_size(scenario.initial_base_position, 2, "initial_base_position", "(x_t, y_t) in metres")
    _require_size(scenario.external_force, 3, "external_force", "(f_x, f_y, f_z) in newtons, world frame")
    arm = len(scenario.robot.arm_joints)
    _require_size(scenario.initial_arm_deg, arm, "initial_arm_deg",
                  f"one angle per arm joint ({', '.join(scenario.robot.arm_joints)})")
    check_path_config(scenario.path)
    check_monitor_config(scenario.monitor)
    check_robot_values(scenario)
    check_lcm_buses(scenario.lcm_buses)
    check_wire_config(scenario.wire, scenario.lcm_buses)


def check_robot_values(scenario) -> None:
    """Raises ValueError or ScenarioError for a value of the robot's that needs no model: the
    payload, the obstacles, a joint both planned and held.

    Args:
        scenario: the Scenario.

    Raises:
        ValueError: or ScenarioError, naming the field at fault.
    """
    planned = set(scenario.robot.wheel_joints) | set(scenario.robot.arm_joints)
    for name in scenario.robot.held_joints:
        if name in planned:
            raise ScenarioError(f"robot.held_joints.{name}: also a wheel or arm joint; a joint is planned or held, "
                                "not both")
    check_payload_config(scenario.payload)
    check_obstacles(scenario.obstacles)


def check_against_model(scenario, robot):
    """Raises ScenarioError where the scenario and its loaded robot model disagree."""
    q0 = scenario.initial_configuration(robot)
    lower, upper = robot.arm_position_limits()
    for joint, value, low, high, scale in zip(robot.arm_joints, q0[3:], lower, upper, robot.arm_scenario_scale):
        if not low <= value <= high:
            unit = "°" if scale != 1.0 else " m"
            raise ScenarioError(
                f"initial_arm_deg: joint '{joint.name()}' starts at {value / scale:.6g}{unit}, outside its "
                f"limits [{low / scale:.6g}{unit}, {high / scale:.6g}{unit}]")


def _require(condition, name, message):
    if not condition:
        raise ScenarioError(f"{name}: {message}")


def _require_size(values, size, name, meaning):
    if len(values) != size:
        raise ScenarioError(f"{name}: needs {size} entries ({meaning}), got {len(values)}")


LOAD_SHARING = ("free", "stiff")  # as stc_drake.planning.ground_forces.LOAD_SHARING
MAX_FRICTION = 2.0  # the largest Coulomb coefficient a scenario may declare (rubber on dry concrete is ≈ 1)


def check_controller_config(config: ControllerConfig, reduced_velocity_count: int) -> None:
    """Raises ValueError naming the first field of `config` out of range, for a robot of
    `reduced_velocity_count` wheels and arm joints."""
    nv = reduced_velocity_count
    if not (np.isfinite(config.period) and config.period > 0):
        raise ValueError(f"controller.period must be positive and finite, got {config.period}")
    if not (np.isfinite(config.stability_weight) and config.stability_weight >= 0):
        raise ValueError(
            f"controller.stability_weight must be finite and ≥ 0, got {config.stability_weight}")
    if config.smoothness_weight is not None and not (np.isfinite(config.smoothness_weight)
                                                     and config.smoothness_weight >= 0):
        raise ValueError(f"controller.smoothness_weight must be finite and ≥ 0 (or null), "
                         f"got {config.smoothness_weight}")
    if not (np.isfinite(config.position_gain) and config.position_gain >= 0):
        raise ValueError(f"controller.position_gain must be finite and ≥ 0, got {config.position_gain}")
    alpha = np.asarray(config.acceleration_scale or [1.0] * nv, dtype=float)
    if alpha.shape != (nv,):
        raise ValueError(f"controller.acceleration_scale needs {nv} entries (one per wheel and "
                         f"arm joint), got {len(config.acceleration_scale)}")
    if not np.all((alpha > 0) & (alpha <= 1)):
        raise ValueError(f"controller.acceleration_scale entries must lie in (0, 1], got {alpha.tolist()}")
    if not (np.isfinite(config.zmp_margin) and config.zmp_margin >= 0):
        raise ValueError(f"controller.zmp_margin must be finite and ≥ 0 (m), got {config.zmp_margin}")
    if not (np.isfinite(config.static_margin) and config.static_margin >= config.zmp_margin):
        raise ValueError(f"controller.static_margin must be finite and at least controller.zmp_margin "
                         f"({config.zmp_margin} m), got {config.static_margin}")
    if not (np.isfinite(config.braking_time) and config.braking_time >= 0):
        raise ValueError(f"controller.braking_time must be finite and ≥ 0 (s; 0 picks it from the "
                         f"joint limits), got {config.braking_time}")
    friction = config.traction.friction
    if not (np.isfinite(friction) and 0 < friction <= MAX_FRICTION):
        raise ValueError(f"controller.traction.friction must lie in (0, {MAX_FRICTION:g}] (the Coulomb "
                         f"coefficient μ between wheel and ground), got {friction}")
    for name in ("payload_mass", "centre_of_mass", "mass_scale", "push_force", "joint_angle_deg", "joint_position"):
        value = getattr(config.uncertainty, name)
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"controller.uncertainty.{name} must be finite and ≥ 0 (a bound on the error), "
                             f"got {value}")
    if config.uncertainty.mass_scale >= 1:
        raise ValueError(f"controller.uncertainty.mass_scale must be below 1 (a fraction of every mass), "
                         f"got {config.uncertainty.mass_scale}")
    impulse = config.uncertainty.push
    for name in ("force", "duration"):
        value = getattr(impulse, name)
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"controller.uncertainty.push.{name} must be finite and ≥ 0 (a bound on the push), "
                             f"got {value}")
    if (impulse.force > 0) != (impulse.duration > 0):
        raise ValueError("controller.uncertainty.push: a push is declared by a force and a duration, both > 0 "
                         f"(N, s), got force {impulse.force:g} and duration {impulse.duration:g}")
    check_estimator_config(config.estimator)
    check_recovery_config(config.recovery)
    if not (np.isfinite(config.torque_reserve) and 0 <= config.torque_reserve < 1):
        raise ValueError(f"controller.torque_reserve must lie in [0, 1) (a fraction of each effort limit), "
                         f"got {config.torque_reserve}")
    if config.traction.load_sharing not in LOAD_SHARING:
        raise ValueError(f"controller.traction.load_sharing must be one of {', '.join(LOAD_SHARING)}, "
                         f"got '{config.traction.load_sharing}'")
    if not (np.isfinite(config.min_support_force) and config.min_support_force >= 0):
        raise ValueError(f"controller.min_support_force must be finite and ≥ 0 (N), got {config.min_support_force}")
    if config.planner not in PLANNER_NAMES and not CUSTOM_PLANNER.match(config.planner):
        raise ValueError(f"controller.planner must be one of {', '.join(PLANNER_NAMES)} or 'module:function' for "
                         f"a planner of one's own, got '{config.planner}'")
    if config.solver not in SOLVERS:
        raise ValueError(f"controller.solver must be one of {', '.join(SOLVERS)}, got '{config.solver}'")


def check_braking_time(braking_time: float, period: float, given: bool = False) -> None:
    """Raises ValueError unless the brake's time constant `braking_time` exceeds the control
    period `period` (both s), naming the key that was set: controller.braking_time where it was
    `given`, else controller.period (the brake's time then comes from the joint limits)."""
    if braking_time > period:
        return
    if given:
        raise ValueError(f"controller.braking_time must exceed the control period ({period:g} s), "
                         f"got {braking_time:g} s")
    raise ValueError(f"controller.period must be below the brake's time constant, {braking_time:.4g} s (the "
                     f"longest any joint takes to stop from its velocity limit), got {period:g} s")


def check_duration(duration: float) -> None:
    """Raises ValueError unless the path duration (s) is positive and finite."""
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"the path duration must be positive and finite, got {duration}")


def check_path_config(config: PathConfig) -> None:
    """Raises ValueError naming the first field of `config` that is no path."""
    if not (np.isfinite(config.duration) and config.duration > 0):
        raise ValueError(f"path.duration must be positive and finite, got {config.duration}")
    displacement = np.asarray(config.displacement, dtype=float)
    if displacement.shape != (3,) or not np.all(np.isfinite(displacement)):
        raise ValueError(f"path.displacement must be 3 finite numbers (m, world frame), got {config.displacement}")
    if not np.isfinite(config.lift):
        raise ValueError(f"path.lift must be finite, got {config.lift}")
    for k, row in enumerate(config.waypoints):
        if len(row) != 4 or not np.all(np.isfinite(np.asarray(row, dtype=float))):
            raise ValueError(f"path.waypoints[{k}] must be 4 finite numbers [t, dx, dy, dz] (s, m), got {row}")
    times = [row[0] for row in config.waypoints]
    if times and not (times[0] > 0 and np.all(np.diff(times) > 0) and times[-1] <= config.duration):
        raise ValueError(f"path.waypoints: their times must increase from above 0 to at most path.duration = "
                         f"{config.duration:g} s, got {times}")


def check_monitor_config(config: MonitorConfig) -> None:
    """Raises ValueError unless the monitor's replan margin is finite."""
    if not np.isfinite(config.replan_margin):
        raise ValueError(f"monitor.replan_margin must be finite, got {config.replan_margin}")
