"""A Qp laid out once: the blocks' own variables and slacks, a period's numbers written in
place, and which row families bind at a solution."""

import numpy as np
import pytest

from stc_drake.planning.qp import JOINT_LIMITS, SOLVER_INFINITY, Qp, RowBlock, SlackPrice
from stc_drake.planning.solvers import Program, SolverCascade


def test_a_blocks_own_variables_become_variables_of_the_program():
    """min ‖v‖² with v ≥ 1 − w, w ≤ 0.25 (w the block's own): the solution is v = 0.75, w = 0.25."""
    block = RowBlock(np.array([[-1.0], [0.0]]), np.array([-1.0, 0.25]), auxiliary=np.array([[-1.0], [1.0]]),
                     family="own")
    qp = Qp(2.0 * np.eye(1), np.zeros(1), np.array([-10.0]), np.array([10.0]), (block,))
    assert qp.size == 2 and qp.lower[1] == -SOLVER_INFINITY and qp.hessian[1, 1] == 0.0 and qp.flat.tolist() == [
        False, True]
    x = SolverCascade().solve(Program(qp), np.zeros(2))
    np.testing.assert_allclose(x, [0.75, 0.25], atol=1e-9)
    assert qp.binding(x) == {"own"}


def test_blocks_own_variables_and_slacks_keep_their_order():
    """Two blocks with own variables, one with a slack, one plain: x = (v, w_a, w_b, σ), each
    block in its own columns, the slack's price in the cost."""
    a = RowBlock(np.array([[1.0, 2.0], [4.0, 5.0]]), np.array([1.0, 2.0]), auxiliary=np.array([[3.0], [6.0]]),
                 family="a")
    empty = RowBlock(np.zeros((0, 2)), np.zeros(0), family="empty")
    b = RowBlock(np.array([[7.0, 8.0]]), np.array([3.0]), SlackPrice(5.0, 2.0), auxiliary=np.array([[9.0, 10.0]]),
                 family="b")
    plain = RowBlock(np.array([[11.0, 12.0]]), np.array([4.0]), family="plain")
    qp = Qp(np.eye(2), np.zeros(2), -np.ones(2), np.ones(2), (a, empty, b, plain), slacks=True)
    np.testing.assert_array_equal(qp.matrix, [[1.0, 2.0, 3.0, 0.0, 0.0, 0.0], [4.0, 5.0, 6.0, 0.0, 0.0, 0.0],
                                              [7.0, 8.0, 0.0, 9.0, 10.0, -1.0], [11.0, 12.0, 0.0, 0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(qp.bound, [1.0, 2.0, 3.0, 4.0])
    assert qp.families == ("a", "a", "b", "plain")
    assert qp.hessian[5, 5] == 4.0 and qp.gradient[5] == 5.0 and qp.lower[5] == 0.0
    without = Qp(np.eye(2), np.zeros(2), -np.ones(2), np.ones(2), (a, empty, b, plain))
    assert without.size == 5  # no slacks unless asked for


def test_a_period_written_in_place_is_the_qp_made_afresh():
    """`write` puts new numbers of the same shape into the same arrays: the same Qp as one made
    from them, the own variables' columns kept; a task's bound goes to both of its sides."""
    rng = np.random.default_rng(2)
    own = rng.normal(size=(4, 2))

    def numbers():
        blocks = (RowBlock(rng.normal(size=(4, 3)), rng.normal(size=4), auxiliary=own, family="a"),
                  RowBlock(rng.normal(size=(2, 3)), rng.normal(size=2), family="b"))
        root = rng.normal(size=(3, 3))
        return (root @ root.T, rng.normal(size=3), -rng.uniform(1, 2, 3), rng.uniform(1, 2, 3), blocks,
                (rng.normal(size=(2, 3)), rng.normal(size=2)))

    first = numbers()
    qp = Qp(*first)
    arrays = qp.constraints, qp.upper_bounds
    second = numbers()
    assert qp.fits(second[4], second[5])
    qp.write(*second)
    fresh = Qp(*second)
    assert qp.constraints is arrays[0] and qp.upper_bounds is arrays[1]
    for name in ("hessian", "solver_hessian", "gradient", "constraints", "upper_bounds", "lower_bounds", "senses"):
        np.testing.assert_array_equal(getattr(qp, name), getattr(fresh, name), err_msg=name)
    assert not qp.fits(second[4][:1], second[5])


def test_the_hessian_is_symmetrised():
    qp = Qp(np.array([[2.0, 1.0], [0.0, 2.0]]), np.zeros(2), -np.ones(2), np.ones(2))
    np.testing.assert_array_equal(qp.hessian, [[2.0, 0.5], [0.5, 2.0]])


def test_binding_names_the_families_met_with_equality_and_the_box():
    rows = RowBlock(np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([1.0, 5.0]), family=("zmp", "traction"))
    qp = Qp(np.eye(2), np.zeros(2), np.array([-2.0, -2.0]), np.array([2.0, 2.0]), (rows,))
    assert qp.binding(np.array([1.0, 0.0])) == {"zmp"}
    assert qp.binding(np.array([0.5, 2.0])) == {JOINT_LIMITS}
    assert qp.binding(np.array([0.5, 0.0])) == set()


def test_a_slack_at_zero_is_not_a_joint_limit():
    """The box of the joint limits is the command's: a relaxed program's slack at its bound 0, or a
    split at its own, does not make the joint limits bind."""
    block = RowBlock(np.array([[1.0, 0.0]]), np.array([1.0]), SlackPrice(1.0, 1.0), auxiliary=np.array([[1.0]]),
                     family="rows")
    qp = Qp(np.eye(2), np.zeros(2), -np.ones(2), np.ones(2), (block,), slacks=True)
    assert qp.size == 4
    assert qp.binding(np.array([0.5, 0.0, 0.0, 0.0])) == set()


@pytest.mark.parametrize("x, met", [([0.3, 0.3], True), ([0.6, 0.6], False), ([np.nan, 0.0], False),
                                    ([0.2, 0.4], False), ([-1.5, -1.5], False)])
def test_met_by_checks_the_box_the_rows_and_the_task_each_on_its_own(x, met):
    """The row x₀ + x₁ ≤ 1, the task x₀ = x₁ and the box [−1, 1]²: (0.6, 0.6) misses the row alone,
    (0.2, 0.4) the task alone, (−1.5, −1.5) the box alone."""
    rows = RowBlock(np.array([[1.0, 1.0]]), np.array([1.0]))
    qp = Qp(np.eye(2), np.zeros(2), -np.ones(2), np.ones(2), (rows,), (np.array([[1.0, -1.0]]), np.array([0.0])))
    assert qp.met_by(np.array(x)) == met


def test_new_own_columns_are_written_and_watched():
    """A block whose own variables' columns change from one period to the next (another array):
    the Qp takes them, and what DAQP's certificate watches (the rows on a flat variable) follows."""
    on_split = np.array([[1.0], [0.0]])
    block = RowBlock(np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([1.0, 1.0]), auxiliary=on_split)
    qp = Qp(np.eye(2), np.zeros(2), -np.ones(2), np.ones(2), (block,))
    assert qp.flat_watch.tolist() == [2, 3]  # the own variable's bound, and the first row
    qp.write(np.eye(2), np.zeros(2), -np.ones(2), np.ones(2), (block._replace(auxiliary=np.array([[0.0], [2.0]])),))
    np.testing.assert_array_equal(qp.matrix[:, 2], [0.0, 2.0])
    assert qp.flat_watch.tolist() == [2, 4]


def test_a_copy_is_a_qp_of_its_own():
    """A deep copy's arrays and views are its own: writing one leaves the other as it was."""
    import copy
    on_split = np.array([[1.0]])
    block = RowBlock(np.array([[1.0, 1.0]]), np.array([1.0]), auxiliary=on_split)
    qp = Qp(np.eye(2), np.zeros(2), -np.ones(2), np.ones(2), (block,), (np.array([[1.0, 0.0]]), np.array([0.5])))
    copied, sevens = copy.deepcopy(qp), np.array([[7.0]])
    copied.write(2.0 * np.eye(2), np.ones(2), -np.ones(2), np.ones(2),
                 (block._replace(bound=np.array([3.0]), auxiliary=sevens),), (np.array([[0.0, 1.0]]), np.array([0.25])))
    assert qp.bound[0] == 1.0 and qp.matrix[0, 2] == 1.0 and qp.task[1][0] == 0.5 and qp.hessian[0, 0] == 1.0
    assert copied.bound[0] == 3.0 and copied.matrix[0, 2] == 7.0 and copied.task[1][0] == 0.25
    assert copied.lower_bounds[-1] == 0.25  # the task's both sides, in the copy's own arrays
    qp.write(np.eye(2), np.zeros(2), -np.ones(2), np.ones(2), (block._replace(auxiliary=sevens),),
             (np.array([[1.0, 0.0]]), np.array([0.5])))
    assert qp.matrix[0, 2] == 7.0  # the original writes what it has not written, whatever the copy wrote


def test_a_block_with_no_own_columns_before_one_with_them_leaves_their_columns_in_place():
    """A block whose auxiliary has no columns (a ground family on a polygon the command alone
    fixes) before one with two: rewritten, the second's columns hold its new auxiliary."""
    def blocks(auxiliary):
        return (RowBlock(np.array([[1.0, 0.0]]), np.array([1.0]), auxiliary=np.zeros((1, 0))),
                RowBlock(np.array([[0.0, 1.0]]), np.array([1.0]), auxiliary=auxiliary))
    qp = Qp(np.eye(2), np.zeros(2), -np.ones(2), np.ones(2), blocks(np.array([[1.0, 2.0]])))
    assert qp.size == 4
    qp.write(np.eye(2), np.zeros(2), -np.ones(2), np.ones(2), blocks(np.array([[3.0, 4.0]])))
    np.testing.assert_array_equal(qp.constraints, [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 3.0, 4.0]])
