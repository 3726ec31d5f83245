"""A period's Qp solved on its own numbers by DAQP, a dense dual active-set solver.

The Qps of a period are small and dense (tens of variables, a few hundred rows), which is
what an active-set method is made for: DAQP solves them exactly, in a few dozen
factorisation updates, where OSQP's first-order iterations need hundreds to thousands for
the same accuracy. A `Qp` is laid out as DAQP takes it, so that `DaqpModel` hands DAQP its
arrays as they are, with no Drake MathematicalProgram in between. A controller keeps one
DaqpModel per program: set up at its first solve, updated in place at every solve after, and
started from the active set of its last solve, which a period later is most often the
optimum's or near it. The optimum does not depend on where DAQP starts (every Qp here is
strictly convex once its flat variables are curved), only the number of iterations does, and
a warm solve that fails or is not certified is done again from scratch. `SolverCascade` (in
`solvers`) checks the answer against the Qp's constraints and falls back to OSQP and
Clarabel when DAQP fails.

The dense method's work grows with the cube of the variables; with at most five ground
variables per point (n − 2 on up to seven supports, three from eight on), a period's Qps
stay small on any polygon (31 variables on a 30-vertex one, each payload model's points apart).
There is no limit on the size: a larger Qp is solved the same way, and checked the same way.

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

DAQP 0.11's settings here are measured on the relaxed programs of real periods (`eps_prox` 0
throughout, as DAQP 0.7 was used). Its setup refuses their Hessian, as not positive definite,
with the flat variables at 1e-8 under its default `zero_tol` of 1e-11, and takes it at
ZERO_TOLERANCE. Where a pivot of its active set's factors falls below `refactor_tol` (1e-9),
DAQP 0.11 refactors them in another order; the flat variables give such pivots by design, and
on relaxed programs that repair can end in a verdict of infeasibility that is false (Clarabel
solves them, DAQP 0.7 did in 83 steps), so that `refactor_tol` is 0: the factors are updated as
DAQP 0.7 updated them. Its pivot tolerance (1e-8, against 0.7's 1e-6) lets a persistent model
take the same relaxed programs for infeasible, so that it is 0.7's, and so is the step limit
(1000, against 10000), after which the reference path takes over. A model whose update DAQP
refuses gives no answer and is set up afresh at its next solve: DAQP's solve after a refused
update reports success with an x that is the optimum of neither the numbers before nor the new.

DAQP's verdict of infeasibility is not proof: on steep slack prices DAQP 0.11 gives it for some
relaxed programs that have a solution (one period of the pushed `carry_payload` run of
`tests/simulation/test_physical_limits.py`, which tips over if it is believed). Infeasibility is
a matter of the constraints alone, so `constraints_infeasible` asks DAQP again for the least-norm
x that meets them, on a cost that is the identity: where that too finds none the verdict stands.
On 20 soak scenarios Clarabel confirms every one of the 17,636 verdicts that stood
(`tests/regression/solver_paths.py --every 50`), and it refuted the pushed run's false one (its
x meets every row). It is a second opinion of DAQP's, not a certificate (DAQP gives none).

`SolverCascade` takes an uncertified answer for a main or stop program. A relaxed program
without a certified answer is solved once more at the curvature RETRY_CURVATURE: its answer is
nearer the flat optimum, so that its active set is more often the optimum's, and what the polish
certifies is exact whatever the curvature's digits cost. A relaxed program that DAQP fails on,
or certifies at neither curvature, goes to the reference path. With the flat variables at 1e-10
(DAQP 0.7's retry) DAQP 0.11 refuses the relaxed programs' Hessian at any `zero_tol` down to 0,
and takes it from 1.5e-10: RETRY_CURVATURE is 3e-10, twice that. There it certifies 2,900 of the
5,825 relaxed programs of those 20 soak scenarios that it does not certify at FLAT_CURVATURE.
`tests/simulation/test_solver_agreement.py` holds DAQP to the reference path on the programs of
real periods.
"""

from typing import NamedTuple

import daqp
import numpy as np

from stc_drake.planning.qp import Qp

FLAT_CURVATURE = 1e-8  # the cost's curvature given to a variable it leaves flat (per unit²)
RETRY_CURVATURE = 3e-10  # the curvature of a relaxed program's second try, where the first is not certified
KKT_TOLERANCE = 1e-9  # how nearly a polished optimum meets its KKT conditions, of each part's own scale
ZERO_TOLERANCE = 1e-14  # DAQP's zero_tol, its least pivot of a positive definite Hessian (module docstring)
# No proximal term, no elimination of the task's equalities (the program solved is the Qp as laid out),
# no repair of the factors, and DAQP 0.7's pivot tolerance and step limit (module docstring).
DAQP_SETTINGS = {"eps_prox": 0.0, "eq_reduction": -1, "zero_tol": ZERO_TOLERANCE, "refactor_tol": 0.0,
                 "pivot_tol": 1e-6, "iter_limit": 1000}
DAQP_SOLVED = 1  # DAQP's exit flag of an optimal solution
DAQP_INFEASIBLE = -1  # its exit flag of a program proven infeasible


class DenseSolution(NamedTuple):
    """What DAQP made of a Qp.

    Attributes:
        x: The solution (qp.size entries), or None when DAQP found none.
        infeasible: Whether DAQP proved the Qp infeasible (else a missing x is a failure).
        iterations: How many active-set iterations it took.
        certified: Whether x is the exact optimum of the Qp as given (`polish`): the KKT
            conditions on DAQP's active set hold to KKT_TOLERANCE. Else x solves the Qp
            with its flat variables curved.
        values: The Qp's `values` at x, or None.
    """

    x: np.ndarray | None
    infeasible: bool
    iterations: int
    certified: bool = False
    values: np.ndarray | None = None


