"""Per-period costs of a finished run, replayed: the controller's update, its compiled calls
alone, the Python-level calls it makes, the monitor's evaluation and Drake's differential IK on
the same task.

Each replay gives a period exactly the inputs and state it had in the simulation, and only the
call itself is timed (`stc-drake bench`, `stc_drake.tools.bench`).
"""

import cProfile
import math
import time

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, PlanarJoint
from pydrake.systems.analysis import Simulator

from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.planning.dense_qp import FLAT_CURVATURE
from stc_drake.planning.path import end_effector_path
from stc_drake.planning.rows import Phase
from stc_drake.planning.solvers import DAQP
from stc_drake.planning.workspace import MAIN
from stc_drake.robots.model_files import add_scenario_robot, load_robot
from stc_drake.simulation.run import collect_result

REPLAY_TOLERANCE = 1e-9  # rad/s, a replayed solve must reproduce the simulation's command


def simulation_times(diagram, runs):
    """Wall time (s) of each of `runs` simulations of the diagram, construction excluded."""
    walls = []
    for _ in range(runs):
        start = time.perf_counter()
        simulator = Simulator(diagram)
        simulator.AdvanceTo(diagram.scenario.end_time)
        walls.append(time.perf_counter() - start)
    return np.array(walls), collect_result(diagram, simulator.get_context())


def controller_update_times(diagram, result, statuses=None, profiler=None):
    """µs per controller update, replaying every period of `result`; with a list `statuses`,
    each period's ControllerStatus is appended to it; with a cProfile `profiler`, it profiles
    the updates alone."""
    controller = diagram.controller
    path = end_effector_path(diagram.scenario.path, result.end_effector_desired_position[0])
    context = controller.CreateDefaultContext()
    times = []
    for k in range(result.t.size - 1):
        t = result.t[k]
        context.SetTime(t)
        controller.get_configuration_input_port().FixValue(context, result.configuration[k])
        controller.get_end_effector_desired_position_input_port().FixValue(
            context, result.end_effector_desired_position[k])
        controller.get_end_effector_desired_velocity_input_port().FixValue(context, path.velocity(t))
        controller.set_previous_command(context, result.velocity_command[k])
        start = time.perf_counter()
        if profiler is not None:
            profiler.enable()
        update = controller.EvalUniquePeriodicDiscreteUpdate(context)
        if profiler is not None:
            profiler.disable()
        times.append(time.perf_counter() - start)
        replayed = controller.update_of(update)
        command = replayed.command
        if statuses is not None:
            statuses.append(replayed.status)
        if not np.allclose(command, result.velocity_command[k + 1], rtol=0, atol=REPLAY_TOLERANCE):
            raise RuntimeError(f"replaying period {k} gave another command than the simulation")
    return 1e6 * np.array(times)


def python_calls_per_period(diagram, result) -> float:
    """The Python-level calls (functions, and the C functions and methods they call by name, as
    cProfile counts them) of a controller update, per period of `result` replayed."""
    profiler = cProfile.Profile()
    controller_update_times(diagram, result, profiler=profiler)
    periods = result.t.size - 1
    # The profiler's own entries, one per function: pstats would merge the functions that share a
    # file, line and name (the lambdas and methods that dataclasses and namedtuples make) and keep
    # one's count.
    calls = sum(entry.callcount for entry in profiler.getstats())
    return (calls - periods) / periods  # less the profiler's `disable`, once a period


def compiled_calls_timeable(scenario):
    """Whether `compiled_call_times` can time the scenario's periods: no obstacles, no external
    force on the end effector, and DAQP as the controller's solver."""
    return not scenario.obstacles and not np.any(scenario.external_force) and scenario.controller.solver == DAQP


