"""`stc-drake bench`: what one control period costs, and how it compares.

Per-period costs are measured by replaying each period of a finished run: the
controller's update and the monitor's evaluation get exactly the inputs and
state they had in the simulation, and only the call itself is timed.
"""

import math
import os
import resource
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, PlanarJoint
from pydrake.systems.analysis import Simulator

from stc_drake.config.loading import load_scenario
from stc_drake.config.robot import ObstacleConfig
from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.planning.dense_qp import FLAT_CURVATURE
from stc_drake.planning.path import end_effector_path
from stc_drake.planning.rows import Phase
from stc_drake.planning.solvers import DAQP
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.planning.workspace import MAIN
from stc_drake.robots.model_files import add_scenario_robot, load_robot
from stc_drake.robots.synthetic import regular_support_polygon, synthetic_initial_arm_deg, synthetic_robot_urdf
from stc_drake.simulation.contact_robot import held_robot, replayed_robot, settle
from stc_drake.simulation.diagram import build_diagram
from stc_drake.simulation.run import collect_result

REPLAY_TOLERANCE = 1e-9  # rad/s, a replayed solve must reproduce the simulation's command


def percentiles(runs):
    """Median and 95th percentile (µs) of each run's samples, each the median over the runs;
    and the median and 95th percentile of each sample's least over the runs.

    This machine's speed drifts from run to run, so each run is summarised on
    its own and the summaries are combined. A sample's least over runs that replay the
    same periods is its cost with the least of the machine's interruptions in it (a
    period's replays differ by 1.6 times at the median on a busy virtual machine).
    """
    least = np.min(np.vstack(runs), axis=0)
    return {"median_us": float(np.median([np.median(samples) for samples in runs])),
            "p95_us": float(np.median([np.percentile(samples, 95) for samples in runs])),
            "least_median_us": float(np.median(least)), "least_p95_us": float(np.percentile(least, 95))}


def controller_update_times(diagram, result, statuses=None):
    """µs per controller update, replaying every period of `result`; with a list `statuses`,
    each period's ControllerStatus is appended to it."""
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
        update = controller.EvalUniquePeriodicDiscreteUpdate(context)
        times.append(time.perf_counter() - start)
        replayed = controller.update_of(update)
        command = replayed.command
        if statuses is not None:
            statuses.append(replayed.status)
        if not np.allclose(command, result.velocity_command[k + 1], rtol=0, atol=REPLAY_TOLERANCE):
            raise RuntimeError(f"replaying period {k} gave another command than the simulation")
    return 1e6 * np.array(times)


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


def simulation_times(diagram, runs):
    """Wall time (s) of each of `runs` simulations of the diagram, construction excluded."""
    walls = []
    for _ in range(runs):
        start = time.perf_counter()
        simulator = Simulator(diagram)
        simulator.AdvanceTo(diagram.scenario.end_time)
        walls.append(time.perf_counter() - start)
    return np.array(walls), collect_result(diagram, simulator.get_context())


def construction_times(scenario, runs):
    walls = []
    for _ in range(runs):
        start = time.perf_counter()
        build_diagram(scenario)
        walls.append(time.perf_counter() - start)
    return np.array(walls)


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


