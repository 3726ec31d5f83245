"""DAQP on a Qp's own numbers: the exact optimum of small QPs, a proof of infeasibility, and the
reference path where it fails."""

import numpy as np
import pytest

from stc_drake.planning import dense_qp
from stc_drake.planning.dense_qp import DaqpModel, constraints_infeasible, polish, solve_dense
from stc_drake.planning.qp import SOLVER_INFINITY, Qp, RowBlock
from stc_drake.planning.solvers import Program, SolverCascade


def answers(monkeypatch, answer):
    """Makes DAQP's solve give `answer(curvature, warm)` (a DenseSolution) instead of its own."""
    monkeypatch.setattr(DaqpModel, "solve", lambda model, curvature=dense_qp.FLAT_CURVATURE, warm=True:
                        answer(curvature, warm))


def test_the_optimum_of_a_qp_with_box_rows_and_task_is_exact():
    """min ½‖x − (2, 2, 2)‖² with x₀ + x₁ + x₂ = 3, x₀ ≤ 0.5, x₁ − x₂ ≤ −1: by hand, x₀ = 0.5 on
    its bound and (x₁, x₂) = (0.75, 1.75) on the row."""
    qp = Qp(np.eye(3), -2.0 * np.ones(3), np.full(3, -10.0), np.array([0.5, 10.0, 10.0]),
            (RowBlock(np.array([[0.0, 1.0, -1.0]]), np.array([-1.0])),), (np.ones((1, 3)), np.array([3.0])))
    solution = solve_dense(qp)
    np.testing.assert_allclose(solution.x, [0.5, 0.75, 1.75], atol=1e-12)
    assert not solution.infeasible


