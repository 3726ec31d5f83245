"""The QPs of one control period as data, the programs that hold them, and the solvers.

A `Qp` is the numbers of one convex QP over x = (v, slacks…):

    minimise ½ xᵀ H x + gᵀ x   subject to   lower ≤ x ≤ upper,  G x ≤ h,  J v = b.

Its rows come in `RowBlock`s, one per family (the stability conditions, the rest
configuration, the obstacle dampers, …); a block may carry a `SlackPrice`, so
that a program that allows it lets the block give way by one slack σ ≥ 0 at the
cost penalty·σ + curvature·σ². A `Program` is a Drake MathematicalProgram of a
fixed shape, built once, whose numbers a `Qp` overwrites; `ProgramSet` holds
the four programs of one row count. `SolverCascade` solves a Qp with DAQP on its
numbers, or the program with OSQP and Clarabel, and accepts only a solution that meets the
Qp's constraints.
"""

import copy
import itertools
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram, OsqpSolver, SolutionResult, SolverOptions

from stc_drake.config.planner import SOLVERS
from stc_drake.planning.dense_qp import DENSE_SIZE_LIMIT, RETRY_CURVATURE, solve_dense

OSQP_OPTIONS = {
    "eps_abs": 1e-7,
    "eps_rel": 1e-7,
    "max_iter": 20000,
    "polishing": True,
    "warm_starting": True,
}
CONSTRAINT_TOLERANCE = 1e-5  # how far a solved QP may miss a constraint, in its own units
BINDING_TOLERANCE = 1e-5  # how near its bound a solution's row counts as binding, in its own units
JOINT_LIMITS = "joint_limits"  # the family of the box: the joint velocity and acceleration limits
ACCEPTED_OSQP_OUTCOMES = (SolutionResult.kSolutionFound, SolutionResult.kIterationLimit)
PROVEN_INFEASIBLE = (SolutionResult.kInfeasibleConstraints, SolutionResult.kInfeasibleOrUnbounded)
DAQP, OSQP = SOLVERS  # DAQP on the Qp's numbers first, the reference path where it fails; or the
# reference path alone: OSQP, then Clarabel, through Drake


@dataclass(frozen=True)
class SlackPrice:
    """What giving way on a block of rows costs: penalty·σ + curvature·σ² for its slack σ ≥ 0.

    Attributes:
        penalty: The cost per unit of σ.
        curvature: The cost per unit of σ².
    """

    penalty: float
    curvature: float


@dataclass(frozen=True)
class RowBlock:
    """Rows matrix·(v, w) ≤ bound of one family, and the SlackPrice at which they may give way.

    Attributes:
        matrix: The rows' matrix (k × (nv + auxiliary)).
        bound: Their bound (k).
        slack: The SlackPrice at which a relaxing program lets them give way (None: they never do).
        auxiliary: How many variables w of the block's own its last columns act on (free and
            costless, e.g. how the ground's forces are split); `Qp.with_auxiliaries` makes them
            variables of the program.
        family: What the rows stand for (e.g. "zmp", "traction"): one name for all, or one per row.
    """

    matrix: np.ndarray
    bound: np.ndarray
    slack: SlackPrice | None = None
    auxiliary: int = 0
    family: str | tuple = ""

    def families(self) -> tuple:
        """The family of each row."""
        return self.family if isinstance(self.family, tuple) else (self.family,) * self.count

    @property
    def count(self) -> int:
        """How many rows the block has."""
        return self.bound.shape[0]


def stacked(blocks: list[RowBlock]) -> tuple[np.ndarray, np.ndarray] | None:
    """(G, h) of the blocks one below the other, or None when they hold no row.

    Args:
        blocks: The RowBlocks, all as wide.

    Returns:
        (G, h) of the rows G v ≤ h of the blocks that have rows, in order; None when none has.
    """
    blocks = [block for block in blocks if block.count]
    if not blocks:
        return None
    return np.vstack([block.matrix for block in blocks]), np.concatenate([block.bound for block in blocks])


