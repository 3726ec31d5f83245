"""The solvers of a period's programs: DAQP on a Qp's own numbers, then OSQP and Clarabel.

A `Program` is one program a controller solves every period: its laid-out Qp, DAQP's
workspace on it and, made the first time the reference path needs it, its Drake
MathematicalProgram. `SolverCascade` solves a Program and accepts only a solution that meets
its Qp's constraints.
"""

import numpy as np
from pydrake.solvers import ClarabelSolver, OsqpSolver, SolutionResult, SolverOptions

from stc_drake.config.planner import SOLVERS
from stc_drake.planning.dense_qp import RETRY_CURVATURE, DaqpModel, constraints_infeasible
from stc_drake.planning.drake_programs import DrakeProgram
from stc_drake.planning.qp import Qp

OSQP_OPTIONS = {
    "eps_abs": 1e-7,
    "eps_rel": 1e-7,
    "max_iter": 20000,
    "polishing": True,
    "warm_starting": True,
}
ACCEPTED_OSQP_OUTCOMES = (SolutionResult.kSolutionFound, SolutionResult.kIterationLimit)
PROVEN_INFEASIBLE = (SolutionResult.kInfeasibleConstraints, SolutionResult.kInfeasibleOrUnbounded)
CLARABEL_PROVEN_INFEASIBLE = "PrimalInfeasible"  # Clarabel's status of a certificate at its full tolerances
DAQP, OSQP = SOLVERS  # DAQP on the Qp's numbers first, the reference path where it fails; or the
# reference path alone: OSQP, then Clarabel, through Drake


class Program:
    """One program a controller solves: a laid-out Qp, DAQP's model on it, and its Drake mirror.

    Args:
        qp: The Qp, rewritten in place (`Qp.write`) for each period it is solved in.

    Attributes:
        values: The Qp's `values` at DAQP's answer that `SolverCascade.solve` last returned (before
            its last digits were put inside the box), or None where it returned none or an answer
            that came without them (a polished one, or the reference path's).
    """

    def __init__(self, qp: Qp):
        self.qp = qp
        self.dense = DaqpModel(qp)
        self.values = None
        self._drake = None

    @property
    def drake(self) -> DrakeProgram:
        """The Drake MathematicalProgram of the Qp (made when first asked for)."""
        if self._drake is None:
            self._drake = DrakeProgram(self.qp)
        return self._drake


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
    """DAQP on the Qp's numbers, then OSQP, then Clarabel on its program: a solution is used
    only if it meets the Qp's constraints.

    With `solver="daqp"` (the default) DAQP solves first (`dense_qp`), from the active set
    of the program's last solve; where that answer is not a certified optimum that meets the
    constraints (a failure, an uncertified answer or a verdict of infeasibility), from no
    active set. A main or stop program takes DAQP's answer wherever it meets the constraints.
    A relaxed program takes it only where it is certified the exact optimum (at
    FLAT_CURVATURE, or else at RETRY_CURVATURE): its cost is nearly flat wherever the task
    does not look, so that the curvature DAQP gives the flat variables would move its
    command. DAQP's verdict of infeasibility, which on steep slack prices DAQP 0.11 gives for
    some programs that have a solution, stands only where no answer of DAQP met the
    constraints and DAQP finds no point of the constraints alone either
    (`constraints_infeasible`); else the reference path decides, and where it finds nothing,
    a relaxed program's uncertified answer that meets every row is the last resort.

    The reference path (`solver="osqp"`) is OSQP's: its answer is used even when it stopped
    at its iteration limit, if it meets the constraints; unless OSQP proved the program
    infeasible, Clarabel then solves the same program. For a relaxed program (steep slack
    prices, which take OSQP thousands of iterations and Clarabel a few dozen) the order is
    the other way round: a program Clarabel proves infeasible at its full tolerances has no
    solution, and OSQP is the fallback where Clarabel fails.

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

    def solve(self, program: Program, initial_guess: np.ndarray, *, polished: bool = True,
              relaxed: bool = False) -> np.ndarray | None:
        """The solution x of `program` as its Qp stands, or None when no solver finds one that
        meets the constraints.

        Args:
            program: The Program.
            initial_guess: OSQP's warm start (qp.size entries).
            polished: Let OSQP polish its solution.
            relaxed: A relaxed program: DAQP's answer only certified, and on the reference path
                Clarabel first.

        Returns:
            The solution x, within the Qp's box; None when no solver finds one that meets the
            constraints.
        """
        qp = program.qp
        program.values = None
        if self.solver != DAQP:
            return self.reference(program, initial_guess, polished=polished, relaxed=relaxed)
        answers = [program.dense.solve()]
        if not (answers[0].certified and self._meets(qp, answers[0])):  # a failure, an uncertified
            answers.append(program.dense.solve(warm=False))  # answer or a verdict of infeasibility
            if relaxed and answers[-1].x is not None and not answers[-1].certified:
                answers.append(program.dense.solve(RETRY_CURVATURE, warm=False))
        met = [answer for answer in answers if self._meets(qp, answer)]
        taken = [answer for answer in met if answer.certified] or ([] if relaxed else met)
        if taken:
            program.values = taken[-1].values
            return qp.onto_box(taken[-1].x)
        # The verdict is the solve's from no active set (a retry follows an x, so its verdict is none).
        if not met and answers[1].infeasible and constraints_infeasible(qp):
            return None
        solution = self.reference(program, initial_guess, polished=polished, relaxed=relaxed)
        if solution is None and met:  # a relaxed program's uncertified answer, which meets every row
            return qp.onto_box(met[-1].x)
        return solution

    @staticmethod
    def _meets(qp, answer) -> bool:
        return answer.x is not None and qp.met_by(answer.x, values=answer.values)

    def reference(self, program: Program, initial_guess: np.ndarray, *, polished: bool = True,
                  relaxed: bool = False) -> np.ndarray | None:
        """The reference path's solution of `program`: OSQP, then Clarabel (the other way round
        for a relaxed program); arguments and result as `solve`'s."""
        qp, drake = program.qp, program.drake.write()
        if relaxed:
            solution, proven_infeasible = self._with_clarabel(drake, qp)
            if solution is not None or proven_infeasible:
                return solution
        result = self._osqp.Solve(drake, initial_guess, self._polished if polished else self._unpolished)
        outcome = result.get_solution_result()
        if outcome in ACCEPTED_OSQP_OUTCOMES and qp.met_by(result.get_x_val()):
            return qp.onto_box(result.get_x_val())
        if outcome in PROVEN_INFEASIBLE or relaxed:
            return None
        return self._with_clarabel(drake, qp)[0]

    def _with_clarabel(self, drake, qp):
        """Clarabel's solution (None where it has none that meets the constraints) and whether
        it proved the program infeasible."""
        result = self._clarabel.Solve(drake)
        if result.is_success() and qp.met_by(result.get_x_val()):
            return qp.onto_box(result.get_x_val()), False
        # Drake reports Clarabel's AlmostPrimalInfeasible (at its reduced tolerances) as infeasible too.
        return None, result.get_solver_details().status == CLARABEL_PROVEN_INFEASIBLE
