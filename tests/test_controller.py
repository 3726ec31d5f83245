"""The STC-QP controller: structure, constraints of every solve, failure handling."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.solvers import ClarabelSolver, MathematicalProgram, SolverOptions
from pydrake.systems.analysis import Simulator

from stc_drake.controller import (
    CONSTRAINT_TOLERANCE,
    ControllerConfig,
    ControllerStatus,
    StcQpController,
    braking_speed,
)
from stc_drake.diagram import build_diagram
from stc_drake.stability import variance_matrix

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
    assert controller.stability_weight(5.0) == pytest.approx(0.005)
    assert controller.stability_weight(2.5) == pytest.approx(0.005 * np.sin(np.pi / 4))
    assert controller.stability_weight(0.0) == 0.0
    assert controller.stability_weight(10.5) == 0.0


def solution_vector(controller, context):
    return controller.get_velocity_command_output_port().Eval(context)


@pytest.mark.parametrize("name", ["paper_sim1", "paper_sim2", "paper_sim2_no_stc"])
def test_every_solved_qp_satisfies_its_constraints(paper_scenario, name):
    diagram = build_diagram(paper_scenario(name))
    simulator = Simulator(diagram)
    controller = diagram.controller
    context = controller.GetMyContextFromRoot(simulator.get_mutable_context())
    program = controller.program
    period = controller.config.period
    for k in range(int(round(10.0 / period))):
        simulator.AdvanceTo((k + 0.5) * period)  # just after the update at k·Δt
        assert controller.get_status_output_port().Eval(context)[0] == ControllerStatus.OK
        x = solution_vector(controller, context)
        for binding in program.GetAllConstraints():
            value = binding.evaluator().Eval(x[_indices(program, binding)])
            assert np.all(value >= binding.evaluator().lower_bound() - CONSTRAINT_TOLERANCE), binding
            assert np.all(value <= binding.evaluator().upper_bound() + CONSTRAINT_TOLERANCE), binding


def _indices(program, binding):
    return [program.FindDecisionVariableIndex(v) for v in binding.variables()]


def test_osqp_solution_matches_an_interior_point_solver(paper_scenario):
    """After a solve, Clarabel on the same program finds the same optimum."""
    diagram = build_diagram(paper_scenario("paper_sim1"))
    simulator = Simulator(diagram)
    controller = diagram.controller
    for t in (2.51, 5.01, 7.51):
        simulator.AdvanceTo(t)
        context = controller.GetMyContextFromRoot(simulator.get_context())
        reference = ClarabelSolver().Solve(controller.program, None, TIGHT_CLARABEL)
        assert reference.is_success()
        x = solution_vector(controller, context)
        np.testing.assert_allclose(x, reference.GetSolution(controller.program.decision_variables()),
                                   atol=1e-6)


@pytest.mark.parametrize("name", ["paper_sim1", "paper_sim2"])
def test_solution_is_that_of_the_papers_program_with_twist_variables(paper_scenario, name):
    """Eqs. 14–16 as written, with ū as variables, give the controller's command."""
    diagram = build_diagram(paper_scenario(name))
    simulator = Simulator(diagram)
    controller = diagram.controller
    context = controller.GetMyContextFromRoot(simulator.get_mutable_context())
    plant_context = controller.robot.plant.CreateDefaultContext()
    period, nv, ne = controller.config.period, 5, 3
    for k in (1, 120, 250, 380):
        simulator.AdvanceTo(k * period)  # just before the update at kΔt
        q = controller.get_configuration_input_port().Eval(context)
        previous = controller.get_velocity_command_output_port().Eval(context)
        desired_position = controller.get_end_effector_desired_position_input_port().Eval(context)
        desired_velocity = controller.get_end_effector_desired_velocity_input_port().Eval(context)
        terms = controller.linearisation(plant_context, q, previous)
        prog = MathematicalProgram()
        qdot, u = prog.NewContinuousVariables(nv, "qdot"), prog.NewContinuousVariables(ne, "u")
        weight = controller.stability_weight(k * period)
        both = np.concatenate([qdot, u])
        hessian = np.zeros((nv + ne, nv + ne))  # [q̇; ū]ᵀ diag(M_v, λA) [q̇; ū] = ½ xᵀ (2·diag) x
        hessian[:nv, :nv], hessian[nv:, nv:] = 2 * terms["M_v"], 2 * weight * variance_matrix(ne)
        prog.AddQuadraticCost(hessian, np.zeros(nv + ne), both, is_convex=True)
        prog.AddLinearEqualityConstraint(
            terms["J_v"], desired_velocity + 5.0 * (desired_position - terms["x"]), qdot)
        prog.AddLinearEqualityConstraint(np.hstack([-terms["A_T"], np.eye(ne)]), terms["B_T"], both)
        prog.AddBoundingBoxConstraint(*controller.joint_box(q, previous), qdot)
        prog.AddBoundingBoxConstraint(np.full(ne, -np.inf), np.zeros(ne), u)
        reference = ClarabelSolver().Solve(prog, None, TIGHT_CLARABEL)
        assert reference.is_success()
        simulator.AdvanceTo(k * period + 1e-6)  # just after it
        np.testing.assert_allclose(controller.get_velocity_command_output_port().Eval(context),
                                   reference.GetSolution(qdot), atol=1e-6)
        np.testing.assert_allclose(controller.get_predicted_stability_twists_output_port().Eval(context),
                                   reference.GetSolution(u), atol=1e-4)


def fixed_input_context(controller, q, desired_position, desired_velocity, previous):
    context = controller.CreateDefaultContext()
    controller.get_configuration_input_port().FixValue(context, q)
    controller.get_end_effector_desired_position_input_port().FixValue(context, desired_position)
    controller.get_end_effector_desired_velocity_input_port().FixValue(context, desired_velocity)
    context.SetDiscreteState(0, previous)
    return context


def test_a_feasible_request_is_met_exactly(robot):
    controller = make_controller(robot)
    plant_context = robot.plant.CreateDefaultContext()
    robot.set_state(plant_context, Q_SIM2, np.zeros(5))
    here = robot.end_effector_position(plant_context)
    velocity = np.array([0.01, 0.0, 0.005])
    context = fixed_input_context(controller, Q_SIM2, here, velocity, np.zeros(5))
    update = controller.EvalUniquePeriodicDiscreteUpdate(context)
    assert update.get_vector(3).get_value()[0] == ControllerStatus.OK
    terms = controller.linearisation(plant_context, Q_SIM2, np.zeros(5))
    np.testing.assert_allclose(terms["J_v"] @ update.get_vector(0).get_value(), velocity, atol=1e-6)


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
])
def test_bad_configuration_is_rejected(robot, overrides, message):
    with pytest.raises(ValueError, match=message):
        make_controller(robot, **overrides)


@settings(max_examples=200)
@given(st.floats(0.0, 5.0), st.floats(0.1, 10.0), st.floats(0.001, 0.1))
def test_braking_speed_stops_in_time_and_stays_feasible(distance, deceleration, dt):
    v = float(braking_speed(distance, deceleration, dt))
    assert v * dt + v * v / (2 * deceleration) == pytest.approx(distance, rel=1e-9, abs=1e-12)
    assert v <= distance / dt + 1e-12  # never looser than eq. 11
    # One period at v, then one braking step: the slower speed is allowed at the new distance.
    slower = max(v - deceleration * dt, 0.0)
    assert slower <= braking_speed(distance - v * dt, deceleration, dt) + 1e-9


def test_braking_speed_beyond_the_limit_moves_back():
    assert braking_speed(-0.01, 2.0, 0.02) == pytest.approx(-0.5)
