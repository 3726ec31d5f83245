"""Tip-over safety off the paper's settings: other periods, fine polygons, a still target,
a run past the path's end, a path too fast to follow, and the brake that certifies it all."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.systems.analysis import Simulator

from stc_drake.config.planner import ControllerConfig, PathConfig
from stc_drake.geometry.differential_drive import advance_base_pose
from stc_drake.planning.controller import StcQpController
from stc_drake.planning.qp import CONSTRAINT_TOLERANCE
from stc_drake.planning.rows.zmp import geometric_brake
from stc_drake.planning.solvers import OSQP_OPTIONS, osqp_options
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.robots.synthetic import regular_support_polygon
from stc_drake.simulation.diagram import build_diagram
from stc_drake.simulation.run import SimulationResult, collect_result, run_to, simulate
from stc_drake.tools import cli

BASE_DRIFT = 0.01  # m, the most a still target may move the base


def assert_upright(result):
    """The monitor's margin ≥ 0 in every sample, and the run ends statically stable."""
    assert np.min(result.margin) >= 0.0, f"the ZMP left the polygon by {-np.min(result.margin):.4g} m"
    assert result.static_margin[-1] > 0.0


@pytest.mark.slow
@pytest.mark.parametrize("period", [0.001, 0.0015])
def test_paper_sim2_at_a_fast_control_rate(paper_scenario, paper_run, period):
    scenario = paper_scenario("paper_sim2")
    scenario.controller.period = scenario.log_period = period
    result = simulate(scenario)
    assert_upright(result)
    assert result.t[-1] == 10.0
    assert np.sum(result.periods_by_status) == round(10.0 / period)
    assert np.max(result.tracking_error()) < 1e-3
    # Everything is set in seconds: the run is the 20 ms one, up to the discretisation.
    at_20_ms = paper_run("paper_sim2")
    assert np.degrees(abs(result.configuration[-1, 2] - at_20_ms.configuration[-1, 2])) < 0.1
    assert abs(result.static_margin[-1] - at_20_ms.static_margin[-1]) < 1e-3  # m


@pytest.mark.slow
@pytest.mark.parametrize("vertices", [24, 64])
def test_a_fine_polygon_at_the_default_weight(paper_scenario, vertices):
    """The ZMP rows on a polygon of many vertices. Its vertices are no casters: with the ground's
    rows each would carry the 2 N floor, and the wheels' grip what is left."""
    scenario = paper_scenario("paper_sim2")
    scenario.robot.support_polygon = regular_support_polygon(vertices)
    scenario.controller.traction.enabled, scenario.controller.min_support_force = False, 0.0
    scenario.controller.enforce_torque_limits = False
    result = simulate(scenario)
    assert_upright(result)
    assert np.all(result.status == ControllerStatus.OK)
    assert np.max(result.tracking_error()) < 1e-3


def test_a_constant_target_leaves_the_robot_still(robot, paper_scenario):
    scenario = paper_scenario("paper_sim2")
    scenario.path = PathConfig(duration=3.0, displacement=[0.0, 0.0, 0.0], lift=0.0)
    result = simulate(scenario)
    assert_upright(result)
    assert np.max(np.linalg.norm(result.configuration[:, :2] - result.configuration[0, :2], axis=1)) < BASE_DRIFT
    lower, upper = robot.arm_position_limits()
    arm = result.configuration[:, 3:]
    assert np.all(arm > lower + 0.1) and np.all(arm < upper - 0.1)  # rad
    assert np.min(result.margin) >= result.margin[0] - 1e-9
    assert np.all(result.status == ControllerStatus.OK)


@pytest.mark.slow
def test_a_run_past_the_paths_end_holds_its_last_point(paper_scenario):
    scenario = paper_scenario("paper_sim2")
    diagram = build_diagram(scenario)
    simulator = Simulator(diagram)
    run_to(simulator, diagram, scenario.path.duration + 4.0)
    result = collect_result(diagram, simulator.get_context())
    assert_upright(result)
    after = result.t > scenario.path.duration + 1.0
    assert np.max(result.tracking_error()[after]) < 1e-3
    assert np.max(np.abs(result.velocity_command[result.t > scenario.path.duration + 3.0])) < 1e-3  # come to rest