def compiled_call_times(diagram, result):
    """µs per period of the compiled work in the controller's update, at the state of every
    period of `result` but the last: the linearisation's own Drake calls (`Linearising.plant_terms`:
    the plant's state, inverse dynamics, mass matrix, gravity forces, centre-of-mass and
    end-effector Jacobians, the end effector's pose, the velocity products' rate on the robot's
    copies, else call by call) and DAQP's solve of the period's main program, from the last
    period's active set as the controller's own (`DaqpModel.daqp_solve`). Each period's inputs
    are laid out before the clock starts, so that no Python of the planner's runs in between:
    what an OK period would cost were its glue free.

    Raises:
        ValueError: If the scenario has obstacles or an external force on the end effector
            (their calls are not among these), or its controller does not solve with DAQP.
    """
    controller = diagram.controller
    qp = controller.qp
    scenario = diagram.scenario
    if not compiled_calls_timeable(scenario):
        raise ValueError("compiled_call_times: times the calls of a scenario without obstacles or an external force, "
                         f"solved with {DAQP!r}; this one has {len(scenario.obstacles)} obstacle(s), external force "
                         f"{list(scenario.external_force)} and solver {scenario.controller.solver!r}")
    path = end_effector_path(scenario.path, result.end_effector_desired_position[0])
    workspace, linearise = qp.new_workspace(), qp.linearise
    gain = scenario.controller.position_gain
    times = []
    for k in range(result.t.size - 1):
        t, q, previous = result.t[k], result.configuration[k], result.velocity_command[k]
        inputs = linearise.plant_inputs(q, previous, copies=workspace.copies_context is not None)
        lin = qp.linearisation(q, previous, workspace=workspace)
        task_velocity = path.velocity(t) + gain * (result.end_effector_desired_position[k] - lin.end_effector)
        lower, upper = qp.limits.command_box(q, previous)
        main = None
        if (lower <= upper).all():
            hessian, gradient = qp.nominal_cost(lin, qp.stability_weight(t, path.velocity(t)))
            main = workspace.program(MAIN, hessian, gradient, lower, upper, qp.blocks(lin, Phase.MOVING),
                                     (lin.task_jacobian, task_velocity))
            main.qp.curve_flat(FLAT_CURVATURE)
        start = time.perf_counter()
        linearise.plant_terms(workspace.plant_context, workspace.copies_context, inputs)
        if main is not None:
            main.dense.daqp_solve()
        times.append(time.perf_counter() - start)
    return 1e6 * np.array(times)


def monitor_update_times(diagram, result):
    """µs per monitor evaluation, at every logged sample of `result`."""
    monitor = diagram.monitor
    context = monitor.CreateDefaultContext()
    times = []
    for k in range(1, result.t.size):
        monitor.get_configuration_input_port().FixValue(context, result.configuration[k])
        monitor.get_velocity_input_port().FixValue(context, result.velocity_command[k])
        monitor.get_acceleration_input_port().FixValue(context, result.acceleration[k])
        start = time.perf_counter()
        monitor.reading(context)
        times.append(time.perf_counter() - start)
    return 1e6 * np.array(times)


def holonomic_surrogate(scenario):
    """The robot on a planar x-y-yaw joint instead of wheels, with the same arm and limits.

    Returns the plant, its end-effector frame and DifferentialInverseKinematicsParameters.
    """
    model = load_robot(scenario)
    robot = model.description  # the base geometry, read from the model where not given
    plant = MultibodyPlant(time_step=0.0)
    add_scenario_robot(plant, scenario)  # held joints welded, the payload on
    ground = plant.AddFrame(FixedOffsetFrame(
        "trunk_height", plant.world_frame(), RigidTransform([0, 0, -robot.support_polygon[0][2]])))
    plant.AddJoint(PlanarJoint("planar_base", ground, plant.GetFrameByName(robot.base_body), np.zeros(3)))
    plant.Finalize()
    r, b = robot.wheel_radius, robot.half_track
    nq = plant.num_positions()
    lower_q, upper_q = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    lower_v, upper_v = plant.GetVelocityLowerLimits(), plant.GetVelocityUpperLimits()
    lower_a, upper_a = plant.GetAccelerationLowerLimits(), plant.GetAccelerationUpperLimits()
    planned_lower, planned_upper = model.acceleration_limits()  # the scenario's where the model has none
    for joint, low, high in zip(model.arm_joints, planned_lower[WHEEL_COUNT:], planned_upper[WHEEL_COUNT:]):
        start = plant.GetJointByName(joint.name()).velocity_start()
        lower_a[start], upper_a[start] = low, high
    base = plant.GetJointByName("planar_base").velocity_start()
    wheel_speed, wheel_acceleration = model.velocity_limits()[1][0], planned_upper[0]
    # The base moves as fast as the wheels allow: forward r·ω, turning r·ω/b.
    base_speed = np.array([r * wheel_speed, r * wheel_speed, r * wheel_speed / b])
    base_acceleration = np.array([r, r, r / b]) * wheel_acceleration
    upper_v[base:base + 3], lower_v[base:base + 3] = base_speed, -base_speed
    upper_a[base:base + 3], lower_a[base:base + 3] = base_acceleration, -base_acceleration
    params = DifferentialInverseKinematicsParameters(nq, plant.num_velocities())
    params.set_time_step(scenario.controller.period)
    params.set_joint_position_limits((lower_q, upper_q))
    params.set_joint_velocity_limits((lower_v, upper_v))
    params.set_joint_acceleration_limits((lower_a, upper_a))
    params.set_end_effector_velocity_flag([False, False, False, True, True, True])
    return plant, plant.GetFrameByName(robot.end_effector_frame), params


