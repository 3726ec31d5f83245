"""A period's Qp solved on its own numbers by DAQP, a dense dual active-set solver.

The Qps of a period are small and dense (tens of variables, a few hundred rows), which is
what an active-set method is made for: DAQP solves them exactly, in a few dozen
factorisation updates, where OSQP's first-order iterations need hundreds to thousands for
the same accuracy. `solve_dense` hands it the Qp's box, rows and task as they are, with no
Drake MathematicalProgram in between; `SolverCascade` (in `programs`) checks the answer
against the Qp's constraints and falls back to OSQP and Clarabel on the program when DAQP
fails.

The dense method's work grows with the cube of the variables: on 193 (the ground's full
split on a 29-vertex polygon, before its other loads were eliminated) DAQP takes as long as
OSQP and misses rows by centimetres. Qps of more than DENSE_SIZE_LIMIT variables therefore
go straight to the reference path; with at most five ground variables per point (n − 2 on
up to seven supports, three from eight on), a period's Qps stay under it on any polygon (31
variables on a 30-vertex one).

DAQP asks for a positive definite Hessian. The variables a Qp's cost leaves flat (how the
ground's forces are split, the least-tipping stop's bound) get the small curvature
FLAT_CURVATURE: among the splits that meet the rows it picks the one of least norm. Its size
is a compromise. A larger one trades the command's cost against the split's norm (1e-6 moves
TIAGo's relaxed commands by 0.2 rad/s); a smaller one costs DAQP's factorisation digits in
proportion (1e-10 misses a bound by 2e-6). At 1e-8 the commands of the programs with the task
agree with OSQP's to 4e-10 rad/s on the reference robot and TIAGo, but the relaxed programs,
whose cost is nearly flat wherever the task does not look, would still move by 3e-2 rad/s.

Where no flat variable has a linear cost and no active bound or row acts on one, the
curvature acts on nothing: those variables are 0 at DAQP's optimum, whose KKT conditions are
then the Qp's own, and the answer is certified where every bound and row holds to
KKT_TOLERANCE (DAQP itself leaves out a row it misses by less than its primal tolerance,
1e-6). That is most programs: their flat variables, the ground's splits, are free where no
ground row binds. Elsewhere DAQP's answer is `polish`ed: on its active set, the KKT system of
the Qp as given (flat variables flat) is solved, and the answer is certified the exact optimum
where the system, the multipliers' signs and every row hold to KKT_TOLERANCE.

`SolverCascade` takes an uncertified answer for a main or stop program. A relaxed program
without a certified answer is solved once more at the curvature RETRY_CURVATURE: its answer
is nearer the flat optimum, so that its active set is more often the optimum's, and what the
polish certifies is exact whatever the curvature's digits cost. Only a relaxed program
uncertified twice goes to the reference path. `tests/simulation/test_solver_agreement.py`
holds DAQP to the reference path on the programs of real periods.
"""

from dataclasses import dataclass
from typing import TYPE_CHECKING

import daqp
import numpy as np

if TYPE_CHECKING:  # `programs` solves through this module
    from stc_drake.planning.programs import Qp

DENSE_SIZE_LIMIT = 64  # variables: larger Qps go to the reference path
FLAT_CURVATURE = 1e-8  # the cost's curvature given to a variable it leaves flat (per unit²)
RETRY_CURVATURE = 1e-10  # the curvature of a relaxed program's second try, where the first is not certified
KKT_TOLERANCE = 1e-9  # how nearly a polished optimum meets its KKT conditions, of each part's own scale
DAQP_INFINITY = 1e30  # DAQP's bound for "none"
DAQP_EQUALITY = 5  # DAQP's sense of a row that holds with equality
DAQP_SOLVED = 1  # DAQP's exit flag of an optimal solution
DAQP_INFEASIBLE = -1  # its exit flag of a program proven infeasible


@dataclass(frozen=True)
class DenseSolution:
    """What DAQP made of a Qp.

    Attributes:
        x: The solution (qp.size entries), or None when DAQP found none.
        infeasible: Whether DAQP proved the Qp infeasible (else a missing x is a failure).
        iterations: How many active-set iterations it took.
        certified: Whether x is the exact optimum of the Qp as given (`polish`): the KKT
            conditions on DAQP's active set hold to KKT_TOLERANCE. Else x solves the Qp
            with its flat variables curved.
    """

    x: np.ndarray | None
    infeasible: bool
    iterations: int
    certified: bool = False


