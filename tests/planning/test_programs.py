"""Qp as data: the blocks' own variables, and which row families bind at a solution."""

import numpy as np

from stc_drake.planning.programs import JOINT_LIMITS, Program, Qp, RowBlock, SlackPrice, SolverCascade


def test_a_blocks_own_variables_become_variables_of_the_program():
    """min ‖v‖² with v ≥ 1 − w, w ≤ 0.25 (w the block's own): the solution is v = 0.75, w = 0.25."""
    block = RowBlock(np.array([[-1.0, -1.0], [0.0, 1.0]]), np.array([-1.0, 0.25]), auxiliary=1, family="own")
    qp = Qp(2.0 * np.eye(1), np.zeros(1), np.array([-10.0]), np.array([10.0]), (block,)).with_auxiliaries()
    assert qp.size == 2 and qp.lower[1] == -np.inf and qp.hessian[1, 1] == 0.0
    x = SolverCascade().solve(Program(with_task=False), qp, np.zeros(2))
    np.testing.assert_allclose(x, [0.75, 0.25], atol=1e-6)
    assert qp.binding(x) == {"own"}


def test_blocks_and_slacks_keep_their_order():
    """Two blocks with own variables and one slack: x = (v, w_a, w_b, σ), each block on its own."""
    a = RowBlock(np.array([[1.0, 1.0]]), np.array([1.0]), auxiliary=1, family="a")
    b = RowBlock(np.array([[1.0, 2.0]]), np.array([2.0]), SlackPrice(1.0, 1.0), auxiliary=1, family="b")
    qp = Qp(np.eye(1), np.zeros(1), np.array([-1.0]), np.array([1.0]), (a, b)).with_auxiliaries().with_slacks()
    G, h = qp.rows
    np.testing.assert_array_equal(G, [[1.0, 1.0, 0.0, 0.0], [1.0, 0.0, 2.0, -1.0]])
    np.testing.assert_array_equal(h, [1.0, 2.0])


def test_the_grown_rows_are_the_grown_blocks_one_below_the_other():
    """with_auxiliaries lays the rows out once: its `rows` are what stacking its blocks gives,
    an empty block and a block without own variables among them, each block in its columns."""
    a = RowBlock(np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]), np.array([1.0, 2.0]), auxiliary=1, family="a")
    empty = RowBlock(np.zeros((0, 2)), np.zeros(0), family="empty")
    b = RowBlock(np.array([[7.0, 8.0, 9.0, 10.0]]), np.array([3.0]), auxiliary=2, family="b")
    plain = RowBlock(np.array([[11.0, 12.0]]), np.array([4.0]), family="plain")
    qp = Qp(np.eye(2), np.zeros(2), -np.ones(2), np.ones(2), (a, empty, b, plain)).with_auxiliaries()
    G, h = qp.rows
    np.testing.assert_array_equal(G, [[1.0, 2.0, 3.0, 0.0, 0.0], [4.0, 5.0, 6.0, 0.0, 0.0],
                                      [7.0, 8.0, 0.0, 9.0, 10.0], [11.0, 12.0, 0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(h, [1.0, 2.0, 3.0, 4.0])
    restacked = Qp(qp.hessian, qp.gradient, qp.lower, qp.upper, qp.blocks).rows
    np.testing.assert_array_equal(G, restacked[0])
    np.testing.assert_array_equal(h, restacked[1])
    assert qp.row_families == ("a", "a", "b", "plain")


def test_binding_names_the_families_met_with_equality_and_the_box():
    rows = RowBlock(np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([1.0, 5.0]), family=("zmp", "traction"))
    qp = Qp(np.eye(2), np.zeros(2), np.array([-2.0, -2.0]), np.array([2.0, 2.0]), (rows,))
    assert qp.binding(np.array([1.0, 0.0])) == {"zmp"}
    assert qp.binding(np.array([0.5, 2.0])) == {JOINT_LIMITS}
    assert qp.binding(np.array([0.5, 0.0])) == set()