def differential_ik_times(scenario, result):
    """µs per DoDifferentialInverseKinematics call on the holonomic surrogate, same task."""
    plant, frame, params = holonomic_surrogate(scenario)
    context = plant.CreateDefaultContext()
    q0 = scenario.initial_configuration(load_robot(scenario))
    positions = np.zeros(plant.num_positions())
    base = plant.GetJointByName("planar_base").position_start()
    positions[base:base + 3] = q0[:3]
    for name, value in zip(scenario.robot.arm_joints, q0[3:]):
        positions[plant.GetJointByName(name).position_start()] = value
    velocities = np.zeros(plant.num_velocities())
    path = end_effector_path(scenario.path, result.end_effector_desired_position[0])
    gain, dt = scenario.controller.position_gain, scenario.controller.period
    times = []
    for t in result.t[:-1]:
        start = time.perf_counter()
        plant.SetPositionsAndVelocities(context, np.concatenate([positions, velocities]))
        here = frame.CalcPoseInWorld(context).translation()
        task = np.concatenate([np.zeros(3), path.velocity(t) + gain * (path.position(t) - here)])
        answer = DoDifferentialInverseKinematics(plant, context, task, frame, params)
        times.append(time.perf_counter() - start)
        if answer.joint_velocities is not None:
            velocities = answer.joint_velocities
        positions = positions + dt * velocities
    return 1e6 * np.array(times)


def timed_solves(diagram):
    """µs per controller solve (linearisation, distance queries and QPs) during a simulation of
    `diagram`, the mean number of obstacle pairs constrained per period, and each period's
    ControllerStatus.

    The simulation stops before each control period's update; the controller's inputs are
    evaluated there, untimed, and its update of that instant is computed and timed
    (`next_update`); the simulator then makes the same update itself, so the run is the
    one `simulate` gives.
    """
    controller = diagram.controller
    simulator = Simulator(diagram)
    simulator.Initialize()
    context = controller.GetMyContextFromRoot(simulator.get_context())
    query = controller.get_geometry_query_input_port()
    period, end = controller.config.period, diagram.scenario.end_time
    times, pairs, statuses = [], [], []
    inputs = [controller.get_input_port(i) for i in range(controller.num_input_ports())]
    for k in range(int(math.floor(end / period + 1e-9)) + 1):
        simulator.AdvanceTo(k * period)
        for port in inputs:  # the diagram's upstream systems computed (and cached) outside the timing
            if port.HasValue(context):
                port.Eval(context)
        start = time.perf_counter()
        update = controller.next_update(context)
        times.append(time.perf_counter() - start)
        statuses.append(update.status)
        if query.HasValue(context):
            pairs.append(len(controller.qp.clearance.nearest_pairs(query.Eval(context))))
    simulator.AdvanceTo(end)
    return 1e6 * np.array(times), float(np.mean(pairs)) if pairs else 0.0, statuses
