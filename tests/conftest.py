import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from pydrake.solvers import ClarabelSolver, MathematicalProgram

from stc_drake.model_files import load_robot
from stc_drake.scenario import Scenario, bundled_scenarios_directory, load_scenario
from stc_drake.simulation import simulate


@pytest.fixture(scope="session")
def robot():
    """The reference robot's RobotModel."""
    return load_robot(Scenario())


@pytest.fixture(scope="session")
def paper_scenario():
    def load(name):
        return load_scenario(bundled_scenarios_directory() / f"{name}.yaml")
    return load


@pytest.fixture(scope="session")
def paper_run(paper_scenario):
    """SimulationResult of a bundled scenario, run once per test session; `contact=True` runs
    it on contact physics."""
    results = {}

    def run(name, contact=False):
        if (name, contact) not in results:
            scenario = paper_scenario(name)
            if contact:
                scenario.simulation.mode = "contact"
            results[name, contact] = simulate(scenario)
        return results[name, contact]
    return run


@pytest.fixture(scope="session")
def least_tipping_reference():
    """Clarabel's braking command with the smallest largest margin twist u_i + δ f_z (N·m).

    Called with a controller, its linearisation and the braking box; returns
    (that smallest largest twist, a function giving the largest twist of a command).
    """
    def solve(controller, lin, lower, upper):
        from stc_drake.viability import margin_twist_matrix
        rows = margin_twist_matrix(controller.robot.polygon, controller.config.zmp_margin)
        matrix, offset = lin.command_wrench()
        prog = MathematicalProgram()
        qdot, worst = prog.NewContinuousVariables(lower.size), prog.NewContinuousVariables(1)[0]
        prog.AddLinearCost(worst)
        prog.AddBoundingBoxConstraint(lower, upper, qdot)
        prog.AddLinearConstraint(np.hstack([rows @ matrix, -np.ones((rows.shape[0], 1))]),
                                 np.full(rows.shape[0], -np.inf), -rows @ offset, np.append(qdot, worst))
        best = ClarabelSolver().Solve(prog)
        assert best.is_success()
        return best.GetSolution(worst), lambda command: np.max(rows @ (matrix @ command + offset))
    return solve


SOAK_SCENARIOS = 70


def pytest_addoption(parser):
    parser.addoption("--soak-scenarios", type=int, default=SOAK_SCENARIOS,
                     help=f"how many random scenarios the soak test runs (default {SOAK_SCENARIOS}, "
                          "about two minutes)")
