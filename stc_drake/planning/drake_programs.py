"""A laid-out Qp as a Drake MathematicalProgram, for the reference solvers (OSQP, Clarabel).

The program is built in matrix form at the first solve on the reference path, with its
bindings kept, and every later one changes their numbers in place
(`UpdateCoefficients`, `set_bounds`): no symbolic expression, no new program per period.
"""

import numpy as np
from pydrake.solvers import MathematicalProgram

from stc_drake.planning.qp import SOLVER_INFINITY, Qp


class DrakeProgram:
    """The MathematicalProgram of one laid-out Qp: a box on x, the rows G x ≤ h and the task J v = b.

    Args:
        qp: The Qp; `write` copies its present numbers into the program.
    """

    def __init__(self, qp: Qp):
        self.qp = qp
        size, rows = qp.size, qp.bound.size
        self.program = program = MathematicalProgram()
        x = program.NewContinuousVariables(size, "x")
        self._cost = program.AddQuadraticCost(np.eye(size), np.zeros(size), x, is_convex=True)
        self._box = program.AddBoundingBoxConstraint(np.full(size, -np.inf), np.full(size, np.inf), x)
        self._rows = None
        if rows:
            self._rows = program.AddLinearConstraint(np.zeros((rows, size)), np.full(rows, -np.inf), np.zeros(rows), x)
            self._no_lower_bound = np.full(rows, -np.inf)
        self._task = None
        if qp.task is not None:
            J, b = qp.task
            self._task = program.AddLinearEqualityConstraint(np.zeros(J.shape), np.zeros(b.size),
                                                             x[:qp.command_size])

    def write(self) -> MathematicalProgram:
        """The program, holding the Qp's present numbers (its "none" bounds as ±inf)."""
        qp = self.qp
        self._cost.evaluator().UpdateCoefficients(qp.hessian, qp.gradient, 0.0, True)
        self._box.evaluator().set_bounds(_unbounded(qp.lower), _unbounded(qp.upper))
        if self._rows is not None:
            self._rows.evaluator().UpdateCoefficients(qp.matrix, self._no_lower_bound, qp.bound)
        if self._task is not None:
            self._task.evaluator().UpdateCoefficients(*qp.task)
        return self.program


def _unbounded(bound):
    """A laid-out bound with SOLVER_INFINITY read as ±inf."""
    return np.where(bound >= SOLVER_INFINITY, np.inf, np.where(bound <= -SOLVER_INFINITY, -np.inf, bound))
