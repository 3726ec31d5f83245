"""A control period's QPs as data: rows in blocks, laid out once as a dense solver takes them.

A `Qp` is the numbers of one convex QP over x = (v, w, σ):

    minimise ½ xᵀ H x + gᵀ x   subject to   lower ≤ x ≤ upper,  G x ≤ h,  J v = b,

v the command, w the rows' own variables and σ their slacks. Its rows come in `RowBlock`s,
one or more per family (the ZMP, the ground's forces, the obstacle dampers, …). A block may
have variables of its own (how the ground's forces are split: free and costless), and a
`SlackPrice`, so that a program that allows it lets the block give way by one slack σ ≥ 0 at
the cost penalty·σ + curvature·σ².

A Qp lays its blocks out once: its arrays are the ones DAQP takes (the box, then the rows,
then the task, in one matrix and two bound vectors), the blocks' own columns and the slacks'
are written when it is made, and `write` puts a period's numbers into the same arrays for
blocks of the same shape, so that a controller that solves the same program every period
makes no new array for it.
"""

import itertools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

CONSTRAINT_TOLERANCE = 1e-5  # how far a solved QP may miss a constraint, in its own units
BINDING_TOLERANCE = 1e-5  # how near its bound a solution's row counts as binding, in its own units
JOINT_LIMITS = "joint_limits"  # the family of the box: the joint velocity and acceleration limits
SOLVER_INFINITY = 1e30  # the bound that stands for "none" in the laid-out arrays (DAQP's)
EQUALITY_SENSE = 5  # DAQP's sense of a row that holds with equality (the task's)


@dataclass(frozen=True)
class SlackPrice:
    """What giving way on a block of rows costs: penalty·σ + curvature·σ² for its slack σ ≥ 0.

    Attributes:
        penalty: The cost per unit of σ.
        curvature: The cost per unit of σ².
    """

    penalty: float
    curvature: float


class RowBlock(NamedTuple):
    """Rows matrix·v + auxiliary·w ≤ bound of one family, and the SlackPrice at which they may give way.

    Attributes:
        matrix: The rows on the command v (k × nv).
        bound: Their bound (k).
        slack: The SlackPrice at which a relaxing program lets them give way (None: they never do).
        auxiliary: The rows on the block's own variables w (k × a), free and costless (how the
            ground's forces are split); None for none. A block of the same shape a period later
            has the same auxiliary columns.
        family: What the rows stand for (e.g. "zmp", "traction"): one name for all, or one per row.
    """

    matrix: np.ndarray
    bound: np.ndarray
    slack: SlackPrice | None = None
    auxiliary: np.ndarray | None = None
    family: str | tuple = ""

    def families(self) -> tuple:
        """The family of each row."""
        return self.family if isinstance(self.family, tuple) else (self.family,) * self.count

    @property
    def count(self) -> int:
        """How many rows the block has."""
        return self.bound.shape[0]

    @property
    def own_variables(self) -> int:
        """How many variables of its own the block has."""
        return 0 if self.auxiliary is None else self.auxiliary.shape[1]


def block_shapes(blocks, slacks: bool = False) -> tuple:
    """The shape of a list of blocks as a Qp lays them out: each one's rows, own variables and slack."""
    return tuple((len(block.bound), block.own_variables, slacks and block.slack is not None) for block in blocks)


