import matplotlib

matplotlib.use("Agg")

import pytest

from stc_drake.diagram import load_robot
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
    """SimulationResult of a bundled scenario, run once per test session."""
    results = {}

    def run(name):
        if name not in results:
            results[name] = simulate(paper_scenario(name))
        return results[name]
    return run


SOAK_SCENARIOS = 70


def pytest_addoption(parser):
    parser.addoption("--soak-scenarios", type=int, default=SOAK_SCENARIOS,
                     help=f"how many random scenarios the soak test runs (default {SOAK_SCENARIOS}, "
                          "about two minutes)")
