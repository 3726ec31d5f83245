"""DAQP, the default solver, against the reference path (OSQP, then Clarabel, through Drake) on
the programs of real periods: the bundled scenarios, soak scenarios on both robots (with and
without obstacles), and stops from random states.

Every program has the same outcome on both (a solution, or none), and DAQP's solution costs no
more than the reference's, to the reference's own resolution (OBJECTIVE_AGREEMENT), or, where
the reference buys cost by missing the task or a row within its tolerance, no more than a
tight interior-point optimum's. Where the program is well conditioned (the bundled runs but
TIAGo's fast reach) the commands agree to 1e-8 rad/s; where it is not, OSQP at its tolerance
of 1e-7 stops up to 4e-5 rad/s from a tight interior-point optimum (and misses rows by up to
2e-6, which lets it cost a little less than the optimum), and no solver can agree with it
closer than that. DAQP itself answers nearly every program it takes, so the fallback is not
what agrees.
`python tests/simulation/test_solver_agreement.py N` checks the first N soak scenarios and
prints the counts."""

import copy
import sys

import numpy as np
import pytest
from pydrake.solvers import ClarabelSolver, SolverOptions

from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import ControllerConfig, UncertaintyConfig
from stc_drake.planning import ground_forces
from stc_drake.planning.dense_qp import solve_dense
from stc_drake.planning.solvers import Program, SolverCascade
from stc_drake.planning.stc_qp import ControllerStatus, StcQp
from stc_drake.robots.model_files import load_robot
from stc_drake.simulation.diagram import build_diagram
from stc_drake.simulation.run import simulate

pytestmark = pytest.mark.slow

TIGHT_CLARABEL = SolverOptions()
for _name in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
    TIGHT_CLARABEL.SetOption(ClarabelSolver.id(), _name, 1e-11)
COMMAND_AGREEMENT = 1e-8  # rad/s: the commands of well-conditioned programs
OBJECTIVE_AGREEMENT = 1e-6  # of max(1, |cost|): OSQP's resolution at eps 1e-7 on the KKT residuals
FALLBACK_SHARE = 0.1  # the share of the programs it takes that DAQP may leave to the reference path
PERIOD_SIZE = 64  # variables: with the other supports' loads eliminated, a period's programs stay this small


class RecordingCascade(SolverCascade):
    """The default cascade, keeping a copy of every Qp it solves with its arguments and solution."""

    def __init__(self):
        super().__init__()
        self.solved = []

    def solve(self, program, initial_guess, *, polished=True, relaxed=False):
        x = super().solve(program, initial_guess, polished=polished, relaxed=relaxed)
        self.solved.append((copy.deepcopy(program.qp), initial_guess, polished, relaxed, x))
        return x


def disagreements(solved, nv):
    """(how many Qps DAQP takes, the largest command difference on the programs with the task,
    how many of them DAQP left to the reference path, not counting the relaxed programs whose
    answer it does not certify), after asserting that the reference path finds a solution
    exactly where the default did, and that the default's costs no more than the reference's."""
    reference = SolverCascade("osqp")
    largest, unanswered, taken = 0.0, 0, 0
    for qp, guess, polished, relaxed, x in solved:
        y = reference.solve(Program(qp), guess, polished=polished, relaxed=relaxed)
        assert (x is None) == (y is None), f"one solver found a solution, the other none ({qp.size} variables)"
        if x is not None and qp.task is not None:
            largest = max(largest, float(np.max(np.abs(x[:nv] - y[:nv]))))
        if x is not None and cost(qp, x) > cost(qp, y) + OBJECTIVE_AGREEMENT * max(1.0, abs(cost(qp, y))):
            # OSQP's answer may miss the task and the rows by up to CONSTRAINT_TOLERANCE, which
            # buys it cost: then a tight interior-point optimum is the arbiter.
            z = tight_optimum(qp)
            assert cost(qp, x) <= cost(qp, z) + OBJECTIVE_AGREEMENT * max(1.0, abs(cost(qp, z)))
        dense = solve_dense(qp)
        if relaxed and not dense.certified:
            continue  # a relaxed program without a certified answer goes to the reference path by design
        used = dense.x is not None and qp.met_by(dense.x)
        unanswered += not (used or dense.infeasible)
        taken += 1
    return taken, largest, unanswered