class Qp:
    """The numbers of one QP (module docstring), laid out at construction.

    Args:
        hessian: H on v (nv × nv), or on (v, w) with the rest of the blocks' own variables
            flat; it is symmetrised.
        gradient: g on v, or on (v, w).
        lower: The box's lower bound on v (nv; −inf or −SOLVER_INFINITY for none).
        upper: Its upper bound on v (inf or SOLVER_INFINITY for none).
        blocks: The RowBlocks, each on v and its own variables.
        task: The task (J, b) with J v = b, or None.
        slacks: Give each block that has a SlackPrice a slack σ ≥ 0 at its price.

    Attributes:
        size: The number of variables of x = (v, w, σ).
        command_size: nv.
        row_count: The number of rows G x ≤ h.
        hessian, gradient, lower, upper: H, g and the box on x (views of the laid-out arrays;
            the blocks' own variables are free, the slacks ≥ 0).
        matrix, bound: G and h of every block's rows, one below the other.
        families: The family of each row.
        task: (J, b), or None.
        flat: Which variables the cost leaves flat (no curvature): the blocks' own, and any of v
            that H leaves so (as it is at construction; the blocks' own variables are costless).
        solver_hessian, constraints, upper_bounds, lower_bounds, senses: The same QP as DAQP
            takes it: H with `flat_curvature` on its flat variables; the rows then the task;
            the bounds of the box, the rows and the task (SOLVER_INFINITY for none); the
            task's rows equalities.
    """

    def __init__(self, hessian, gradient, lower, upper, blocks=(), task=None, *, slacks: bool = False):
        blocks = tuple(blocks)
        self.command_size = nv = np.asarray(lower).size
        self.shape = (block_shapes(blocks, slacks), task is not None)
        own = sum(block.own_variables for block in blocks)
        slacked = [i for i, block in enumerate(blocks) if slacks and block.slack is not None and block.count]
        self.size = n = nv + own + len(slacked)
        rows, task_rows = sum(block.count for block in blocks), 0 if task is None else np.shape(task[1])[0]
        self.constraints = np.zeros((rows + task_rows, n))
        self.upper_bounds = np.zeros(n + rows + task_rows)
        self.lower_bounds = np.full(n + rows + task_rows, -SOLVER_INFINITY)
        self.senses = np.zeros(n + rows + task_rows, dtype=np.intc)
        self.senses[n + rows:] = EQUALITY_SENSE
        self.hessian, self.solver_hessian, self.gradient = np.zeros((n, n)), np.zeros((n, n)), np.zeros(n)
        self.row_count, self.task = rows, task
        self._view_arrays()
        self.families = tuple(itertools.chain.from_iterable(block.families() for block in blocks))
        self.upper[nv:] = SOLVER_INFINITY
        self.lower[nv:nv + own] = -SOLVER_INFINITY
        self.lower[nv + own:] = 0.0
        self._own = []  # (rows, columns, the auxiliary written there) of each block with own variables
        first, column = 0, nv
        for block in blocks:
            if block.auxiliary is not None:
                self._own.append((slice(first, first + block.count), slice(column, column + block.own_variables)))
                column += block.own_variables
            first += block.count
        self._written_own = [None] * len(self._own)
        starts = np.cumsum([0] + [block.count for block in blocks])
        for column, index in enumerate(slacked, start=nv + own):
            block = blocks[index]
            self.matrix[starts[index]:starts[index + 1], column] = -1.0
            self.hessian[column, column] = self.solver_hessian[column, column] = 2.0 * block.slack.curvature
            self.gradient[column] = block.slack.penalty
        self.flat = np.zeros(n, dtype=bool)
        self.flat[nv:nv + own] = True
        self.flat_curvature, self._first_flat, self._watch_stale = None, 0, False
        self.write(hessian, gradient, lower, upper, blocks, task)
        self.flat[:nv] = ~self.hessian[:nv].any(axis=1)
        self._first_flat = int(np.argmax(self.flat)) if self.flat.any() else n
        self._watch_flat_variables()

    def __deepcopy__(self, memo):
        # A copy owns its arrays, and its views are of them, as the original's are of its own.
        copied = object.__new__(Qp)
        copied.__dict__.update(self.__dict__)
        for name in ("constraints", "upper_bounds", "lower_bounds", "senses", "hessian", "solver_hessian",
                     "gradient", "flat"):
            setattr(copied, name, getattr(self, name).copy())
        copied._written_own = list(self._written_own)
        copied._view_arrays()
        return copied

    def _view_arrays(self):
        """The box, the rows and the task as views of the laid-out arrays."""
        n, rows = self.size, self.row_count
        self.lower, self.upper = self.lower_bounds[:n], self.upper_bounds[:n]
        self.matrix, self.bound = self.constraints[:rows], self.upper_bounds[n:n + rows]
        self._command_rows = self.matrix[:, :self.command_size]
        if self.task is not None:
            self.task = (self.constraints[rows:, :self.command_size], self.upper_bounds[n + rows:])
        self._task_lower = self.lower_bounds[n + rows:]

    def fits(self, blocks, task=None, slacks: bool = False) -> bool:
        """Whether `blocks` (and a task or none) have this Qp's shape, so that `write` takes them."""
        return self.shape == (block_shapes(blocks, slacks), task is not None)

    def write(self, hessian, gradient, lower, upper, blocks, task=None) -> "Qp":
        """Puts a period's numbers into this Qp, for blocks of its shape (`fits`).

        Args:
            hessian, gradient, lower, upper, blocks, task: As the constructor's.

        Returns:
            This Qp.
        """
        nv = self.command_size
        curved = len(hessian)
        block_hessian = self.hessian[:curved, :curved]
        np.add(hessian, np.transpose(hessian), out=block_hessian)
        block_hessian *= 0.5
        self.solver_hessian[:curved, :curved] = block_hessian
        if curved > self._first_flat:
            self.flat_curvature = None  # written over a flat variable's curvature
        self.gradient[:len(gradient)] = gradient
        self.lower[:nv], self.upper[:nv] = lower, upper
        if blocks:
            np.concatenate([block.matrix for block in blocks], out=self._command_rows)
            np.concatenate([block.bound for block in blocks], out=self.bound)
            own = [block.auxiliary for block in blocks if block.auxiliary is not None]
            for k, ((rows, columns), auxiliary) in enumerate(zip(self._own, own)):
                if auxiliary is not self._written_own[k]:
                    self.matrix[rows, columns] = auxiliary
                    self._written_own[k] = auxiliary
                    self._watch_stale = True
        if task is not None:
            J, b = self.task
            J[...], b[...] = task
            self._task_lower[...] = b
        if len(gradient) > nv or self._first_flat < nv or self._watch_stale:
            self._watch_flat_variables()  # the flat variables' cost, or the rows on one, written anew
        return self

    def curve_flat(self, curvature: float) -> None:
        """Gives the flat variables `curvature` in `solver_hessian` (DAQP asks for a positive definite one)."""
        if curvature != self.flat_curvature:
            flat = np.flatnonzero(self.flat)
            self.solver_hessian[flat, flat] = curvature
            self.flat_curvature = curvature

    def _watch_flat_variables(self):
        """Which of DAQP's multipliers (of the bounds, then of the rows and the task) act on a flat
        variable (`dense_qp.certified_solution`), and whether the cost has a gradient on one."""
        flat = self.flat
        self.flat_watch = np.flatnonzero(np.concatenate([flat, self.constraints[:, flat].any(axis=1)]))
        self.flat_gradient = bool(self.gradient[flat].any())
        self._watch_stale = False

    @property
    def rows(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(G, h) of every block's rows, or None without rows."""
        return (self.matrix, self.bound) if self.bound.size else None

    def values(self, x: np.ndarray) -> np.ndarray:
        """The rows' and the task's values at x: G x, then J v."""
        return self.constraints @ x

    def binding(self, x: np.ndarray, tolerance: float = BINDING_TOLERANCE, values: np.ndarray | None = None) -> set:
        """The families of the rows that x meets with equality (within `tolerance`), and
        JOINT_LIMITS where v lies on the box.

        Args:
            x: A solution of qp.size entries.
            tolerance: How near its bound a row counts as binding, in its own units.
            values: `values(x)`, where the caller has them.

        Returns:
            The set of family names.
        """
        found = set()
        if self.row_count:
            rows = (self.values(x) if values is None else values)[:self.row_count]
            found.update(self.families[i] for i in np.flatnonzero(rows >= self.bound - tolerance))
        nv = self.command_size
        v = x[:nv]
        if ((v <= self.lower[:nv] + tolerance) | (v >= self.upper[:nv] - tolerance)).any():
            found.add(JOINT_LIMITS)
        return found

    def onto_box(self, x: np.ndarray) -> np.ndarray:
        """x with the solver's last digits inside its box: the limits hold exactly."""
        return np.clip(x, self.lower, self.upper)

    def met_by(self, x: np.ndarray, tolerance: float = CONSTRAINT_TOLERANCE, values: np.ndarray | None = None) -> bool:
        """Whether x meets every constraint within `tolerance` (False for NaN).

        Args:
            x: A candidate solution of qp.size entries.
            tolerance: How far x may miss a constraint, in its own units.
            values: `values(x)`, where the caller has them.

        Returns:
            True when the box, the rows and the task all hold within `tolerance`.
        """
        values = self.values(x) if values is None else values
        excess = np.maximum(np.concatenate([x, values]) - self.upper_bounds,
                            self.lower_bounds - np.concatenate([x, values]))
        return bool(excess.max(initial=-np.inf) <= tolerance)
