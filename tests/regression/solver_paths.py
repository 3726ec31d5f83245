"""Which way each program of a sample of soak scenarios went through the solver cascade.

    python tests/regression/solver_paths.py --every 50      # soak scenarios 0, 50, …, 950

For every program the controller solves: whether DAQP's answer was taken (certified, at
FLAT_CURVATURE or at RETRY_CURVATURE, or uncertified for a main or stop program), whether a
verdict of infeasibility stood (`constraints_infeasible` agreeing) and whether Clarabel, asked
apart, agrees with it, or whether the program went to the reference path, with the CPU time
the reference path took. The figures of `docs/performance.md` ("The solver path") and of the
`dense_qp` docstring come from here.
"""

import argparse
import collections
import sys
import time
from pathlib import Path

import stc_drake.planning.solvers as solvers
from stc_drake.planning import dense_qp
from stc_drake.simulation.run import simulate


def outcome(answer):
    if answer.certified:
        return "certified"
    if answer.infeasible:
        return "infeasible"
    return "uncertified" if answer.x is not None else "failed"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--every", type=int, default=50, help="every this many soak scenarios, from 0")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "simulation"))
    from test_soak import random_scenarios

    paths, reference_s = collections.Counter(), collections.Counter()
    verdicts = collections.Counter()
    trace = []
    daqp_solve, cascade_solve, reference = dense_qp.DaqpModel.solve, solvers.SolverCascade.solve, \
        solvers.SolverCascade.reference
    clarabel = solvers.SolverCascade()

    def traced_daqp(self, flat_curvature=dense_qp.FLAT_CURVATURE, *, warm=True):
        answer = daqp_solve(self, flat_curvature, warm=warm)
        trace.append((flat_curvature, answer))
        return answer

    def traced_reference(self, program, initial_guess, *, polished=True, relaxed=False):
        start = time.process_time()
        try:
            return reference(self, program, initial_guess, polished=polished, relaxed=relaxed)
        finally:
            reference_s["relaxed" if relaxed else "main or stop"] += time.process_time() - start
            trace.append(("reference", None))

    def traced_cascade(self, program, initial_guess, *, polished=True, relaxed=False):
        trace.clear()
        solution = cascade_solve(self, program, initial_guess, polished=polished, relaxed=relaxed)
        kind = "relaxed" if relaxed else "main or stop"
        taken = [(curvature, answer) for curvature, answer in trace
                 if curvature != "reference" and answer.x is not None and solution is not None
                 and (program.qp.onto_box(answer.x) == solution).all()]
        if any(curvature == "reference" for curvature, _ in trace):
            paths[(kind, "reference path", "found" if solution is not None else "none")] += 1
        elif solution is None:
            paths[(kind, "DAQP's verdict of infeasibility stood")] += 1
            checking = time.process_time()
            drake = program.drake.write()
            _, proven = clarabel._with_clarabel(drake, program.qp)
            reference_s["the check of this script"] += time.process_time() - checking
            verdicts["Clarabel agrees" if proven else "Clarabel does not prove it"] += 1
        else:
            curvature, answer = taken[0] if taken else (None, None)
            label = (outcome(answer) if answer is not None else "unmatched") + (
                " at RETRY_CURVATURE" if curvature == dense_qp.RETRY_CURVATURE else "")
            paths[(kind, "DAQP", label)] += 1
        return solution

    dense_qp.DaqpModel.solve = traced_daqp
    solvers.SolverCascade.solve = traced_cascade
    solvers.SolverCascade.reference = traced_reference
    scenarios = random_scenarios(1000)
    indices = range(0, 1000, args.every)
    start = time.process_time()
    for index in indices:
        simulate(scenarios[index])
    total = time.process_time() - start - reference_s.pop("the check of this script", 0.0)
    print(f"{len(indices)} soak scenarios, {total:.0f} s of CPU (less this script's checks); the reference path "
          + ", ".join(f"{kind} {seconds:.1f} s ({100 * seconds / total:.0f} %)"
                      for kind, seconds in reference_s.items()))
    for key, count in sorted(paths.items(), key=lambda item: -item[1]):
        print(f"{count:8d}  {' / '.join(key)}")
    for key, count in verdicts.items():
        print(f"{count:8d}  verdicts of infeasibility that stood: {key}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