@pytest.mark.slow
def test_a_path_too_fast_to_follow_keeps_the_robot_upright(paper_scenario):
    """The paper's move in 3 s from simulation 2's start: beyond the joint and twist limits."""
    scenario = paper_scenario("paper_sim2")
    scenario.path = PathConfig(duration=3.0, displacement=scenario.path.displacement, lift=scenario.path.lift)
    result = simulate(scenario)
    assert_upright(result)
    assert result.periods_by_status[ControllerStatus.TASK_RELAXED] > 0


@pytest.mark.slow
@pytest.mark.parametrize("name, duration", [("paper_sim2", 0.3), ("paper_sim2", 1.5), ("paper_sim1", 2.0)])
def test_the_brake_after_a_command_keeps_the_zmp_inside(paper_scenario, name, duration):
    """From states of a hard run, brake as the certificate assumes: rates shrinking by
    (1 − Δt/T_b) a period, integrated exactly; the monitor's exact margin stays ≥ 0 until rest."""
    scenario = paper_scenario(name)
    scenario.path = PathConfig(duration=duration, displacement=scenario.path.displacement,
                               lift=scenario.path.lift)
    diagram = build_diagram(scenario)
    result = simulate(scenario, diagram)
    robot, monitor, controller = diagram.robot, diagram.monitor, diagram.controller
    period, braking_time = controller.config.period, controller.qp.braking_time
    plant_context = robot.plant.CreateDefaultContext()
    steps = int(5 * braking_time / period)
    least = np.inf
    for k in range(1, result.t.size - 1, 5):
        q, command = result.configuration[k].copy(), result.velocity_command[k + 1]  # the command chosen at t_k
        for brake in geometric_brake(command, period, braking_time, steps):
            q = np.concatenate([advance_base_pose(q[:3], command[:2], period, robot.geometry),
                                q[3:] + period * command[2:]])
            least = min(least, monitor.evaluate(plant_context, q, brake, (brake - command) / period).margin)
            command = brake
    assert least >= 0.0


def test_an_iteration_limited_solve_is_used_or_handed_to_clarabel(paper_scenario):
    """On the reference path, with OSQP stopped after 3 iterations, the run is that of the
    converged solver."""
    scenario = paper_scenario("paper_sim1")
    scenario.path = PathConfig(duration=1.0, displacement=[0.1, 0.0, 0.0], lift=0.02)
    scenario.controller.solver = "osqp"
    reference = simulate(scenario)
    diagram = build_diagram(scenario)
    diagram.controller.qp.solvers._polished = osqp_options({**OSQP_OPTIONS, "max_iter": 3})
    result = simulate(scenario, diagram)
    assert np.all(result.status == ControllerStatus.OK)
    np.testing.assert_allclose(result.velocity_command, reference.velocity_command, atol=1e-5)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3), st.lists(st.floats(-1, 1), min_size=5, max_size=5),
       st.floats(-np.pi, np.pi))