class DaqpModel:
    """DAQP's workspace on one laid-out Qp (module docstring): set up at the first solve, updated
    in place at each after, each solve started from the last one's active set unless told not to.

    Args:
        qp: The Qp, whose arrays the workspace reads at every solve (`Qp.write` changes them).
    """

    def __init__(self, qp: Qp):
        self.qp = qp
        self._model = None

    def solve(self, flat_curvature: float = FLAT_CURVATURE, *, warm: bool = True) -> DenseSolution:
        """DAQP's solution of the Qp's present numbers (module docstring).

        Args:
            flat_curvature: The curvature given to the variables its cost leaves flat (per unit²).
            warm: Start from the last solve's active set; else from none.

        Returns:
            The DenseSolution; its x is not yet checked against the Qp's constraints.
        """
        self.qp.curve_flat(flat_curvature)
        x, flag, info = self.daqp_solve(warm=warm)
        return certified_solution(self.qp, x, flag, info)

    def daqp_solve(self, *, warm: bool = True):
        """DAQP's own (x, exit flag, info) on the Qp's arrays as they stand (its flat variables
        curved already): set up at the first call, updated in place after."""
        qp = self.qp
        arrays = (qp.solver_hessian, qp.gradient, qp.constraints, qp.upper_bounds, qp.lower_bounds)
        if self._model is None:
            model = daqp.Model()
            model.settings = DAQP_SETTINGS
            flag, _ = model.setup(*arrays, qp.senses)
            if flag < 0:
                return None, flag, {"iterations": 0}
            self._model = model
        else:
            flag = self._model.update(*arrays) if warm else self._model.update(*arrays, sense=qp.senses)
            if flag < 0:  # DAQP refused the numbers (a Hessian it takes for not positive definite) and
                self._model = None  # would answer anyway (module docstring): set up afresh at the next solve
                return None, flag, {"iterations": 0}
        x, _, flag, info = self._model.solve()
        return x, flag, info


def solve_dense(qp: Qp, flat_curvature: float = FLAT_CURVATURE) -> DenseSolution:
    """The solution of `qp` by DAQP from no active set (module docstring).

    Args:
        qp: The Qp.
        flat_curvature: The curvature given to the variables its cost leaves flat (per unit²).

    Returns:
        The DenseSolution; its x is not yet checked against the Qp's constraints.
    """
    return DaqpModel(qp).solve(flat_curvature, warm=False)


def constraints_infeasible(qp: Qp) -> bool:
    """Whether DAQP finds that no x meets `qp`'s box, rows and task, solving for the least-norm
    such x (cost ½|x|²): a verdict on the constraints alone, which is what infeasibility is,
    without the steep slack prices and flat variables of the Qp's own cost (module docstring)."""
    model = daqp.Model()
    model.settings = DAQP_SETTINGS
    flag, _ = model.setup(np.eye(qp.size), np.zeros(qp.size), qp.constraints, qp.upper_bounds, qp.lower_bounds,
                          qp.senses)
    if flag >= 0:
        _, _, flag, _ = model.solve()
    return flag == DAQP_INFEASIBLE  # its setup too says so of crossed bounds


def certified_solution(qp: Qp, x, flag: int, info: dict) -> DenseSolution:
    """The DenseSolution of DAQP's answer (x, exit flag, info) on `qp`: certified where it is the
    Qp's own optimum as it stands, or as `polish` makes it, else not.

    The curvature DAQP gave the flat variables can have moved its optimum off the Qp's own where
    one has a cost's gradient (a linear cost, which only a constraint bounds), or an active bound
    or row acts on one (`Qp.flat_watch`). Else they are 0 at DAQP's optimum (costless, in no
    active constraint, least norm), so that its KKT conditions are the Qp's, and the answer is
    certified where it meets every bound and row to KKT_TOLERANCE.
    """
    iterations = int(info["iterations"])
    if flag != DAQP_SOLVED or x is None or not np.isfinite(x).all():
        return DenseSolution(None, flag == DAQP_INFEASIBLE, iterations)
    multipliers = info["lam"]
    matrix, upper, lower = qp.constraints, qp.upper_bounds, qp.lower_bounds
    if not qp.flat_gradient and not multipliers[qp.flat_watch].any():
        values = matrix @ x
        return DenseSolution(x, False, iterations, _within_bounds(x, values, upper, lower), values)
    polished = polish(qp, x, matrix, upper, lower, multipliers)
    if polished is None:
        return DenseSolution(x, False, iterations)
    return DenseSolution(polished, False, iterations, True)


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
    return x if _within_bounds(x, rows @ x, upper, lower) else None


def _within_bounds(x, values, upper, lower):
    """Whether x (and its rows' `values`) meet the box and the rows to KKT_TOLERANCE of each bound's own scale."""
    values = np.concatenate([x, values])
    slack = KKT_TOLERANCE * np.clip(np.abs(np.concatenate([upper, lower])), 1.0, 1.0 / KKT_TOLERANCE)
    return not ((values > upper + slack[:upper.size]).any() or (values < lower - slack[upper.size:]).any())


def _solved(matrix, right):
    """matrix⁻¹ right, or NaN where the matrix is singular."""
    try:
        return np.linalg.solve(matrix, right)
    except np.linalg.LinAlgError:
        return np.full(right.size, np.nan)