def peak_memory_mb():
    """Peak resident memory of this process so far (MB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def held_plant_times(scenario, runs):
    """Wall time (s) of each of `runs` simulations, as long as the scenario's, of its contact
    plant alone: the robot settled at its initial pose (where the contact run starts) with
    every joint held by its PD, no planner."""
    model = load_robot(scenario)
    settled = settle(scenario, model)
    walls = []
    for _ in range(runs):
        diagram, context, robot = held_robot(scenario, model)
        robot.plant.SetPositions(robot.plant.GetMyMutableContextFromRoot(context), settled.positions)
        start = time.perf_counter()
        Simulator(diagram, context).AdvanceTo(scenario.end_time)
        walls.append(time.perf_counter() - start)
    return np.array(walls)


def replayed_robot_times(scenario, result, runs):
    """Wall time (s) of each of `runs` simulations of the contact robot of `scenario` driven
    by the planner's outputs of its contact run `result` (logged every control period), no
    planner: the same motion, at the cost of the robot alone (`replayed_robot`)."""
    model = load_robot(scenario)
    walls = []
    for _ in range(runs):
        diagram, context, _ = replayed_robot(scenario, model, result.t, result.velocity_command, result.acceleration)
        start = time.perf_counter()
        Simulator(diagram, context).AdvanceTo(scenario.end_time)
        walls.append(time.perf_counter() - start)
    return np.array(walls)


def contact_figures(scenario, runs):
    """Wall time and real-time factor of the scenario run in contact mode, and what the planner
    adds to the wall time of the same contact plant with its joints held, and to that of the
    contact robot replaying the run's motion without a planner, as a dict."""
    contact = replace(scenario, simulation=replace(scenario.simulation, mode="contact"),
                      log_period=scenario.controller.period)
    diagram = build_diagram(contact)
    walls, result = simulation_times(diagram, runs)
    held = held_plant_times(contact, runs)
    replayed = replayed_robot_times(contact, result, runs)
    wall = float(np.median(walls))
    return {"time_step_s": contact.simulation.time_step, "simulated_s": contact.end_time,
            "wall_s": wall, "real_time_factor": float(contact.end_time / wall),
            "held_wall_s": float(np.median(held)),
            "planner_share": float(wall / np.median(held) - 1.0),
            "replayed_wall_s": float(np.median(replayed)),
            "planner_share_of_motion": float(wall / np.median(replayed) - 1.0),
            "tipped": bool(result.tipped)}


def benchmark_scenario(scenario, runs):
    """The figures of one scenario, as a dict. The replays need a sample at every control
    period, so the timed runs log at the control period whatever `scenario.log_period` says.
    The compiled calls alone are timed where `compiled_calls_timeable` (else left out)."""
    construction = construction_times(scenario, runs)
    scenario = replace(scenario, log_period=scenario.controller.period)
    diagram = build_diagram(scenario)
    walls, result = simulation_times(diagram, runs)
    controller, monitor, diff_ik, compiled, statuses = [], [], [], [], []
    timeable = compiled_calls_timeable(scenario)
    for run in range(runs):  # interleaved, so that a slow spell of the machine hits all four
        controller.append(controller_update_times(diagram, result, statuses if run == 0 else None))
        monitor.append(monitor_update_times(diagram, result))
        diff_ik.append(differential_ik_times(scenario, result))
        if timeable:
            compiled.append(compiled_call_times(diagram, result))
    duration = scenario.path.duration
    ratios = [np.median(c) / np.median(d) for c, d in zip(controller, diff_ik)]
    costs = {"controller": percentiles(controller), "monitor": percentiles(monitor),
             "differential_ik": percentiles(diff_ik)}
    least_ik = costs["differential_ik"]["least_median_us"]
    compiled_figures = {}
    if compiled:
        compiled_costs = percentiles(compiled)
        compiled_figures = {"compiled_calls": compiled_costs,
                            "least_compiled_calls_over_differential_ik": compiled_costs["least_median_us"] / least_ik}
    return {
        **costs,
        **compiled_figures,
        "controller_over_differential_ik": float(np.median(ratios)),
        "least_controller_over_differential_ik": costs["controller"]["least_median_us"] / least_ik,
        "least_monitor_over_differential_ik": costs["monitor"]["least_median_us"] / least_ik,
        "controller_by_status": status_costs(controller, statuses),
        "simulation_wall_s": float(np.median(walls)),
        "real_time_factor": float(duration / np.median(walls)),
        "construction_s": float(np.median(construction)),
        "control_periods": int(result.t.size),
        "periods_not_ok": int(np.sum(result.periods_by_status[1:])),
        "contact": contact_figures(scenario, runs),
    }