def tight_optimum(qp):
    """The Qp's optimum by Clarabel at tolerances of 1e-11, within its constraints to 1e-9."""
    result = ClarabelSolver().Solve(Program(qp).drake.write(), None, TIGHT_CLARABEL)
    assert result.is_success() and qp.met_by(result.get_x_val(), 1e-9)
    return result.get_x_val()


def cost(qp, x):
    """The Qp's cost ½xᵀHx + gᵀx at x."""
    return 0.5 * x @ qp.hessian @ x + qp.gradient @ x


def recorded_run(scenario):
    """The run of `scenario` with a RecordingCascade, and the Qps it solved."""
    diagram = build_diagram(scenario)
    cascade = diagram.controller.qp.solvers = RecordingCascade()
    result = simulate(scenario, diagram)
    return result, cascade.solved


@pytest.mark.parametrize("name", ["paper_sim2", "tiago_reach", "obstacle_course:around", "push_force"])
def test_the_bundled_runs_programs_agree(name):
    scenario = load_scenario(name)
    _, solved = recorded_run(scenario)
    count, largest, unanswered = disagreements(solved, load_robot(scenario).reduced_velocity_count)
    assert largest <= COMMAND_AGREEMENT and unanswered <= FALLBACK_SHARE * count


def test_an_ill_conditioned_run_agrees_to_the_references_resolution():
    """TIAGo's fast reach: its programs' cost is nearly flat in the directions of the light wrist
    links, where OSQP stops up to 4e-5 rad/s from the optimum; and the task gives way."""
    scenario = load_scenario("tiago_fast_reach_payload")
    result, solved = recorded_run(scenario)
    assert result.periods_by_status[ControllerStatus.TASK_RELAXED] > 0
    count, _, unanswered = disagreements(solved, load_robot(scenario).reduced_velocity_count)
    assert unanswered <= FALLBACK_SHARE * count


def test_soak_scenarios_programs_agree():
    from test_soak import random_scenarios  # noqa: PLC0415 (the soak's generator, in this folder)

    scenarios = [s for s in random_scenarios(30) if s.controller.period >= 0.01
                 and len(load_robot(s).polygon.vertices) <= 12][:5]  # programs DAQP takes, in a minute
    assert any(s.obstacles for s in scenarios) and any("tiago" in s.model_url for s in scenarios)
    taken = 0
    for scenario in scenarios:
        _, solved = recorded_run(scenario)
        count, _, unanswered = disagreements(solved, load_robot(scenario).reduced_velocity_count)
        assert unanswered <= FALLBACK_SHARE * count
        taken += count
    assert taken > 0


def test_polygons_of_many_vertices_programs_go_to_daqp_and_agree():
    """Polygons of 20 or more vertices, with and without obstacles: with the other supports'
    loads eliminated from the ground's rows, their programs stay small, and agree."""
    from test_soak import random_scenarios  # noqa: PLC0415 (the soak's generator, in this folder)

    candidates = [s for s in random_scenarios(40) if s.controller.period >= 0.01 and "tiago" not in s.model_url
                  and len(load_robot(s).polygon.vertices) >= 20]
    scenarios = [next(s for s in candidates if not s.obstacles), next(s for s in candidates if s.obstacles)]
    for scenario in scenarios:
        _, solved = recorded_run(scenario)
        assert max(qp.size for qp, *_ in solved) <= PERIOD_SIZE
        count, _, unanswered = disagreements(solved, load_robot(scenario).reduced_velocity_count)
        assert count > 0.5 * len(solved) and unanswered <= FALLBACK_SHARE * count