def test_the_stop_keeps_the_zmp_inside_whenever_a_braking_command_can(
        robot, least_tipping_reference, arm, speeds, heading):
    """Random states and commands: the stop commands a braking q̇_v within the acceleration
    limits that keeps the ZMP δ inside whenever Clarabel finds one on the same problem, and
    the least-tipping brake (as Clarabel's) otherwise."""
    controller = StcQpController(robot, ControllerConfig(), duration=10.0)
    lower_q, upper_q = robot.arm_position_limits()
    q = np.concatenate([[0.0, 0.0, heading], lower_q + np.array(arm) * (upper_q - lower_q)])
    v_lower, v_upper = robot.velocity_limits()
    previous = np.where(np.array(speeds) > 0, v_upper, -v_lower) * np.array(speeds)
    lin = controller.qp.linearisation(q, previous)
    command, status = controller.qp.stop(lin)

    lower, upper = controller.qp.limits.braking_box(previous)
    assert np.all(command >= lower) and np.all(command <= upper)
    step = (command - previous) / controller.config.period
    a_lower, a_upper = robot.acceleration_limits()
    assert np.all(step >= a_lower - 1e-6) and np.all(step <= a_upper + 1e-6)
    best, largest_twist = least_tipping_reference(controller, lin, lower, upper)
    if best < -1e-4:  # N·m: a braking command keeps the ZMP δ inside
        assert status == ControllerStatus.SAFE_STOP
        assert largest_twist(command) <= CONSTRAINT_TOLERANCE
    elif best > 1e-4:
        assert status == ControllerStatus.LEAST_TIPPING_STOP
        assert largest_twist(command) == pytest.approx(best, abs=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("duration", [10.2, 14.7, 6.1])
def test_the_result_ends_at_the_paths_end(paper_scenario, duration):
    """T/Δt not exact in floating point: the last sample is still at t = T."""
    scenario = paper_scenario("paper_sim2")
    scenario.path = PathConfig(duration=duration, displacement=[0.2, 0.0, 0.0], lift=0.05)
    result = simulate(scenario)
    assert result.t[-1] == duration
    assert np.all(np.diff(result.t) > 1e-6)
    assert np.sum(result.periods_by_status) == int(np.ceil(duration / 0.02 - 1e-9))


def test_the_summary_counts_control_periods_not_log_samples(paper_scenario):
    scenario = paper_scenario("paper_sim2")
    scenario.path = PathConfig(duration=1.0, displacement=[0.1, 0.0, 0.0], lift=0.0)
    scenario.log_period = 0.05
    result = simulate(scenario)
    assert result.t.size == 21
    assert result.summary()["control_periods"] == 50


@pytest.mark.slow
def test_the_cli_warns_of_a_tip_and_fails_on_it_when_asked(tmp_path, capsys):
    assert cli.main(["simulate", "paper_sim2_no_stc", "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    warning = [line for line in err.splitlines() if "left the support polygon" in line]
    assert len(warning) == 1
    result = SimulationResult.load(tmp_path / "a" / "result.npz")
    first, duration, depth = result.excursions()
    assert f"t = {first:.3f} s" in warning[0] and f"{1e3 * depth:.1f} mm outside" in warning[0]
    assert first > 7.0 and duration > 0.5  # the ZMP leaves through the front edge after 7.5 s
    assert "ends statically unstable" in err
    assert cli.main(["simulate", "paper_sim2_no_stc", "--out", str(tmp_path / "b"), "--fail-on-tip"]) == 3
    capsys.readouterr()
    assert cli.main(["simulate", "paper_sim2", "--out", str(tmp_path / "c"), "--fail-on-tip"]) == 0
    assert "warning" not in capsys.readouterr().err


def test_a_start_within_the_margin_keeps_the_zmp_where_it_is_and_inside(robot):
    """The centre of mass 1.7 mm inside an edge, under the 2 mm margin, at rest: each moving ZMP
    row's bound moves out by what the previous command misses it by, at most δ f_z (f_z from the
    period's own wrench at that command), so that the previous command meets every kept row and
    the rows keep the ZMP inside the polygon; rows it meets are untouched, and a stop's rows
    keep the whole margin."""
    from stc_drake.planning.rows import Phase
    from stc_drake.planning.rows.zmp import ZmpRows
    from stc_drake.planning.stc_qp import StcQp

    config = ControllerConfig()
    qp = StcQp(robot, config, 10.0)
    q, rest = np.array([0.0, 0.0, 0.0, *np.radians([180.0, -70.0, -100.0])]), np.zeros(5)
    lin = qp.linearisation(q, rest)
    kept, strict = (ZmpRows(robot.polygon, config.zmp_margin, keep_room=keep) for keep in (True, False))
    (moving,), (plain,) = kept.blocks(lin, Phase.MOVING), strict.blocks(lin, Phase.MOVING)
    np.testing.assert_array_equal(moving.matrix, plain.matrix)
    matrix, offset = lin.command_wrench()
    wrench = matrix @ rest + offset
    twists = robot.polygon.twist_matrix @ wrench  # u_i at rest, N·m: ≤ 0 inside
    miss = np.maximum(plain.matrix @ rest - plain.bound, 0.0)
    n = robot.polygon.vertex_count
    assert np.all(twists < 0) and miss[:n].max() > 0  # inside the polygon, not δ inside
    np.testing.assert_allclose(moving.bound[:n] - plain.bound[:n],
                               np.minimum(miss[:n], config.zmp_margin * wrench[2]), rtol=1e-9, atol=1e-12)
    assert np.all(moving.matrix @ rest <= moving.bound + 1e-9)
    assert np.all(moving.bound[:n] - (moving.matrix @ rest)[:n] <= -twists + 1e-9)  # never past the edge
    (stop,), (stop_plain,) = kept.blocks(lin, Phase.STOPPING), strict.blocks(lin, Phase.STOPPING)
    np.testing.assert_array_equal(stop.bound, stop_plain.bound)