def status_costs(runs, statuses):
    """The median controller update (µs) of each ControllerStatus the periods ended in, over
    the runs (each run's samples in the order of `statuses`), by status name."""
    statuses = np.array([int(status) for status in statuses])
    return {ControllerStatus(code).name: float(np.median([np.median(samples[statuses == code]) for samples in runs]))
            for code in np.unique(statuses)}


def least_status_costs(runs, statuses):
    """The median over each ControllerStatus's periods of each period's least over the runs
    (µs), by status name: a slow spell of the machine in one run then lands on no status."""
    return status_costs([np.min(np.vstack(runs), axis=0)], statuses)


def over_ok(costs):
    """Each status's cost over the OK periods' (none without OK periods)."""
    return {status: cost / costs["OK"] for status, cost in costs.items()} if "OK" in costs else {}


def scaling_rows(base_scenario, vertex_counts, arm_joint_counts, runs=3, duration=2.0):
    """Per-period controller and monitor cost for other polygons and arms."""
    short = replace(base_scenario, log_period=base_scenario.controller.period, path=replace(
        base_scenario.path, duration=duration,
        displacement=list(np.asarray(base_scenario.path.displacement) * duration / base_scenario.path.duration),
        lift=base_scenario.path.lift * duration / base_scenario.path.duration))
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        cases = [(n, 3) for n in vertex_counts] + [(3, n) for n in arm_joint_counts if n != 3]
        for vertices, joints in cases:
            model = Path(folder) / f"arm_{joints}.urdf"
            model.write_text(synthetic_robot_urdf(joints))
            robot = replace(short.robot, arm_joints=[f"arm_joint_{i + 1}" for i in range(joints)],
                            support_polygon=regular_support_polygon(vertices))
            scenario = replace(
                short, model_url=str(model), robot=robot, initial_arm_deg=synthetic_initial_arm_deg(joints))
            diagram = build_diagram(scenario)
            _, result = simulation_times(diagram, 1)
            rows.append({
                "polygon_vertices": vertices, "arm_joints": joints,
                "controller": percentiles([controller_update_times(diagram, result) for _ in range(runs)]),
                "monitor": percentiles([monitor_update_times(diagram, result) for _ in range(runs)]),
                "periods_not_ok": int(np.sum(result.periods_by_status[1:])),
            })
    return rows


OBSTACLE_COUNTS = (0, 1, 10)
POST_RING_RADIUS = 0.85  # m, from the middle of the base's way: within the influence distance, clear of the path


def obstacle_course(count):
    """obstacle_course:around with `count` obstacles: none, its crate, or the crate and posts
    in a ring round the base's way, all within reach of the dampers."""
    scenario = load_scenario("obstacle_course:around")
    crate = scenario.obstacles[0]
    middle = np.array([0.25, -0.12])
    posts = [ObstacleConfig(name=f"post{i}", shape="cylinder", size=[0.04, 0.6],
                            position=[*(middle + POST_RING_RADIUS * np.array([np.cos(a), np.sin(a)])), 0.3])
             for i, a in enumerate(np.linspace(0.0, 2.0 * np.pi, max(count - 1, 0), endpoint=False) + 0.3)]
    scenario.obstacles = [] if count == 0 else [crate] + posts
    return scenario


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


def obstacle_rows(runs=3):
    """The controller's cost per period on the obstacle course with 0, 1 and 10 obstacles."""
    entries = []
    for count in OBSTACLE_COUNTS:
        diagram = build_diagram(obstacle_course(count))
        samples = [timed_solves(diagram) for _ in range(runs)]
        entries.append({"obstacles": count, "controller": percentiles([times for times, _, _ in samples]),
                        "mean_pairs": samples[0][1]})
    return entries


STATUS_SCENARIOS = ("obstacle_course:into", "tiago_fast_reach_payload")  # periods of every status but the last