def test_eliminated_and_split_ground_rows_make_programs_of_one_optimum(monkeypatch):
    """A 30-vertex soak polygon with every uncertainty declared, so that the relaxed program's
    ground rows give way: with the other loads eliminated or with the full split, each of the
    first periods' programs has a solution in both or in neither, and the same optimal cost and
    command (a tight interior-point optimum of each), the slack's price included."""
    from test_soak import random_scenarios  # noqa: PLC0415 (the soak's generator, in this folder)

    scenario = random_scenarios(1)[0]
    assert load_robot(scenario).polygon.vertex_count == 30
    scenario.controller.uncertainty = UncertaintyConfig(centre_of_mass=0.005, mass_scale=0.1, push_force=3.0)
    scenario.path.duration = 3 * scenario.controller.period
    _, eliminated = recorded_run(scenario)
    monkeypatch.setattr(ground_forces, "eliminated_rows", lambda *_: None)
    _, split = recorded_run(scenario)
    assert [qp.task is None for qp, *_ in eliminated] == [qp.task is None for qp, *_ in split]
    assert any(qp.task is None for qp, *_ in eliminated)  # a relaxed program among them
    nv = load_robot(scenario).reduced_velocity_count
    for (small, *_, answer), (large, *_, other) in zip(eliminated, split):
        assert large.size > small.size + 100
        assert (answer is None) == (other is None)  # the main program has no solution in either
        if answer is None:
            continue
        x, y = loose_optimum(small), loose_optimum(large)
        assert cost(small, x) == pytest.approx(cost(large, y), rel=1e-7, abs=1e-9)
        np.testing.assert_allclose(x[:nv], y[:nv], atol=1e-7)


def loose_optimum(qp):
    """The Qp's optimum by Clarabel at tolerances of 1e-11, whatever rows it misses by its last
    digits (a program of 193 variables misses some by more than `tight_optimum` allows)."""
    result = ClarabelSolver().Solve(Program(qp).drake.write(), None, TIGHT_CLARABEL)
    assert result.is_success() and qp.met_by(result.get_x_val(), 1e-6)
    return result.get_x_val()


@pytest.mark.parametrize(("name", "expected"), [
    ("paper_sim1", {ControllerStatus.SAFE_STOP, ControllerStatus.LEAST_TIPPING_STOP}),
    ("tiago_reach", {ControllerStatus.SAFE_STOP}),  # its hexagon leaves a braking command every time
])
def test_stops_from_random_states_agree(name, expected):
    """Stops from random arm poses and velocities, some of which (on the reference robot) leave
    no braking command that keeps the ZMP inside: the stop statuses come up, and their
    programs agree."""
    scenario = load_scenario(name)
    robot = load_robot(scenario)
    qp = StcQp(robot, ControllerConfig(), duration=10.0)
    qp.solvers = RecordingCascade()
    rng = np.random.default_rng(7)
    lower_q, upper_q = robot.arm_position_limits()
    v_lower, v_upper = robot.velocity_limits()
    statuses = set()
    for _ in range(25):
        q = np.concatenate([[0.0, 0.0, rng.uniform(-np.pi, np.pi)], rng.uniform(lower_q, upper_q)])
        previous = rng.uniform(v_lower, v_upper)
        statuses.add(qp.stop(qp.linearisation(q, previous))[1])
    assert statuses == expected
    count, _, unanswered = disagreements(qp.solvers.solved, robot.reduced_velocity_count)
    assert unanswered <= FALLBACK_SHARE * count


if __name__ == "__main__":
    from test_soak import random_scenarios

    total, worst, fallbacks = 0, 0.0, 0
    statuses = np.zeros(len(ControllerStatus), dtype=int)
    for index, scenario in enumerate(random_scenarios(int(sys.argv[1]))):
        result, solved = recorded_run(scenario)
        count, largest, unanswered = disagreements(solved, load_robot(scenario).reduced_velocity_count)
        total, worst, fallbacks = total + count, max(worst, largest), fallbacks + unanswered
        statuses += result.periods_by_status
        print(f"scenario {index}: {count} programs, largest difference {largest:.2g} rad/s, "
              f"{unanswered} DAQP left to the reference path", flush=True)
    print(f"{total} programs; largest command difference {worst:.2g} rad/s; {fallbacks} left to the reference "
          f"path; periods " + ", ".join(f"{n} {s.name.lower()}" for n, s in zip(statuses, ControllerStatus)))