@dataclass(frozen=True)
class DaqpProblem:
    """A Qp laid out as DAQP takes it.

    Attributes:
        hessian: The Hessian, symmetrised, with FLAT_CURVATURE (or another) on its flat variables.
        gradient: The gradient.
        matrix: The rows after the box: the Qp's rows, then the task (zero on the auxiliaries).
        upper: The upper bounds of the box, then of the rows (DAQP_INFINITY for none).
        lower: The lower bounds, likewise.
        senses: DAQP's sense of each bound and row (DAQP_EQUALITY on the task's).
        flat: Which variables the Qp's Hessian leaves flat.
    """

    hessian: np.ndarray
    gradient: np.ndarray
    matrix: np.ndarray
    upper: np.ndarray
    lower: np.ndarray
    senses: np.ndarray
    flat: np.ndarray

    @classmethod
    def of(cls, qp: "Qp", flat_curvature: float = FLAT_CURVATURE) -> "DaqpProblem":
        """The DaqpProblem of `qp`, its flat variables given `flat_curvature` (per unit²)."""
        size = qp.size
        hessian = 0.5 * (qp.hessian + qp.hessian.T)
        flat = ~hessian.any(axis=0)
        if flat.any():
            hessian[flat, flat] = flat_curvature
        matrices, uppers, lowers, senses = [], [qp.upper], [qp.lower], [np.zeros(size, dtype=np.int32)]
        rows = qp.rows
        if rows is not None:
            G, h = rows
            matrices.append(G)
            uppers.append(h)
            lowers.append(np.full(h.size, -DAQP_INFINITY))
            senses.append(np.zeros(h.size, dtype=np.int32))
        if qp.task is not None:
            J, b = qp.task
            matrices.append(np.concatenate([J, np.zeros((J.shape[0], size - J.shape[1]))], axis=1))
            uppers.append(b)
            lowers.append(b)
            senses.append(np.full(b.size, DAQP_EQUALITY, dtype=np.int32))
        matrix = np.concatenate(matrices) if matrices else np.zeros((0, size))
        return cls(hessian, qp.gradient, matrix, np.minimum(np.concatenate(uppers), DAQP_INFINITY),
                   np.maximum(np.concatenate(lowers), -DAQP_INFINITY), np.concatenate(senses), flat)

    def solve(self):
        """DAQP's (x, objective, exit flag, info) for this problem, its proximal term off."""
        return daqp.solve(self.hessian, self.gradient, self.matrix, self.upper, self.lower, self.senses, eps_prox=0.0)


def solve_dense(qp: "Qp", flat_curvature: float = FLAT_CURVATURE) -> DenseSolution:
    """The solution of `qp` by DAQP (module docstring).

    Args:
        qp: The Qp.
        flat_curvature: The curvature given to the variables its cost leaves flat (per unit²).

    Returns:
        The DenseSolution; its x is not yet checked against the Qp's constraints.
    """
    problem = DaqpProblem.of(qp, flat_curvature)
    x, _, flag, info = problem.solve()
    if flag != DAQP_SOLVED or not np.isfinite(x).all():
        return DenseSolution(None, flag == DAQP_INFEASIBLE, int(info["iterations"]))
    x, multipliers, iterations = np.asarray(x), np.asarray(info["lam"]), int(info["iterations"])
    matrix, upper, lower = problem.matrix, problem.upper, problem.lower
    if not _curvature_acts(problem.flat, qp.gradient, matrix, multipliers):
        return DenseSolution(x, False, iterations, certified=_within_bounds(x, matrix, upper, lower))
    polished = polish(qp, x, matrix, upper, lower, multipliers)
    if polished is None:
        return DenseSolution(x, False, iterations)
    return DenseSolution(polished, False, iterations, certified=True)


def _curvature_acts(flat, gradient, rows, multipliers):
    """Whether the curvature DAQP gave the `flat` variables can have moved its optimum off the
    Qp's own: where one has a cost's gradient (a linear cost, which only a constraint bounds),
    or an active bound or row acts on one. Else they are 0 at DAQP's optimum (costless, in no
    active constraint, least norm), so that its KKT conditions are the Qp's.

    Args:
        flat: Which variables the Qp's Hessian leaves flat.
        gradient: The Qp's gradient.
        rows: The constraint rows after the box, in DAQP's order.
        multipliers: DAQP's multiplier of each bound and row.
    """
    if not flat.any():
        return False
    size = flat.size
    return bool(gradient[flat].any() or multipliers[:size][flat].any()
                or rows[np.flatnonzero(multipliers[size:])][:, flat].any())


