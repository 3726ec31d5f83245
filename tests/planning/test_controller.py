"""The STC-QP controller: structure, constraints of every solve, failure handling."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.solvers import ClarabelSolver, MathematicalProgram, SolverOptions
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from stc_drake.config.planner import ControllerConfig
from stc_drake.config.scenario import Scenario
from stc_drake.errors import ScenarioError
from stc_drake.geometry.support_polygon import normalised_variance_matrix
from stc_drake.planning.controller import StcQpController
from stc_drake.planning.planner import add_stc_planner
from stc_drake.planning.qp import CONSTRAINT_TOLERANCE
from stc_drake.planning.rows.zmp import geometric_brake
from stc_drake.planning.stc_qp import ControllerStatus, StcQp
from stc_drake.planning.workspace import MAIN
from stc_drake.simulation.diagram import build_diagram
from stc_drake.simulation.resolve import resolve

TIGHT_CLARABEL = SolverOptions()
for _name in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
    TIGHT_CLARABEL.SetOption(ClarabelSolver.id(), _name, 1e-12)
Q_SIM2 = np.array([0, 0, 0, np.radians(60), np.radians(-30), np.radians(-100)])


def make_controller(robot, **overrides):
    return StcQpController(robot, ControllerConfig(**overrides), duration=10.0)


def test_no_output_has_direct_feedthrough(robot):
    controller = make_controller(robot)
    for i in range(controller.num_input_ports()):
        for o in range(controller.num_output_ports()):
            assert not controller.HasDirectFeedthrough(i, o), (
                controller.get_input_port(i).get_name(), controller.get_output_port(o).get_name())


def test_stability_weight_schedule(robot):
    controller = make_controller(robot, stability_weight=0.005)
    assert controller.qp.stability_weight(5.0) == pytest.approx(0.005)
    assert controller.qp.stability_weight(2.5) == pytest.approx(0.005 * np.sin(np.pi / 4))
    assert controller.qp.stability_weight(0.0) == 0.0
    assert controller.qp.stability_weight(10.5) == 0.0
    # "If the robot is static, λ will be zero": a path that asks the end effector to stay.
    assert controller.qp.stability_weight(5.0, np.zeros(3)) == 0.0
    assert controller.qp.stability_weight(5.0, [0.0, 1e-9, 0.0]) == pytest.approx(0.005)


def solution_vector(controller, context, program):
    """The controller's command, followed by the rest of the solution of its last main program
    (the ground forces' split) as a Clarabel solve of that program gives it."""
    command = controller.get_velocity_command_output_port().Eval(context)
    if program.num_vars() == command.size:
        return command
    reference = ClarabelSolver().Solve(program)
    assert reference.is_success()
    return np.concatenate([command, reference.GetSolution(program.decision_variables())[command.size:]])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_sim1", "paper_sim2", "paper_sim2_no_stc"])
def test_every_solved_qp_satisfies_its_constraints(paper_scenario, name):
    diagram = build_diagram(paper_scenario(name))
    simulator = Simulator(diagram)
    controller = diagram.controller
    context = controller.GetMyContextFromRoot(simulator.get_mutable_context())
    period = controller.config.period
    for k in range(int(round(10.0 / period))):
        simulator.AdvanceTo((k + 0.5) * period)  # just after the update at k·Δt
        assert controller.get_status_output_port().Eval(context)[0] == ControllerStatus.OK
        program = controller.workspace(context).last[MAIN].drake.write()  # this context's own
        x = solution_vector(controller, context, program)
        for binding in program.GetAllConstraints():
            value = binding.evaluator().Eval(x[_indices(program, binding)])
            assert np.all(value >= binding.evaluator().lower_bound() - CONSTRAINT_TOLERANCE), binding
            assert np.all(value <= binding.evaluator().upper_bound() + CONSTRAINT_TOLERANCE), binding


def _indices(program, binding):
    return [program.FindDecisionVariableIndex(v) for v in binding.variables()]


@pytest.mark.slow
def test_osqp_solution_matches_an_interior_point_solver(paper_scenario):
    """After a solve, Clarabel on the same program finds the same optimum."""
    diagram = build_diagram(paper_scenario("paper_sim1"))
    simulator = Simulator(diagram)
    controller = diagram.controller
    for t in (2.51, 5.01, 7.51):
        simulator.AdvanceTo(t)
        context = controller.GetMyContextFromRoot(simulator.get_context())
        program = controller.workspace(context).last[MAIN].drake.write()
        reference = ClarabelSolver().Solve(program, None, TIGHT_CLARABEL)
        assert reference.is_success()
        command = controller.get_velocity_command_output_port().Eval(context)
        np.testing.assert_allclose(command, reference.GetSolution(program.decision_variables())[:command.size],
                                   atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_sim1", "paper_sim2"])
def test_solution_is_that_of_the_program_with_twist_variables(paper_scenario, stability_rows, name):
    """Eq. 14's cost with the twists at rest after the brake as variables, the task, the
    joint box and the stability rows give the controller's command."""
    diagram = build_diagram(paper_scenario(name))
    simulator = Simulator(diagram)
    controller = diagram.controller
    robot = controller.robot
    context = controller.GetMyContextFromRoot(simulator.get_mutable_context())
    period, nv, ne = controller.config.period, 5, 3
    for k in (1, 120, 250, 380):
        simulator.AdvanceTo(k * period)  # just before the update at kΔt
        q = controller.get_configuration_input_port().Eval(context)
        previous = controller.get_velocity_command_output_port().Eval(context)
        desired_position = controller.get_end_effector_desired_position_input_port().Eval(context)
        desired_velocity = controller.get_end_effector_desired_velocity_input_port().Eval(context)
        lin = controller.qp.linearisation(q, previous)
        prog = MathematicalProgram()
        qdot, u = prog.NewContinuousVariables(nv, "qdot"), prog.NewContinuousVariables(ne, "u_rest")
        weight = controller.qp.stability_weight(k * period, desired_velocity)
        both = np.concatenate([qdot, u])
        hessian = np.zeros((nv + ne, nv + ne))  # [q̇; ū]ᵀ diag(M_v, λÂ) [q̇; ū] = ½ xᵀ (2·diag) x
        hessian[:nv, :nv], hessian[nv:, nv:] = 2 * lin.mass_matrix, 2 * weight * normalised_variance_matrix(ne)
        prog.AddQuadraticCost(hessian, np.zeros(nv + ne), both, is_convex=True)
        prog.AddLinearEqualityConstraint(
            lin.task_jacobian, desired_velocity + 5.0 * (desired_position - lin.end_effector), qdot)
        # ū at rest after the brake: the wrench at rest at q + q̇·T_b.
        twist = robot.polygon.twist_matrix
        rest = twist @ lin.static_rate * controller.qp.braking_time
        prog.AddLinearEqualityConstraint(np.hstack([-rest, np.eye(ne)]), twist @ lin.static, both)
        prog.AddBoundingBoxConstraint(*controller.qp.limits.command_box(q, previous), qdot)
        G, h = stability_rows(controller.qp, lin)
        prog.AddLinearConstraint(G, np.full(h.size, -np.inf), h, qdot)
        reference = ClarabelSolver().Solve(prog, None, TIGHT_CLARABEL)
        assert reference.is_success()
        simulator.AdvanceTo(k * period + 1e-6)  # just after it
        np.testing.assert_allclose(controller.get_velocity_command_output_port().Eval(context),
                                   reference.GetSolution(qdot), atol=1e-6)
        A_T, B_T = controller.qp.command_twists(lin)
        np.testing.assert_allclose(controller.get_predicted_stability_twists_output_port().Eval(context),
                                   A_T @ reference.GetSolution(qdot) + B_T, atol=1e-4)


def fixed_input_context(controller, q, desired_position, desired_velocity, previous):
    context = controller.CreateDefaultContext()
    controller.get_configuration_input_port().FixValue(context, q)
    controller.get_end_effector_desired_position_input_port().FixValue(context, desired_position)
    controller.get_end_effector_desired_velocity_input_port().FixValue(context, desired_velocity)
    controller.set_previous_command(context, previous)
    return context


def test_a_feasible_request_is_met_exactly(robot):
    controller = make_controller(robot)
    plant_context = robot.plant.CreateDefaultContext()
    robot.set_state(plant_context, Q_SIM2, np.zeros(5))
    here = robot.end_effector_position(plant_context)
    velocity = np.array([0.01, 0.0, 0.005])
    context = fixed_input_context(controller, Q_SIM2, here, velocity, np.zeros(5))
    update = controller.next_update(context)
    assert update.status == ControllerStatus.OK
    lin = controller.qp.linearisation(Q_SIM2, np.zeros(5))
    np.testing.assert_allclose(lin.task_jacobian @ update.command, velocity, atol=1e-6)


def test_non_finite_input_names_the_port(robot):
    controller = make_controller(robot)
    context = fixed_input_context(controller, Q_SIM2, [np.nan, 0, 0], [0, 0, 0], np.zeros(5))
    with pytest.raises(ValueError, match="end_effector_desired_position"):
        controller.EvalUniquePeriodicDiscreteUpdate(context)


@pytest.mark.parametrize("overrides, message", [
    ({"period": 0.0}, "period"),
    ({"acceleration_scale": [1.0, 1.0, 1.5, 1.0, 1.0]}, "acceleration_scale"),
    ({"acceleration_scale": [1.0, 1.0]}, "5 entries"),
    ({"stability_weight": -1.0}, "stability_weight"),
    ({"zmp_margin": -0.001}, "zmp_margin"),
    ({"static_margin": 0.001}, "static_margin"),
    ({"braking_time": 0.02}, "braking_time"),
    ({"braking_time": np.inf}, "braking_time"),
])
def test_bad_configuration_is_rejected(robot, overrides, message):
    """Where a diagram of one's own meets the settings (`add_stc_planner`), and where a
    scenario's are checked (`resolve`)."""
    with pytest.raises(ScenarioError, match=message):
        add_stc_planner(DiagramBuilder(), robot, ControllerConfig(**overrides), duration=10.0)
    with pytest.raises(ScenarioError, match=message):
        resolve(Scenario(controller=ControllerConfig(**overrides)))


def test_braking_time_defaults_to_the_slowest_stop_from_a_velocity_limit(robot):
    """The wheels: 8 rad/s at 6 rad/s² take 4/3 s, longer than any arm joint (at most 1.25 s)."""
    assert make_controller(robot).qp.braking_time == pytest.approx(8.0 / 6.0)
    assert make_controller(robot, acceleration_scale=[1, 1, 0.5, 1, 1]).qp.braking_time == pytest.approx(2.5)
    assert make_controller(robot, braking_time=2.0).qp.braking_time == 2.0


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=5, max_size=5), st.lists(st.floats(0, 1), min_size=3, max_size=3),
       st.sampled_from([0.001, 0.005, 0.02, 0.05]))