def test_a_flat_variable_takes_the_split_of_least_norm():
    """min v² with v + w₁ + w₂ ≥ 1, w ≤ 0.25 each (w costless): v = 0.5, the split w₁ = w₂ = 0.25
    on its bound, to 1e-7 (the curvature given to w is small, and DAQP's factorisation of the
    cost loses digits in proportion)."""
    block = RowBlock(np.array([[-1.0, -1.0, -1.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
                     np.array([-1.0, 0.25, 0.25]))
    qp = Qp(np.diag([2.0, 0.0, 0.0]), np.zeros(3), np.array([-5.0, -np.inf, -np.inf]),
            np.array([5.0, np.inf, np.inf]), (block,))
    x = solve_dense(qp).x
    np.testing.assert_allclose(x, [0.5, 0.25, 0.25], atol=1e-7)


def test_an_infeasible_qp_is_proven_so():
    qp = Qp(np.eye(2), np.zeros(2), np.full(2, -1.0), np.full(2, 1.0),
            (RowBlock(np.array([[1.0, 1.0]]), np.array([-3.0])),))
    solution = solve_dense(qp)
    assert solution.x is None and solution.infeasible
    assert SolverCascade().solve(Program(qp), np.zeros(2)) is None


def test_the_reference_path_takes_over_where_daqp_fails(monkeypatch):
    """DAQP failing (neither solved nor proven infeasible) hands the Qp to OSQP on its program."""
    qp = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    answers(monkeypatch, lambda *_: dense_qp.DenseSolution(None, False, 0))
    program = Program(qp)
    np.testing.assert_allclose(SolverCascade().solve(program, np.zeros(2)), [0.5, 0.5], atol=1e-6)
    assert program._drake is not None  # the program was written for OSQP


def test_a_daqp_answer_that_misses_a_constraint_is_not_used(monkeypatch):
    qp = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    answers(monkeypatch, lambda *_: dense_qp.DenseSolution(np.array([1.0, 1.0]), False, 1))
    np.testing.assert_allclose(SolverCascade().solve(Program(qp), np.zeros(2)), [0.5, 0.5], atol=1e-6)


def test_the_solver_is_checked_by_name():
    with pytest.raises(ValueError, match="daqp, osqp"):
        SolverCascade("qpoases")


def test_the_polished_optimum_is_exact_and_a_wrong_active_set_is_refused():
    """min ½‖x − (2, 2)‖² on the box [−1, 1]²: x = (1, 1), both upper bounds active with
    multiplier 1. Polishing on that set gives it exactly; on a set that claims the lower bound
    of x₀ (sign −) or leaves x₀'s bound out (then x₀ = 2 misses its box), it gives nothing."""
    qp = Qp(np.eye(2), -2.0 * np.ones(2), np.full(2, -1.0), np.full(2, 1.0))
    solution = solve_dense(qp)
    assert solution.certified
    np.testing.assert_array_equal(solution.x, [1.0, 1.0])
    rows, upper, lower, start = np.zeros((0, 2)), np.ones(2), -np.ones(2), np.zeros(2)
    np.testing.assert_allclose(polish(qp, start, rows, upper, lower, np.array([1.0, 1.0])), [1.0, 1.0], atol=1e-15)
    assert polish(qp, start, rows, upper, lower, np.array([-1.0, 1.0])) is None
    assert polish(qp, start, rows, upper, lower, np.array([0.0, 1.0])) is None


def test_a_relaxed_program_takes_only_a_certified_answer(monkeypatch):
    """An uncertified DAQP answer that meets the constraints (the optimum with its flat variables
    curved) serves a main or stop program, but a relaxed one goes to the
    reference path."""
    qp = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    near = np.array([0.4, 0.4])
    answers(monkeypatch, lambda *_: dense_qp.DenseSolution(near, False, 1, certified=False))
    np.testing.assert_array_equal(SolverCascade().solve(Program(qp), np.zeros(2)), near)
    relaxed = SolverCascade().solve(Program(qp), np.zeros(2), relaxed=True)
    np.testing.assert_allclose(relaxed, [0.5, 0.5], atol=1e-6)


def test_a_relaxed_program_uncertified_at_the_first_curvature_is_tried_at_the_second(monkeypatch):
    """Where DAQP's first answers are not certified (warm, then from scratch), a relaxed program
    takes the certified one of its try at RETRY_CURVATURE, and the reference path is not called."""
    qp = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    tried = []

    def dense(curvature, warm):
        tried.append((curvature, warm))
        certified = curvature == dense_qp.RETRY_CURVATURE
        return dense_qp.DenseSolution(np.array([0.5, 0.5]), False, 1, certified=certified)

    def no_reference(*args, **kwargs):
        raise AssertionError("the reference path was called")
    answers(monkeypatch, dense)
    monkeypatch.setattr(SolverCascade, "reference", no_reference)
    solution = SolverCascade().solve(Program(qp), np.zeros(2), relaxed=True)
    np.testing.assert_array_equal(solution, [0.5, 0.5])
    assert tried == [(dense_qp.FLAT_CURVATURE, True), (dense_qp.FLAT_CURVATURE, False),
                     (dense_qp.RETRY_CURVATURE, False)]


def test_a_retry_that_claims_infeasibility_after_a_first_answer_leaves_the_program_to_the_reference(monkeypatch):
    """A program DAQP found an answer for is feasible whatever its second try at a smaller curvature
    says (at a small curvature DAQP can report a feasible program infeasible): the reference path solves it."""
    qp = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    given = iter([dense_qp.DenseSolution(np.array([0.4, 0.4]), False, 1, certified=False),
                  dense_qp.DenseSolution(np.array([0.4, 0.4]), False, 1, certified=False),
                  dense_qp.DenseSolution(None, True, 1)])
    answers(monkeypatch, lambda *_: next(given))
    monkeypatch.setattr(SolverCascade, "reference", lambda *args, **kwargs: np.array([0.5, 0.5]))
    solution = SolverCascade().solve(Program(qp), np.zeros(2), relaxed=True)
    np.testing.assert_array_equal(solution, [0.5, 0.5])


def test_a_costed_variable_no_active_constraint_touches_is_not_left_out_of_the_polish():
    """min x₀² + x₁ on the box x₀ ∈ [−1, 1], x₁ ∈ [−1, 1], told that nothing is active: x₁'s
    gradient has no multiplier to balance it, so that no optimum is certified."""
    qp = Qp(np.diag([2.0, 0.0]), np.array([0.0, 1.0]), np.full(2, -1.0), np.full(2, 1.0))
    assert polish(qp, np.zeros(2), np.zeros((0, 2)), np.ones(2), -np.ones(2), np.zeros(2)) is None
    np.testing.assert_allclose(polish(qp, np.zeros(2), np.zeros((0, 2)), np.ones(2), -np.ones(2),
                                      np.array([0.0, -1.0])), [0.0, -1.0], atol=1e-15)


def test_a_split_the_active_rows_leave_free_stays_inside_the_rows_left_inactive():
    """min (v − 4)² over (v, w₁, w₂), w costless, with v + w₁ + w₂ ≤ 1 and w₁ + w₂ ≥ −2 active
    (multiplier 2 each) and w₁ ≥ 3 inactive: v = 3, and w may move along (1, −1). The KKT system
    on that set is singular; its least-norm solution, w = (−1, −1), leaves w₁ ≥ 3. The polish
    keeps the start's split (3.5, −5.5), which meets every row, and certifies v = 3."""
    rows = np.array([[1.0, 1.0, 1.0], [0.0, -1.0, -1.0], [0.0, -1.0, 0.0]])
    bounds = np.array([1.0, 2.0, -3.0])
    box = np.full(3, 10.0)
    qp = Qp(np.diag([2.0, 0.0, 0.0]), np.array([-8.0, 0.0, 0.0]), -box, box, (RowBlock(rows, bounds),))
    start = np.array([3.0, 3.5, -5.5])
    upper = np.concatenate([box, bounds])
    lower = np.concatenate([-box, np.full(3, -SOLVER_INFINITY)])
    multipliers = np.array([0.0, 0.0, 0.0, 2.0, 2.0, 0.0])
    polished = polish(qp, start, rows, upper, lower, multipliers)
    assert polished is not None
    np.testing.assert_allclose(polished, start, atol=1e-12)
    assert np.all(rows @ polished <= bounds + 1e-12)


def _flat_qp():
    """min (v − 1)² over (v, w), w costless, with v + w ≤ 3 and v − w ≤ 3 (inactive at v = 1)."""
    rows = RowBlock(np.array([[1.0, 1.0], [1.0, -1.0]]), np.array([3.0, 3.0]))
    return Qp(np.diag([2.0, 0.0]), np.array([-2.0, 0.0]), np.array([-5.0, -np.inf]), np.array([5.0, np.inf]),
              (rows,))


def test_daqps_optimum_is_the_qps_own_where_no_active_constraint_acts_on_a_flat_variable(monkeypatch):
    """On `_flat_qp` the optimum is v = 1 with no active row, so that the curvature DAQP gives w
    acts on nothing: w = 0 at DAQP's optimum, which is certified without a polish."""
    def no_polish(*args):
        raise AssertionError("polished")
    monkeypatch.setattr(dense_qp, "polish", no_polish)
    solution = solve_dense(_flat_qp())
    assert solution.certified
    np.testing.assert_allclose(solution.x, [1.0, 0.0], atol=1e-15)


def test_an_active_constraint_on_a_flat_variable_is_polished(monkeypatch):
    """min v² with v + w₁ + w₂ ≥ 1 (active, on the flat w): DAQP's optimum is that of the curved
    Qp, so that it is polished; as it is where a flat variable's bound is active (w ≥ 0.5 on
    `_flat_qp`, which the curvature pulls w onto)."""
    polished = []

    def spy(*args):
        polished.append(True)
        return polish(*args)
    monkeypatch.setattr(dense_qp, "polish", spy)
    block = RowBlock(np.array([[-1.0, -1.0, -1.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), np.array([-1.0, 0.25, 0.25]))
    qp = Qp(np.diag([2.0, 0.0, 0.0]), np.zeros(3), np.array([-5.0, -np.inf, -np.inf]),
            np.array([5.0, np.inf, np.inf]), (block,))
    solution = solve_dense(qp)
    assert polished == [True] and solution.certified
    np.testing.assert_allclose(solution.x, [0.5, 0.25, 0.25], atol=1e-12)
    flat = _flat_qp()
    bounded = Qp(flat.hessian, flat.gradient, np.array([-5.0, 0.5]), flat.upper,
                 (RowBlock(flat.matrix, flat.bound),))
    solution = solve_dense(bounded)
    assert polished == [True, True] and solution.certified
    np.testing.assert_allclose(solution.x[0], 1.0, atol=1e-12)


def test_a_flat_variable_with_a_linear_cost_and_no_active_constraint_is_not_certified():
    """min v² + w with w ∈ [−1e9, 1e9]: the Qp's w runs down to its bound, but DAQP, w curved,
    stops at w = −1/FLAT_CURVATURE = −1e8 with no constraint active. The curvature acts there,
    so that the answer goes to the polish, which finds no optimum on that active set."""
    qp = Qp(np.diag([2.0, 0.0]), np.array([0.0, 1.0]), np.array([-5.0, -1e9]), np.array([5.0, 1e9]))
    solution = solve_dense(qp)
    assert solution.x is not None and not solution.certified
    assert solution.x[1] == pytest.approx(-1.0 / dense_qp.FLAT_CURVATURE, rel=1e-6)


def test_an_unpolished_answer_that_misses_an_inactive_row_is_not_certified():
    """DAQP leaves out a row it misses by less than its own primal tolerance (1e-6): an answer it
    reports solved, v = 1 and w = 2.000001 against v + w ≤ 3, with no active constraint, meets
    `met_by` but not KKT_TOLERANCE, and is not certified; on the row itself it is."""
    qp = _flat_qp()
    for w, certified in ((2.0 + 1e-6, False), (2.0, True)):
        solution = dense_qp.certified_solution(qp, np.array([1.0, w]), dense_qp.DAQP_SOLVED,
                                               {"lam": np.zeros(4), "iterations": 1})
        assert solution.certified == certified and qp.met_by(solution.x)


def _random_qp(rng, size, rows, task=None):
    """A strictly convex Qp of `size` variables with `rows` random rows that the origin meets."""
    root = rng.normal(size=(size, size))
    block = RowBlock(rng.normal(size=(rows, size)), rng.uniform(0.1, 1.0, rows))
    return Qp(root @ root.T + np.eye(size), rng.normal(size=size), -np.ones(size), np.ones(size), (block,), task)


def test_a_warm_solve_finds_the_cold_optimum_of_new_numbers_in_fewer_iterations():
    """DAQP's model started from the last solve's active set: after the numbers move a little (as
    a period later), its optimum is the one a solve from scratch finds, and it takes fewer steps."""
    rng = np.random.default_rng(3)
    qp = _random_qp(rng, 12, 60)
    model = DaqpModel(qp)
    first = model.solve()
    assert first.certified
    gradient = qp.gradient + 0.05 * rng.normal(size=qp.size)
    qp.write(qp.hessian, gradient, qp.lower, qp.upper, (RowBlock(qp.matrix, qp.bound),))
    warm, cold = model.solve(), solve_dense(qp)
    assert warm.certified and cold.certified
    np.testing.assert_allclose(warm.x, cold.x, rtol=0, atol=1e-12)
    assert warm.iterations < cold.iterations


def test_programs_of_more_than_64_variables_are_solved_by_daqp_as_the_reference_solves_them(monkeypatch):
    """A Qp of 90 variables, 300 rows and a task: DAQP's certified optimum is the reference path's
    (OSQP, then Clarabel) to the reference's own tolerance, and the cascade takes DAQP's."""
    rng = np.random.default_rng(5)
    task = (rng.normal(size=(3, 90)), np.zeros(3))
    qp = _random_qp(rng, 90, 300, task)
    dense = solve_dense(qp)
    assert dense.certified and qp.met_by(dense.x)
    reference = SolverCascade().reference(Program(qp), np.zeros(qp.size))
    np.testing.assert_allclose(dense.x, reference, atol=1e-5)
    monkeypatch.setattr(SolverCascade, "reference", lambda *args, **kwargs: None)
    np.testing.assert_allclose(SolverCascade().solve(Program(qp), np.zeros(qp.size)), dense.x, atol=1e-12)


@pytest.mark.parametrize("warm_answer", [
    dense_qp.DenseSolution(None, False, 1),  # a failure
    dense_qp.DenseSolution(np.array([0.4, 0.4]), False, 1, certified=False),  # feasible, not certified
    dense_qp.DenseSolution(None, True, 1),  # a verdict of infeasibility
], ids=["failed", "uncertified", "infeasible"])
def test_a_warm_solve_that_is_not_a_certified_optimum_is_done_again_from_scratch(monkeypatch, warm_answer):
    """Whatever a warm solve gives but a certified optimum, the program is solved from no active
    set, and that answer is the one used."""
    qp = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    tried = []

    def dense(curvature, warm):
        tried.append(warm)
        return warm_answer if warm else dense_qp.DenseSolution(np.array([0.5, 0.5]), False, 1, certified=True)
    answers(monkeypatch, dense)
    np.testing.assert_array_equal(SolverCascade().solve(Program(qp), np.zeros(2)), [0.5, 0.5])
    assert tried == [True, False]


def test_a_verdict_of_infeasibility_the_constraints_refute_goes_to_the_reference_path(monkeypatch):
    """DAQP calling a program infeasible, warm and from scratch, where its constraints have a point
    is not taken, for a relaxed program or any other: the reference path decides (and here finds
    the program's optimum)."""
    qp = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    answers(monkeypatch, lambda *_: dense_qp.DenseSolution(None, True, 1))
    np.testing.assert_allclose(SolverCascade().solve(Program(qp), np.zeros(2), relaxed=True), [0.5, 0.5], atol=1e-6)
    np.testing.assert_allclose(SolverCascade().solve(Program(qp), np.zeros(2)), [0.5, 0.5], atol=1e-6)


def test_an_answer_that_meets_the_constraints_is_not_lost_to_a_later_verdict(monkeypatch):
    """A warm answer that meets the constraints but is not certified, then a verdict of
    infeasibility from scratch: the program has a point, so a main program takes the warm answer,
    and a relaxed one (which takes only a certified answer) goes to the reference path, and takes
    the warm answer where the reference path finds nothing."""
    qp = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    near = np.array([0.4, 0.4])
    answers(monkeypatch, lambda curvature, warm: (dense_qp.DenseSolution(near, False, 1) if warm
                                                  else dense_qp.DenseSolution(None, True, 1)))
    monkeypatch.setattr(dense_qp, "constraints_infeasible", lambda qp: True)  # never to be asked
    monkeypatch.setattr("stc_drake.planning.solvers.constraints_infeasible", lambda qp: True)
    np.testing.assert_array_equal(SolverCascade().solve(Program(qp), np.zeros(2)), near)
    np.testing.assert_allclose(SolverCascade().solve(Program(qp), np.zeros(2), relaxed=True), [0.5, 0.5], atol=1e-6)
    monkeypatch.setattr(SolverCascade, "reference", lambda *args, **kwargs: None)
    np.testing.assert_array_equal(SolverCascade().solve(Program(qp), np.zeros(2), relaxed=True), near)


def test_a_relaxed_program_clarabel_proves_infeasible_has_no_solution_and_osqp_is_not_asked(monkeypatch):
    """On the reference path a relaxed program goes to Clarabel first; its proof of infeasibility
    ends the cascade (OSQP takes thousands of iterations on such programs to say the same), while
    a program Clarabel fails on still goes to OSQP."""
    infeasible = Qp(np.eye(2), np.zeros(2), np.full(2, -1.0), np.full(2, 1.0),
                    (RowBlock(np.array([[1.0, 1.0]]), np.array([-3.0])),))
    cascade = SolverCascade(solver="osqp")
    asked = []
    osqp_solve = type(cascade._osqp).Solve

    class CountingOsqp:
        def Solve(self, *args):
            asked.append(True)
            return osqp_solve(cascade_osqp, *args)
    cascade_osqp, cascade._osqp = cascade._osqp, CountingOsqp()
    assert cascade.solve(Program(infeasible), np.zeros(2), relaxed=True) is None
    assert asked == []
    assert cascade.solve(Program(infeasible), np.zeros(2)) is None  # a main program: OSQP proves it
    assert asked == [True]

    feasible = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    monkeypatch.setattr(SolverCascade, "_with_clarabel", lambda *args: (None, False))  # Clarabel fails
    np.testing.assert_allclose(cascade.solve(Program(feasible), np.zeros(2), relaxed=True), [0.5, 0.5], atol=1e-6)
    assert asked == [True, True]


def test_the_constraints_alone_decide_infeasibility_and_the_qp_is_left_as_it_was():
    """x₀ + x₁ ≤ −3 in the box [−1, 1]² has no point under any cost; x₀ + x₁ ≤ −1 has, even
    where the cost is steep (a slack price of 1e6 beside a curvature of 1e-8); a box whose lower
    bound crosses its upper has none (DAQP's setup says so). The Qp's arrays are untouched."""
    steep = np.diag([1e6, 1e-8])
    for bound, lower, infeasible in ((-3.0, -1.0, True), (-1.0, -1.0, False), (1.0, 0.7, True)):
        qp = Qp(steep, np.array([1e6, 0.0]), np.full(2, lower), np.full(2, 0.6 if lower > 0.6 else 1.0),
                (RowBlock(np.array([[1.0, 1.0]]), np.array([bound])),))
        before = [array.copy() for array in (qp.solver_hessian, qp.constraints, qp.upper_bounds, qp.lower_bounds,
                                             qp.senses)]
        assert constraints_infeasible(qp) is infeasible
        for was, now in zip(before, (qp.solver_hessian, qp.constraints, qp.upper_bounds, qp.lower_bounds, qp.senses)):
            np.testing.assert_array_equal(now, was)


def test_clarabel_almost_proving_infeasibility_leaves_a_relaxed_program_to_osqp(monkeypatch):
    """Drake reports Clarabel's AlmostPrimalInfeasible (a certificate at its reduced tolerances) as
    infeasible, as it does PrimalInfeasible: only the latter ends the relaxed reference path."""
    from pydrake.solvers import SolutionResult

    class Details:
        status = "AlmostPrimalInfeasible"

    class AlmostInfeasible:
        def is_success(self):
            return False

        def get_solution_result(self):
            return SolutionResult.kInfeasibleConstraints

        def get_solver_details(self):
            return Details()
    qp = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    cascade = SolverCascade(solver="osqp")
    clarabel = type("Clarabel", (), {"Solve": lambda self, program: AlmostInfeasible()})
    monkeypatch.setattr(cascade, "_clarabel", clarabel())
    np.testing.assert_allclose(cascade.solve(Program(qp), np.zeros(2), relaxed=True), [0.5, 0.5], atol=1e-6)
    Details.status = "PrimalInfeasible"
    assert cascade.solve(Program(qp), np.zeros(2), relaxed=True) is None


def test_a_relaxed_verdict_of_infeasibility_the_constraints_confirm_has_no_solution(monkeypatch):
    """DAQP's verdict on a relaxed program that has no point stands, without the reference path;
    on one that has, the reference path solves it (`test_a_relaxed_programs_verdict_...`)."""
    qp = Qp(np.eye(2), np.zeros(2), np.full(2, -1.0), np.full(2, 1.0),
            (RowBlock(np.array([[1.0, 1.0]]), np.array([-3.0])),))
    answers(monkeypatch, lambda *_: dense_qp.DenseSolution(None, True, 1))

    def no_reference(*args, **kwargs):
        raise AssertionError("the reference path was called")
    monkeypatch.setattr(SolverCascade, "reference", no_reference)
    assert SolverCascade().solve(Program(qp), np.zeros(2), relaxed=True) is None


def test_numbers_daqp_refuses_give_no_answer_not_the_last_ones():
    """A Hessian DAQP takes for not positive definite (a pivot of 1e-14 beside 2e3) makes its
    model's update fail, after which DAQP would solve on with the numbers before: the model gives
    no answer and is set up afresh for the next numbers, whose optimum it then finds."""
    rows = (RowBlock(np.array([[1.0, 1.0]]), np.array([0.5])),)
    qp = Qp(np.diag([2e3, 1.0]), -np.ones(2), np.full(2, -1.0), np.full(2, 1.0), rows)
    model = DaqpModel(qp)
    assert model.solve().certified
    qp.write(np.diag([2e3, 1e-14]), -np.ones(2), np.full(2, -1.0), np.full(2, 1.0), rows)
    refused = model.solve()
    assert refused.x is None and not refused.infeasible and model._model is None
    assert model.solve().certified is False  # a fresh setup refuses the same numbers too
    qp.write(np.diag([2e3, 1.0]), -np.ones(2), np.full(2, -1.0), np.full(2, 1.0), rows)
    assert model.solve().certified
    qp.write(np.diag([2e3, 1e-14]), -np.ones(2), np.full(2, -1.0), np.full(2, 1.0), rows)
    assert model.solve(warm=False).x is None and model._model is None  # the update from no active set
    qp.write(np.diag([2e3, 2.0]), -np.ones(2), np.full(2, -1.0), np.full(2, 1.0), rows)
    again = model.solve()
    # min 1e3 x₀² + x₁² − x₀ − x₁ with x₀ + x₁ ≤ 0.5: x₁ = 0.5 − x₀, 2e3 x₀ − 1 = 2 x₁ − 1 → x₀ = 1/2002
    assert again.certified
    np.testing.assert_allclose(again.x, [1 / 2002, 0.5 - 1 / 2002], rtol=1e-12)


def test_a_retrys_verdict_of_infeasibility_is_no_verdict(monkeypatch):
    """The retry at RETRY_CURVATURE follows an x of DAQP's (here one that misses the box): its
    claim of infeasibility is not taken even where the constraints check would agree, and the
    reference path solves the program."""
    qp = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    outside = np.array([0.9, 0.9])
    answers(monkeypatch, lambda curvature, warm: (dense_qp.DenseSolution(None, True, 1)
                                                  if curvature == dense_qp.RETRY_CURVATURE
                                                  else dense_qp.DenseSolution(outside, False, 1)))
    monkeypatch.setattr("stc_drake.planning.solvers.constraints_infeasible", lambda qp: True)
    np.testing.assert_allclose(SolverCascade().solve(Program(qp), np.zeros(2), relaxed=True), [0.5, 0.5], atol=1e-6)