def status_rows(runs=3):
    """The controller's median cost per period of each ControllerStatus, on scenarios whose
    periods do not all end OK, with each status's count and its cost over an OK period's."""
    entries = []
    for name in STATUS_SCENARIOS:
        diagram = build_diagram(load_scenario(name))
        samples = [timed_solves(diagram) for _ in range(runs)]
        statuses = samples[0][2]
        costs = status_costs([times for times, _, _ in samples], statuses)
        least = least_status_costs([times for times, _, _ in samples], statuses)
        counts = {ControllerStatus(code).name: int(n) for code, n in zip(*np.unique(
            [int(status) for status in statuses], return_counts=True))}
        entries.append({"scenario": name, "median_us": costs, "periods": counts, "over_ok": over_ok(costs),
                        "least_median_us": least, "least_over_ok": over_ok(least)})
    return entries


SWEEP_RUNS = 100


def sweep_throughput(count=SWEEP_RUNS, worker_counts=(1, 2)):
    """Runs per second of a sweep of `count` paper-like kinematic runs (simulation 2 at other
    start headings) on local Dask clusters of each worker count, cluster start excluded, and of
    the same runs in a plain loop; with the engine's overhead per run at one worker."""
    from dask.distributed import Client, LocalCluster

    from stc_drake.simulation.run import simulate
    from stc_drake.tools.sweep import run_sweep
    from stc_drake.tools.sweep_spec import expand, parse_spec

    spec = parse_spec({"scenario": "paper_sim2", "parameters": [
        {"key": "initial_heading_deg", "linspace": [0.0, 360.0 * (count - 1) / count, count]}]})
    start = time.perf_counter()
    for run in expand(spec):
        simulate(run.scenario)
    loop = time.perf_counter() - start
    figures = {"runs": count, "loop_runs_per_s": count / loop}
    for workers in worker_counts:
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, \
                Client(cluster) as client, tempfile.TemporaryDirectory() as folder, open(os.devnull, "w") as quiet:
            client.submit(sum, [0]).result()  # the workers are up
            start = time.perf_counter()
            report = run_sweep(spec, Path(folder), client=client, stream=quiet)
            wall = time.perf_counter() - start
        if report.failed:
            raise RuntimeError(f"{report.failed} of the benchmark's sweep runs failed")
        figures[f"workers_{workers}_runs_per_s"] = count / wall
        if workers == 1:
            figures["overhead_per_run_ms"] = 1e3 * (wall - loop) / count
    if {1, 2} <= set(worker_counts):
        figures["speed_up_2_workers"] = figures["workers_2_runs_per_s"] / figures["workers_1_runs_per_s"]
    return figures


def machine_description():
    import os
    import platform
    from importlib.metadata import version

    cpu = "unknown processor"
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, Drake {version('drake')}"