def test_the_brake_stays_within_the_joint_box(robot, fractions, arm_fractions, period):
    """A command in the box leaves the geometric brake after it in the box, period after period:
    within the velocity and acceleration limits and short of every position limit."""
    controller = make_controller(robot, period=period)
    lower_q, upper_q = robot.arm_position_limits()
    q = np.concatenate([[0.0, 0.0, 0.3], lower_q + np.array(arm_fractions) * (upper_q - lower_q)])
    lower, upper = controller.qp.limits.command_box(q, np.zeros(5))
    # Reach a command of the box in steps within the acceleration limits, then brake.
    command = np.where(np.array(fractions) > 0, upper, -lower) * np.array(fractions)
    command = np.clip(command, lower, upper)
    steps = int(np.ceil(3 * controller.qp.braking_time / period))
    for brake in geometric_brake(command, period, controller.qp.braking_time, steps):
        lower, upper = controller.qp.limits.command_box(q, command)
        assert np.all(brake >= lower - 1e-12) and np.all(brake <= upper + 1e-12)
        q = q + period * np.concatenate([[0.0, 0.0, 0.0], command[2:]])
        command = brake
    assert np.all(q[3:] <= upper_q + 1e-12) and np.all(q[3:] >= lower_q - 1e-12)


@pytest.mark.parametrize("enforce_stc, previous, status", [
    (True, np.zeros(5), ControllerStatus.OK), (False, np.zeros(5), ControllerStatus.OK),
    (True, np.array([0.4, 0.3, 0.1, -0.05, 0.02]), ControllerStatus.TASK_RELAXED),  # too fast to turn round
])
def test_the_qp_on_its_own_decides_as_the_system_does(robot, enforce_stc, previous, status):
    """StcQp without the systems framework, against the controller's update for the same inputs."""
    controller = make_controller(robot, enforce_stc=enforce_stc)
    qp = StcQp(robot, controller.config, controller.duration)
    here = robot.end_effector_position_at(Q_SIM2)
    desired, velocity = here + [2e-4, -1e-4, 0.0], np.array([0.01, 0.0, 0.005])
    context = fixed_input_context(controller, Q_SIM2, desired, velocity, previous)
    context.SetTime(3.0)
    system = controller.next_update(context)
    alone = qp.solve(3.0, Q_SIM2, previous, desired, velocity)
    assert alone.status == system.status == status
    np.testing.assert_allclose(alone.command, system.command, rtol=0, atol=1e-12)
    np.testing.assert_allclose(alone.acceleration, (alone.command - previous) / controller.config.period)
    np.testing.assert_allclose(alone.predicted_stability_twists, system.predicted_stability_twists, atol=1e-12)
    np.testing.assert_allclose(alone.linearisation.end_effector, here, atol=1e-15)
    assert system.linearisation is None



