"""Infeasible requests at run time: the hard constraints hold, the task gives way."""

import warnings

import numpy as np
import pytest
from pydrake.solvers import ClarabelSolver, MathematicalProgram, SolverOptions

from stc_drake.config.planner import ControllerConfig, PathConfig
from stc_drake.config.robot import RobotDescription
from stc_drake.config.scenario import Scenario
from stc_drake.errors import UnstableStartWarning
from stc_drake.planning.controller import StcQpController
from stc_drake.planning.monitor import ZmpMonitor
from stc_drake.planning.qp import CONSTRAINT_TOLERANCE, Qp
from stc_drake.planning.rows import Phase
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.robots.model_files import load_robot
from stc_drake.simulation.diagram import build_diagram
from stc_drake.simulation.run import simulate
from stc_drake.tools import cli

Q = np.array([0, 0, 0, np.radians(60), np.radians(-30), np.radians(-100)])
FAR_AWAY_POLYGON = [[0.50, -0.01, -0.1], [0.48, 0.0, -0.1], [0.50, 0.01, -0.1]]  # ZMP ~0.48 m off


def controller_context(controller, q, desired_velocity, previous):
    robot = controller.robot
    plant_context = robot.plant.CreateDefaultContext()
    robot.set_state(plant_context, q, np.zeros(robot.reduced_velocity_count))
    context = controller.CreateDefaultContext()
    controller.get_configuration_input_port().FixValue(context, q)
    controller.get_end_effector_desired_position_input_port().FixValue(context, robot.end_effector_position_at(q))
    controller.get_end_effector_desired_velocity_input_port().FixValue(context, desired_velocity)
    controller.set_previous_command(context, previous)
    return context, plant_context


def test_an_impossible_request_relaxes_the_task_not_the_limits(robot, stability_rows):
    """50 m/s is far beyond the wheels: the command comes as close as the limits allow."""
    controller = StcQpController(robot, ControllerConfig(), duration=10.0)
    previous = np.array([0.2, 0.1, 0.05, -0.03, 0.02])
    request = np.array([50.0, 0.0, 0.0])
    context, plant_context = controller_context(controller, Q, request, previous)
    update = controller.next_update(context)
    command = update.command
    assert update.status == ControllerStatus.TASK_RELAXED

    lower, upper = controller.qp.limits.command_box(Q, previous)
    assert np.all(command >= lower - CONSTRAINT_TOLERANCE) and np.all(command <= upper + CONSTRAINT_TOLERANCE)
    lin = controller.qp.linearisation(Q, previous)
    A_T, B_T = controller.qp.command_twists(lin)
    assert np.all(A_T @ command + B_T <= CONSTRAINT_TOLERANCE)
    np.testing.assert_allclose(update.predicted_stability_twists, A_T @ command + B_T)
    G, h = stability_rows(controller.qp, lin)
    assert np.all(G @ command <= h + CONSTRAINT_TOLERANCE)

    # Independently: the smallest ‖J q̇ − v‖ within the same hard constraints (with the ground's
    # and the torques' rows, over q̇ and the ground forces' free split w).
    hard = Qp(np.zeros((5, 5)), np.zeros(5), lower, upper, controller.qp.blocks(lin, Phase.MOVING))
    G_all, h_all = hard.rows
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(hard.size)
    qdot = x[:5]
    J = lin.task_jacobian
    prog.AddQuadraticCost(2 * J.T @ J, -2 * J.T @ request, qdot, is_convex=True)
    prog.AddBoundingBoxConstraint(lower, upper, qdot)
    prog.AddLinearConstraint(G_all, np.full(h_all.size, -np.inf), h_all, x)
    options = SolverOptions()
    for name in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
        options.SetOption(ClarabelSolver.id(), name, 1e-12)
    best = ClarabelSolver().Solve(prog, None, options)
    assert best.is_success()
    best_residual = np.linalg.norm(J @ best.GetSolution(qdot) - request)
    # The effort term (weight 1e-3 /kg) may cost at most a sliver of tracking.
    assert np.linalg.norm(J @ command - request) == pytest.approx(best_residual, rel=1e-4)


def test_no_braking_command_within_the_hard_constraints_is_a_least_tipping_stop(least_tipping_reference):
    """The ZMP half a metre outside the polygon: no command makes ū ≤ 0; the robot brakes with
    the smallest largest twist, which Clarabel confirms on the same problem."""
    robot = load_robot(Scenario(robot=RobotDescription(support_polygon=FAR_AWAY_POLYGON)))
    controller = StcQpController(robot, ControllerConfig(), duration=10.0)
    previous = np.array([1.0, -0.05, 0.5, -0.3, 0.01])
    context, plant_context = controller_context(controller, Q, np.zeros(3), previous)
    update = controller.next_update(context)
    assert update.status == ControllerStatus.LEAST_TIPPING_STOP
    command = update.command
    lower, upper = controller.qp.limits.braking_box(previous)
    assert np.all(command >= lower - CONSTRAINT_TOLERANCE) and np.all(command <= upper + CONSTRAINT_TOLERANCE)
    assert np.all(np.abs(command) <= np.abs(previous) + CONSTRAINT_TOLERANCE)  # braking, never speeding up
    np.testing.assert_allclose(update.acceleration, (command - previous) / 0.02)

    lin = controller.qp.linearisation(Q, previous)
    best, largest_twist = least_tipping_reference(controller, lin, lower, upper)
    assert best > 0  # no braking command keeps the ZMP inside
    assert largest_twist(command) == pytest.approx(best, abs=1e-3)  # N·m; the effort term costs a sliver