@dataclass(frozen=True)
class Qp:
    """The numbers of one QP (module docstring).

    Attributes:
        hessian: H.
        gradient: g.
        lower: The box's lower bound: lower ≤ x ≤ upper.
        upper: Its upper bound.
        blocks: The rows G x ≤ h as RowBlocks (each as wide as x).
        task: The task (J, b) with J v = b on the first entries of x, or None.
    """

    hessian: np.ndarray
    gradient: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    blocks: tuple = ()
    task: tuple | None = None

    @property
    def size(self) -> int:
        """The number of variables."""
        return self.lower.size

    @cached_property
    def rows(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(G, h) of all blocks, or None without rows (stacked once, when first asked for)."""
        return stacked(list(self.blocks))

    @cached_property
    def row_families(self) -> tuple:
        """The family of each row of `rows`, in order."""
        return tuple(itertools.chain.from_iterable(block.families() for block in self.blocks))

    def with_auxiliaries(self) -> "Qp":
        """This Qp with the blocks' own variables (`RowBlock.auxiliary`) as variables of x.

        They come after the Qp's variables, in block order, free and costless; every block
        becomes as wide as the grown x.

        Returns:
            The grown Qp (this one when no block has any).
        """
        sizes = [block.auxiliary for block in self.blocks]
        extra = sum(sizes)
        if not extra:
            return self
        size = self.size
        hessian = np.zeros((size + extra, size + extra))
        hessian[:size, :size] = self.hessian
        # The grown rows are laid out once, one below the other: each block's matrix is its
        # rows of the stack, which is the grown Qp's `rows`.
        stack = np.zeros((sum(block.count for block in self.blocks), size + extra))
        blocks, start, first = [], size, 0
        for block, count in zip(self.blocks, sizes):
            rows = block.bound.shape[0]
            matrix = stack[first:first + rows]
            if count:
                matrix[:, :size] = block.matrix[:, :size]
                matrix[:, start:start + count] = block.matrix[:, size:]
            else:
                matrix[:, :size] = block.matrix
            blocks.append(RowBlock(matrix, block.bound, block.slack, 0, block.family))
            start, first = start + count, first + rows
        grown = Qp(hessian, np.concatenate([self.gradient, np.zeros(extra)]),
                   np.concatenate([self.lower, np.full(extra, -np.inf)]),
                   np.concatenate([self.upper, np.full(extra, np.inf)]), tuple(blocks), self.task)
        if first:  # `rows` made here rather than stacked again (a frozen value's cache, as cached_property's)
            grown.__dict__["rows"] = (stack, np.concatenate([block.bound for block in self.blocks]))
        return grown

    def with_slacks(self) -> "Qp":
        """This Qp with one more variable σ ≥ 0 for each block that has a SlackPrice.

        The variables come in block order: that block's rows become G x − σ ≤ h, and σ costs
        its price. Blocks without rows get none.

        Returns:
            The grown Qp (this one when no block has a SlackPrice).
        """
        slacked = [i for i, block in enumerate(self.blocks) if block.slack is not None and block.count]
        if not slacked:
            return self
        size, extra = self.size, len(slacked)
        hessian = np.zeros((size + extra, size + extra))
        hessian[:size, :size] = self.hessian
        columns = dict(zip(slacked, range(size, size + extra)))
        blocks = []
        for index, block in enumerate(self.blocks):
            matrix = np.zeros((block.count, size + extra))
            matrix[:, :size] = block.matrix
            if index in columns:
                column = columns[index]
                matrix[:, column] = -1.0
                hessian[column, column] = 2.0 * block.slack.curvature
            blocks.append(RowBlock(matrix, block.bound, block.slack, block.auxiliary, block.family))
        penalties = [self.blocks[index].slack.penalty for index in slacked]
        return Qp(hessian, np.append(self.gradient, penalties), np.append(self.lower, np.zeros(extra)),
                  np.append(self.upper, np.full(extra, np.inf)), tuple(blocks), self.task)

    def binding(self, x: np.ndarray, tolerance: float = BINDING_TOLERANCE) -> set:
        """The families of the rows that x meets with equality (within `tolerance`), and
        "joint_limits" where v lies on the box.

        Args:
            x: A solution of qp.size entries.
            tolerance: How near its bound a row counts as binding, in its own units.

        Returns:
            The set of family names.
        """
        found = set()
        if self.rows is not None:
            G, h = self.rows
            hits = np.flatnonzero(G @ x >= h - tolerance)
            if hits.size:
                families = self.row_families
                found.update(families[i] for i in hits)
        nv = self.size if self.task is None else self.task[0].shape[1]
        lower, upper, v = self.lower[:nv], self.upper[:nv], x[:nv]
        if ((v <= lower + tolerance) | (v >= upper - tolerance)).any():
            found.add(JOINT_LIMITS)
        return found

    def onto_box(self, x: np.ndarray) -> np.ndarray:
        """x with the solver's last digits inside its box: the limits hold exactly.

        Args:
            x: A solution of qp.size entries.

        Returns:
            x clipped to lower ≤ x ≤ upper.
        """
        return np.minimum(np.maximum(x, self.lower), self.upper)  # np.clip's numbers, without its wrapper

    def met_by(self, x: np.ndarray, tolerance: float = CONSTRAINT_TOLERANCE) -> bool:
        """Whether x meets every constraint within `tolerance` (False for NaN).

        Args:
            x: A candidate solution of qp.size entries.
            tolerance: How far x may miss a constraint, in its own units.

        Returns:
            True when the box, the rows and the task all hold within `tolerance`.
        """
        ok = bool((x >= self.lower - tolerance).all() and (x <= self.upper + tolerance).all())
        rows = self.rows
        if ok and rows is not None:
            G, h = rows
            ok = bool((G @ x <= h + tolerance).all())
        if ok and self.task is not None:
            J, b = self.task
            ok = bool((np.abs(J @ x[:J.shape[1]] - b) <= tolerance).all())
        return ok


class Program:
    """A QP over x = (v, extra…) as a Drake MathematicalProgram: the numbers of the last Qp
    `set`, written into the program when it is first read after (built at the first Qp,
    changed in place by the next ones of the same shape, rebuilt should the shape change).

    It has a box on x, optionally the task J v = b, and rows G x ≤ h.

    Args:
        with_task: Whether it has the task J v = b (three rows).
    """

    def __init__(self, *, with_task: bool):
        self.with_task = with_task
        self._program = None
        self._shape = None
        self._qp = None
        self._written = True

    @property
    def program(self) -> MathematicalProgram | None:
        """The Drake MathematicalProgram holding the last Qp's numbers (None before the first
        `set`)."""
        if not self._written:
            self._write(self._qp)
            self._written = True
        return self._program

    @property
    def box(self):
        """The binding of the box lower ≤ x ≤ upper."""
        if self.program is None:
            return None
        return self._box

    def set(self, qp: Qp) -> None:
        """Makes `qp`'s numbers the program's.

        Args:
            qp: The Qp (with a task exactly when the program has one).
        """
        self._qp = qp
        self._written = False

    def _build(self, qp: Qp):
        size = qp.size
        rows = 0 if qp.rows is None else qp.rows[1].size
        self._program = program = MathematicalProgram()
        x = program.NewContinuousVariables(size, "x")
        self._cost = program.AddQuadraticCost(np.eye(size), np.zeros(size), x, is_convex=True)
        self._task = None
        if self.with_task:
            nv = qp.task[0].shape[1]
            self._task = program.AddLinearEqualityConstraint(np.zeros((3, nv)), np.zeros(3), x[:nv])
        self._box = program.AddBoundingBoxConstraint(np.full(size, -np.inf), np.full(size, np.inf), x)
        self._rows = None
        if rows:
            self._rows = program.AddLinearConstraint(np.zeros((rows, size)), np.full(rows, -np.inf), np.zeros(rows), x)
            self._no_lower_bound = np.full(rows, -np.inf)
        self._shape = (size, rows)

    def _write(self, qp: Qp):
        if self._shape != (qp.size, 0 if qp.rows is None else qp.rows[1].size):
            self._build(qp)
        self._cost.evaluator().UpdateCoefficients(qp.hessian, qp.gradient, 0.0, True)
        self._box.evaluator().set_bounds(qp.lower, qp.upper)
        if self._rows is not None:
            G, h = qp.rows
            self._rows.evaluator().UpdateCoefficients(G, self._no_lower_bound, h)
        if self._task is not None:
            self._task.evaluator().UpdateCoefficients(*qp.task)


@dataclass(frozen=True)
class ProgramSet:
    """The four programs of one row count.

    Attributes:
        main: With the task.
        relaxed: The task in least squares, slacks on the rows that may give way.
        stop: The stop.
        plain_stop: The stop without the ground's and the torques' rows, where the stop finds no
            command.
        tipping: The least-tipping stop; None without the stability conditions.
    """

    main: Program
    relaxed: Program
    stop: Program
    plain_stop: Program
    tipping: Program | None


class ProgramSets:
    """One ProgramSet per obstacle row count the controller uses (0, and max_pairs).

    Programs carry no numbers from one period to the next (every solve overwrites them all),
    so a copy (as a Drake context clones its cache) is a fresh set of the same shapes.

    Args:
        build: `build(pairs)` returns the ProgramSet for `pairs` obstacle rows; called for each
            pair count in `counts` of `ProgramSets.of`.
    """

    def __init__(self, build):
        self._build = build
        self._sets = {}

    @classmethod
    def of(cls, build, counts) -> "ProgramSets":
        """The ProgramSets `build` gives for each of the obstacle row `counts`.

        Args:
            build: `build(pairs)` returns the ProgramSet for `pairs` obstacle rows.
            counts: The obstacle row counts, each built once.

        Returns:
            The ProgramSets, indexed by row count.
        """
        sets = cls(build)
        for pairs in sorted(set(counts)):
            sets._sets[pairs] = build(pairs)
        return sets

    def __getitem__(self, pairs: int) -> ProgramSet:
        return self._sets[pairs]

    def __deepcopy__(self, memo):
        return type(self).of(self._build, self._sets)

    def copy(self) -> "ProgramSets":
        """A fresh set of programs of the same shapes.

        Returns:
            The new ProgramSets.
        """
        return copy.deepcopy(self)


def osqp_options(values: dict) -> SolverOptions:
    """SolverOptions setting each OSQP option of `values`.

    Args:
        values: OSQP option values by name.

    Returns:
        The SolverOptions.
    """
    options = SolverOptions()
    for name, value in values.items():
        options.SetOption(OsqpSolver.id(), name, value)
    return options


class SolverCascade:
    """DAQP on the Qp's numbers, then OSQP, then Clarabel on the program: a solution is used
    only if it meets the Qp's constraints.

    With `solver="daqp"` (the default) DAQP solves first (`dense_qp`) any Qp of at most
    DENSE_SIZE_LIMIT variables; a Qp it proves infeasible has no solution, and one it fails
    on (or a larger one) goes to the reference path. A relaxed program (`clarabel_first`)
    takes DAQP's answer only where it is certified the exact optimum (at FLAT_CURVATURE, or
    else at RETRY_CURVATURE): its cost is nearly flat wherever the task does not look, so
    that the curvature DAQP gives the flat variables would move its command. The
    reference path (`solver="osqp"`) is OSQP's: its answer is used even when it stopped at
    its iteration limit, if it meets the constraints; unless OSQP proved the program
    infeasible, Clarabel then solves the same program. With `clarabel_first` (programs with
    steep slack prices, which take OSQP thousands of iterations and Clarabel a few dozen)
    the reference path's order is the other way round, and OSQP is the fallback.

    Args:
        solver: The first solver: one of SOLVERS.

    Raises:
        ValueError: If `solver` is not one of SOLVERS.
    """

    def __init__(self, solver: str = DAQP):
        if solver not in SOLVERS:
            raise ValueError(f"the solver must be one of {', '.join(SOLVERS)}, got '{solver}'")
        self.solver = solver
        self._osqp = OsqpSolver()
        self._clarabel = ClarabelSolver()
        self._polished = osqp_options(OSQP_OPTIONS)
        # Polishing a solution with no active constraint makes this OSQP build print to
        # stdout whatever `verbose` says; without the task equality that can happen.
        self._unpolished = osqp_options({**OSQP_OPTIONS, "polishing": False})

    def solve(self, program: Program, qp: Qp, initial_guess: np.ndarray, *, polished: bool = True,
              clarabel_first: bool = False) -> np.ndarray | None:
        """Sets `program` to `qp` and returns the solution x, or None when no solver finds one
        that meets the constraints.

        Args:
            program: The Program of qp's shape.
            qp: Its numbers.
            initial_guess: OSQP's warm start (qp.size entries).
            polished: Let OSQP polish its solution.
            clarabel_first: On the reference path, try Clarabel before OSQP.

        Returns:
            The solution x, within qp's box; None when no solver finds one that meets the
            constraints.
        """
        program.set(qp)
        if self.solver == DAQP and qp.size <= DENSE_SIZE_LIMIT:
            dense = solve_dense(qp)
            if clarabel_first and dense.x is not None and not dense.certified:
                retry = solve_dense(qp, RETRY_CURVATURE)  # its infeasible flag is not trusted: the first found an x
                if retry.certified:
                    dense = retry
            if dense.x is not None and (dense.certified or not clarabel_first) and qp.met_by(dense.x):
                return qp.onto_box(dense.x)
            if dense.infeasible:
                return None
        return self.reference(program, qp, initial_guess, polished=polished, clarabel_first=clarabel_first)

    def reference(self, program: Program, qp: Qp, initial_guess: np.ndarray, *, polished: bool = True,
                  clarabel_first: bool = False) -> np.ndarray | None:
        """The reference path's solution of `program` (set to `qp`): OSQP, then Clarabel (the
        other way round with `clarabel_first`); arguments and result as `solve`'s."""
        if clarabel_first:
            solution = self._with_clarabel(program, qp)
            if solution is not None:
                return solution
        result = self._osqp.Solve(program.program, initial_guess, self._polished if polished else self._unpolished)
        outcome = result.get_solution_result()
        if outcome in ACCEPTED_OSQP_OUTCOMES and qp.met_by(result.get_x_val()):
            return qp.onto_box(result.get_x_val())
        if outcome in PROVEN_INFEASIBLE or clarabel_first:
            return None
        return self._with_clarabel(program, qp)

    def _with_clarabel(self, program, qp):
        result = self._clarabel.Solve(program.program)
        if result.is_success() and qp.met_by(result.get_x_val()):
            return qp.onto_box(result.get_x_val())
        return None