def test_each_context_solves_in_programs_of_its_own(robot):
    """Two contexts of one controller never share program numbers: after both have solved,
    each context's main program still holds its own period's joint box."""
    controller = make_controller(robot)
    rng = np.random.default_rng(7)
    contexts, boxes = [], []
    for _ in range(2):
        context = controller.CreateDefaultContext()
        q = np.array([0.0, 0.0, rng.uniform(-3, 3), *rng.uniform(-1.0, 1.0, 3)])
        previous = rng.uniform(-0.5, 0.5, 5)
        controller.set_previous_command(context, previous)
        controller.get_configuration_input_port().FixValue(context, q)
        controller.get_end_effector_desired_position_input_port().FixValue(context, robot.end_effector_position_at(q))
        controller.get_end_effector_desired_velocity_input_port().FixValue(context, np.zeros(3))
        contexts.append(context)
        boxes.append(controller.qp.limits.command_box(q, previous))
    for context, (lower, upper) in zip(contexts, boxes):
        assert np.all(lower <= upper)  # so every period sets its main program
        controller.next_update(context)
    assert controller.workspace(contexts[0]) is not controller.workspace(contexts[1])
    for context, (lower, upper) in zip(contexts, boxes):
        main = controller.workspace(context).last[MAIN].qp
        np.testing.assert_array_equal(main.lower[:lower.size], lower)  # then the ground forces' split
        np.testing.assert_array_equal(main.upper[:upper.size], upper)


def test_no_drake_program_is_built_where_daqp_solves_every_period(paper_scenario, monkeypatch):
    """Simulation 2, every period OK: DAQP takes each program on its laid-out arrays, and no
    MathematicalProgram is made (the reference path's are made only when it is taken)."""
    from stc_drake.planning import solvers
    from stc_drake.simulation.run import simulate
    made = []
    build = solvers.DrakeProgram.__init__
    monkeypatch.setattr(solvers.DrakeProgram, "__init__", lambda self, qp: made.append(qp) or build(self, qp))
    result = simulate(paper_scenario("paper_sim2"))
    assert result.periods_by_status[ControllerStatus.OK] == 500
    assert made == []