def format_report(figures):
    lines = [f"{'':34}" + "".join(f"{name:>14}" for name in figures["scenarios"])]

    def row(label, pick, fmt):
        lines.append(f"{label:34}" + "".join(f"{fmt.format(pick(v)) if pick(v) is not None else '—':>14}"
                                             for v in figures["scenarios"].values()))
    row("controller update median (µs)", lambda v: v["controller"]["median_us"], "{:.0f}")
    row("controller update p95 (µs)", lambda v: v["controller"]["p95_us"], "{:.0f}")
    row("monitor update median (µs)", lambda v: v["monitor"]["median_us"], "{:.0f}")
    row("monitor update p95 (µs)", lambda v: v["monitor"]["p95_us"], "{:.0f}")
    row("Drake diff IK median (µs)", lambda v: v["differential_ik"]["median_us"], "{:.0f}")
    row("controller / diff IK", lambda v: v["controller_over_differential_ik"], "{:.2f}")
    row("  each period's least of the runs", lambda v: v["least_controller_over_differential_ik"], "{:.2f}")
    row("monitor / diff IK, least of runs", lambda v: v["least_monitor_over_differential_ik"], "{:.2f}")
    row("compiled calls alone, least (µs)", lambda v: v.get("compiled_calls", {}).get("least_median_us"), "{:.0f}")
    row("  over diff IK, least of runs", lambda v: v.get("least_compiled_calls_over_differential_ik"), "{:.2f}")
    row("simulation wall time (s)", lambda v: v["simulation_wall_s"], "{:.3f}")
    row("real-time factor", lambda v: v["real_time_factor"], "{:.0f}")
    row("diagram construction (s)", lambda v: v["construction_s"], "{:.3f}")
    row("contact run wall time (s)", lambda v: v["contact"]["wall_s"], "{:.3f}")
    row("contact run real-time factor", lambda v: v["contact"]["real_time_factor"], "{:.1f}")
    row("held contact plant wall time (s)", lambda v: v["contact"]["held_wall_s"], "{:.3f}")
    row("planner's share of contact wall", lambda v: v["contact"]["planner_share"], "{:.0%}")
    row("replayed-motion robot wall (s)", lambda v: v["contact"]["replayed_wall_s"], "{:.3f}")
    row("planner over the replayed motion", lambda v: v["contact"]["planner_share_of_motion"], "{:.0%}")
    lines.append(f"{'peak memory (MB)':34}{figures['peak_memory_mb']:>14.0f}")
    for entry in figures.get("scaling", []):
        if entry is figures["scaling"][0]:
            lines += ["", f"{'vertices':>8} {'arm joints':>10} {'controller median/p95 (µs)':>28} "
                          f"{'monitor median/p95 (µs)':>25} {'not ok':>7}"]
        c, m = entry["controller"], entry["monitor"]
        lines.append(f"{entry['polygon_vertices']:>8} {entry['arm_joints']:>10} "
                     f"{c['median_us']:>18.0f} / {c['p95_us']:<7.0f} {m['median_us']:>15.0f} / {m['p95_us']:<7.0f}"
                     f"{entry['periods_not_ok']:>7}")
    for entry in figures.get("obstacles", []):
        if entry is figures["obstacles"][0]:
            lines += ["", f"{'obstacles':>9} {'pairs constrained':>18} {'controller median/p95 (µs)':>28}"]
        c = entry["controller"]
        lines.append(f"{entry['obstacles']:>9} {entry['mean_pairs']:>18.1f} "
                     f"{c['median_us']:>18.0f} / {c['p95_us']:<7.0f}")
    for entry in figures.get("statuses", []):
        if entry is figures["statuses"][0]:
            lines += ["", f"{'scenario':>26} {'status':>20} {'periods':>8} {'median (µs)':>12} {'over OK':>8}"
                          f" {'least (µs)':>11} {'over OK':>8}"]
        for status, cost in entry["median_us"].items():
            over, least_over = entry["over_ok"].get(status), entry["least_over_ok"].get(status)
            lines.append(f"{entry['scenario']:>26} {status:>20} {entry['periods'][status]:>8} {cost:>12.0f} "
                         + ("" if over is None else f"{over:>8.2f}").rjust(8)
                         + f" {entry['least_median_us'][status]:>11.0f} "
                         + ("" if least_over is None else f"{least_over:>8.2f}"))
    sweep = figures.get("sweep")
    if sweep:
        lines += ["", f"sweep of {sweep['runs']} kinematic runs: plain loop {sweep['loop_runs_per_s']:.2f} runs/s; "
                      + ", ".join(f"{key.split('_')[1]} worker(s) {value:.2f} runs/s" for key, value in sweep.items()
                                  if key.startswith("workers_"))
                      + (f"; speed-up at 2 workers {sweep['speed_up_2_workers']:.2f}×" if "speed_up_2_workers" in sweep
                         else "")
                      + f"; engine overhead {sweep['overhead_per_run_ms']:.0f} ms a run"]
    return "\n".join(lines)