def polish(qp: "Qp", start: np.ndarray, rows: np.ndarray, upper: np.ndarray, lower: np.ndarray,
           multipliers: np.ndarray) -> np.ndarray | None:
    """The exact optimum of `qp` on an active set, or None where that set does not give one.

    The constraints with a non-zero multiplier hold with equality, each at the bound its sign
    names, and the KKT system H x + g + Aᵀμ = 0, A x = b on them is solved for every variable
    but the costless ones no active constraint touches (they keep their value in `start`;
    without them the system is seldom singular, and where it is, the least-squares correction of
    `start` solves it, leaving the split the active rows do not fix where DAQP put it). The answer
    is the optimum when the system holds to KKT_TOLERANCE, every multiplier has its sign and
    every constraint holds to KKT_TOLERANCE: the KKT conditions of a convex QP.

    Args:
        qp: The Qp.
        start: DAQP's solution (qp.size entries).
        rows: The constraint rows after the box: the Qp's rows and the task, in DAQP's order.
        upper: The upper bounds of the box, then of the rows.
        lower: The lower bounds, likewise.
        multipliers: DAQP's multiplier of each bound and row (positive at an upper bound,
            negative at a lower one).

    Returns:
        x (qp.size entries), or None.
    """
    size = qp.size
    active = np.flatnonzero(multipliers)
    on_box, on_rows = active[active < size], active[active >= size] - size
    matrix = np.zeros((active.size, size))
    matrix[np.arange(on_box.size), on_box] = 1.0
    matrix[on_box.size:] = rows[on_rows]
    at_upper = multipliers[active] > 0
    bound = np.where(at_upper, upper[active], lower[active])
    equality = upper[active] == lower[active]
    solved = qp.hessian.any(axis=0) | matrix.any(axis=0) | (qp.gradient != 0)
    count, kept = active.size, int(np.count_nonzero(solved))
    kkt = np.zeros((kept + count, kept + count))
    kkt[:kept, :kept] = qp.hessian[solved][:, solved]
    kkt[:kept, kept:] = matrix[:, solved].T
    kkt[kept:, :kept] = matrix[:, solved]
    right = np.concatenate([-qp.gradient[solved], bound])
    # Each part of the KKT conditions to its own scale: the stationarity to the cost's
    # gradient (a steep slack price is 1e3 or more), the constraints to their bounds.
    stationarity = KKT_TOLERANCE * max(1.0, float(np.max(np.abs(qp.gradient), initial=0.0)))
    feasibility = KKT_TOLERANCE * np.maximum(1.0, np.abs(bound))  # each constraint its own

    def holds(solution):
        residual = np.abs(kkt @ solution - right)
        return bool((residual[:kept] <= stationarity).all() and (residual[kept:] <= feasibility).all())

    solution = _solved(kkt, right)
    if not holds(solution):  # NaN too
        # Singular: flat variables the active rows leave free. The least-squares correction of
        # DAQP's answer keeps them where DAQP put them, inside the rows it left inactive (the
        # least-norm solution of the system itself may take them out).
        guess = np.concatenate([start[solved], multipliers[active]])
        solution = guess + np.linalg.lstsq(kkt, right - kkt @ guess, rcond=None)[0]
        if not holds(solution):
            return None
    x = start.copy()
    x[solved], mu = solution[:kept], solution[kept:]
    sign = KKT_TOLERANCE * max(1.0, float(np.max(np.abs(mu), initial=0.0)))
    if np.any(~equality & np.where(at_upper, mu < -sign, mu > sign)):
        return None
    return x if _within_bounds(x, rows, upper, lower) else None


def _within_bounds(x, rows, upper, lower):
    """Whether x meets the box and the rows to KKT_TOLERANCE of each bound's own scale."""
    values = np.concatenate([x, rows @ x])
    slack = KKT_TOLERANCE * np.maximum(1.0, np.minimum(np.abs(np.concatenate([upper, lower])), 1.0 / KKT_TOLERANCE))
    return not ((values > upper + slack[:upper.size]).any() or (values < lower - slack[upper.size:]).any())


def _solved(matrix, right):
    """matrix⁻¹ right, or NaN where the matrix is singular."""
    try:
        return np.linalg.solve(matrix, right)
    except np.linalg.LinAlgError:
        return np.full(right.size, np.nan)
