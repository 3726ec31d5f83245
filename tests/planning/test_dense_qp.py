"""DAQP on a Qp's own numbers: the exact optimum of small QPs, a proof of infeasibility, and the
reference path where it fails."""

import numpy as np
import pytest

from stc_drake.planning import dense_qp, programs
from stc_drake.planning.dense_qp import solve_dense
from stc_drake.planning.programs import Program, Qp, RowBlock, SolverCascade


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
    assert SolverCascade().solve(Program(with_task=False), qp, np.zeros(2)) is None


def test_the_reference_path_takes_over_where_daqp_fails(monkeypatch):
    """DAQP failing (neither solved nor proven infeasible) hands the Qp to OSQP on its program."""
    qp = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    monkeypatch.setattr(programs, "solve_dense", lambda _: dense_qp.DenseSolution(None, False, 0))
    program = Program(with_task=False)
    np.testing.assert_allclose(SolverCascade().solve(program, qp, np.zeros(2)), [0.5, 0.5], atol=1e-6)
    assert program.program is not None  # the program was written for OSQP


def test_a_daqp_answer_that_misses_a_constraint_is_not_used(monkeypatch):
    qp = Qp(np.eye(2), -np.ones(2), np.full(2, -0.5), np.full(2, 0.5))
    monkeypatch.setattr(programs, "solve_dense", lambda _: dense_qp.DenseSolution(np.array([1.0, 1.0]), False, 1))
    np.testing.assert_allclose(SolverCascade().solve(Program(with_task=False), qp, np.zeros(2)), [0.5, 0.5],
                               atol=1e-6)


def test_the_solver_is_checked_by_name():
    with pytest.raises(ValueError, match="daqp, osqp"):
        SolverCascade("qpoases")
