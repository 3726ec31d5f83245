import os
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from pydrake.solvers import ClarabelSolver, MathematicalProgram

from stc_drake.config.loading import bundled_scenarios_directory, load_scenario
from stc_drake.config.scenario import Scenario
from stc_drake.robots.model_files import load_robot
from stc_drake.simulation.run import simulate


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
        from stc_drake.planning.rows.zmp import margin_twist_matrix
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


SOAK_SCENARIOS = 10  # the first ten of the seeded draw: both robots, payloads, obstacles, 6 to 30 vertices


def pytest_configure(config):
    """Every LCM bus the tests open without a URL, in this process or a child, is memq://, never
    the default udpm:// multicast, which leaves the machine."""
    os.environ["LCM_DEFAULT_URL"] = "memq://"


def pytest_addoption(parser):
    parser.addoption("--soak-scenarios", type=int, default=SOAK_SCENARIOS,
                     help=f"how many random scenarios the soak test runs (default {SOAK_SCENARIOS}, "
                          "about ten minutes on two cores)")


def _robot_in_scene(scenario):
    """(RobotModel, diagram, plant, scene_graph): the scenario's robot and obstacles in a
    plant and SceneGraph of their own."""
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    from stc_drake.robots.model_files import add_scenario_robot
    from stc_drake.robots.robot_model import RobotModel

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    add_scenario_robot(plant, scenario)
    plant.Finalize()
    return RobotModel(plant, scenario.robot, scene_graph.model_inspector()), builder.Build(), plant, scene_graph


@pytest.fixture(scope="session")
def robot_in_scene():
    return _robot_in_scene


@pytest.fixture(scope="session")
def obstacle_clearance():
    """The least signed distance (m) between any robot shape and any obstacle at each of the
    configurations q (rows), from a plant and SceneGraph of its own, every pair queried on its own."""
    from pydrake.geometry import Role

    from stc_drake.robots.obstacles import OBSTACLE_PREFIX

    def clearance(scenario, configurations):
        model, diagram, plant, scene_graph = _robot_in_scene(scenario)
        context = diagram.CreateDefaultContext()
        plant_context = plant.GetMyMutableContextFromRoot(context)
        query_port = scene_graph.get_query_output_port()
        scene_context = scene_graph.GetMyContextFromRoot(context)
        inspector = scene_graph.model_inspector()
        shapes = inspector.GetAllGeometryIds(Role.kProximity)
        obstacles = [g for g in shapes if inspector.GetName(g).startswith(OBSTACLE_PREFIX)]
        robot_shapes = [g for g in shapes if g not in obstacles]
        assert obstacles and robot_shapes
        least = []
        for q in configurations:
            plant.SetPositions(plant_context, model.plant_positions(q))
            query = query_port.Eval(scene_context)
            least.append(min(query.ComputeSignedDistancePairClosestPoints(a, b).distance
                             for a in robot_shapes for b in obstacles))
        return np.array(least)
    return clearance


@pytest.fixture(scope="session")
def stability_rows():
    """(G, h) of the ZMP's and the brake's rest rows of an StcQp's recipe for a moving period,
    the rows G v ≤ h on the command of a Linearisation: `stability_rows(qp, lin)`."""
    from stc_drake.planning.rows import Phase
    from stc_drake.planning.rows.rest import RestRows
    from stc_drake.planning.rows.zmp import ZmpRows

    def rows(qp, lin):
        families = [family for family in qp.recipe if isinstance(family, (ZmpRows, RestRows))]
        blocks = qp.blocks(lin, Phase.MOVING, families)
        return np.vstack([block.matrix for block in blocks]), np.concatenate([block.bound for block in blocks])
    return rows


@pytest.fixture(autouse=True)
def lcm_stays_in_the_process(monitor_lcm_urls):
    """Every LCM bus a test opens through stc-drake is `memq://`: no network traffic, no multicast."""
    yield


@pytest.fixture
def monitor_lcm_urls(monkeypatch):
    """Refuses any bus but `memq://` that stc-drake's station would open; returns the URLs it opened."""
    from stc_drake.hardware import station
    opened = []

    def checked_lcm(params):
        url = params.lcm_url
        if not url.startswith("memq://"):
            raise AssertionError(f"a test opened the LCM bus {url}; tests talk over memq:// only")
        opened.append(url)
        return real_lcm(params)

    def checked_buses(lcm_buses, builder):
        for name, params in lcm_buses.items():
            if params is not None and not params.lcm_url.startswith("memq://"):
                raise AssertionError(f"a test opened the LCM bus {name} at {params.lcm_url}; tests talk over "
                                     "memq:// only")
        return real_buses(lcm_buses=lcm_buses, builder=builder)

    real_lcm, real_buses = station.DrakeLcm, station.ApplyLcmBusConfig
    monkeypatch.setattr(station, "DrakeLcm", checked_lcm)
    monkeypatch.setattr(station, "ApplyLcmBusConfig", checked_buses)
    return opened


ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def quoted_lines():
    """`quoted_lines(page, *starts)`: the inline-code quotes of a page (a path from the repository's
    root) that begin with one of `starts`, their line breaks undone and cut at an ellipsis: the
    lines a page quotes of a command's output, for a test that runs the command."""
    def quotes(page, *starts):
        text = re.sub(r"\s+", " ", (ROOT / page).read_text(encoding="utf-8"))
        return [quote.split("…")[0].rstrip(", ") for quote in re.findall(r"`([^`]+)`", text)
                if quote.startswith(starts)]
    return quotes