@pytest.mark.parametrize("status, margin_threshold, replan", [
    (ControllerStatus.OK, 0.01, 0.0),
    (ControllerStatus.TASK_RELAXED, 0.01, 1.0),
    (ControllerStatus.SAFE_STOP, 0.01, 1.0),
    (ControllerStatus.OK, 0.05, 1.0),  # the margin at this pose is about 18 mm
])
def test_replan_rises_when_the_controller_struggles_or_the_margin_is_small(robot, status, margin_threshold, replan):
    from stc_drake.config.planner import MonitorConfig
    monitor = ZmpMonitor(robot, MonitorConfig(replan_margin=margin_threshold))
    context = monitor.CreateDefaultContext()
    monitor.get_configuration_input_port().FixValue(context, Q)
    monitor.get_velocity_input_port().FixValue(context, np.zeros(5))
    monitor.get_acceleration_input_port().FixValue(context, np.zeros(5))
    monitor.get_controller_status_input_port().FixValue(context, [float(status)])
    assert monitor.get_margin_output_port().Eval(context)[0] == pytest.approx(0.0183, abs=5e-4)
    assert monitor.get_replan_output_port().Eval(context)[0] == replan


@pytest.mark.slow
def test_an_unstable_start_is_reported(tmp_path, capsys):
    scenario = Scenario(robot=RobotDescription(support_polygon=FAR_AWAY_POLYGON),
                        path=PathConfig(duration=0.2, displacement=[0.01, 0, 0], lift=0))
    with pytest.warns(UnstableStartWarning, match="outside the support polygon"):
        diagram = build_diagram(scenario)
    assert diagram.initial_margin < 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableStartWarning)
        result = simulate(scenario)
    assert np.min(np.linalg.norm(result.zmp - np.array(FAR_AWAY_POLYGON)[1, :2], axis=1)) > 0.4
    assert np.all(result.status[1:] == ControllerStatus.LEAST_TIPPING_STOP)
    assert np.all(result.replan == 1)
    assert np.all(result.velocity_command == 0)  # at rest, and held there

    path = tmp_path / "unstable.yaml"
    path.write_text("robot: {support_polygon: [[0.50, -0.01, -0.1], [0.48, 0.0, -0.1], [0.50, 0.01, -0.1]]}\n"
                    "path: {duration: 0.2}\n")
    assert cli.main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 0
    assert "stc-drake: warning: the initial configuration is not stable" in capsys.readouterr().err


def test_a_path_out_of_reach_is_followed_as_far_as_the_limits_allow(robot, paper_scenario):
    """3 m in 3 s needs the base at 1.6 m/s; its wheels give 0.4 m/s."""
    scenario = paper_scenario("paper_sim2")
    scenario.path = PathConfig(duration=3.0, displacement=[3.0, 0.0, 0.0], lift=0.0)
    result = simulate(scenario)
    assert np.any(result.status == ControllerStatus.TASK_RELAXED)
    relaxed = result.status == ControllerStatus.TASK_RELAXED
    assert np.all(result.replan[relaxed] == 1)
    lower, upper = robot.velocity_limits()
    assert np.all(result.velocity_command >= lower - CONSTRAINT_TOLERANCE)
    assert np.all(result.velocity_command <= upper + CONSTRAINT_TOLERANCE)
    solved = np.isin(result.status, [ControllerStatus.OK, ControllerStatus.TASK_RELAXED])
    assert np.all(result.predicted_stability_twists[solved] <= CONSTRAINT_TOLERANCE)
    assert np.all(np.isfinite(result.end_effector_position)) and np.all(np.isfinite(result.stability_twists))
    assert np.min(result.margin) > 0 and result.static_margin[-1] > 0


def test_a_joint_asked_past_its_limit_stops_short_of_it(robot):
    """Reaching 0.3 m down with joint 2 at 80° asks it past 90°. The brake's bound
    q̇ ≤ (q_u − q)/T_b lets the joint close in on its limit exponentially, with time
    constant T_b, and never reach it; the task gives way instead."""
    scenario = Scenario(initial_arm_deg=[60.0, 80.0, 100.0],
                        path=PathConfig(duration=3.0, displacement=[0.0, 0.0, -0.3], lift=0.0))
    result = simulate(scenario)
    upper = robot.arm_position_limits()[1][1]
    gap = upper - result.configuration[:, 4]
    assert np.all(gap > 0)
    start_gap = upper - np.radians(80.0)
    braking_time = build_diagram(scenario).controller.qp.braking_time
    assert np.min(gap) < start_gap * np.exp(-1.0)  # it closes in, at best as e^(−t/T_b) over the 3 s
    assert np.min(gap) > start_gap * np.exp(-3.0 / braking_time) - 1e-9
    assert np.any(result.status == ControllerStatus.TASK_RELAXED)
    assert np.min(result.margin) > 0
