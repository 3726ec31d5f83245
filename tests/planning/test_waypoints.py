"""A path of waypoints: the cubic through them, at rest at both ends, from YAML and as a system."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import PathConfig
from stc_drake.errors import ScenarioError
from stc_drake.planning.path import EndEffectorPathSource, WaypointPath, end_effector_path
from stc_drake.simulation.run import simulate

WAYPOINTS = [[1.0, 0.2, 0.0, 0.0], [2.5, 0.2, 0.3, 0.1], [4.0, 0.0, 0.1, 0.0]]
START = np.array([0.3, -0.2, 0.5])


def test_the_path_passes_every_waypoint_at_its_time_at_rest_at_both_ends():
    path = end_effector_path(PathConfig(duration=5.0, waypoints=WAYPOINTS), START)
    assert isinstance(path, WaypointPath)
    np.testing.assert_allclose(path.position(0.0), START, atol=1e-12)
    for t, *offset in WAYPOINTS:
        np.testing.assert_allclose(path.position(t), START + offset, atol=1e-12)
    np.testing.assert_allclose(path.velocity(1e-9), 0.0, atol=1e-6)
    np.testing.assert_allclose(path.velocity(4.0 - 1e-9), 0.0, atol=1e-6)
    np.testing.assert_allclose(path.position(4.7), START + WAYPOINTS[-1][1:], atol=1e-12)  # resting after
    assert np.all(path.velocity(4.7) == 0) and np.all(path.velocity(-1.0) == 0)
    for t in (0.3, 1.7, 3.2):  # the velocity is the position's rate
        step = 1e-6
        rate = (path.position(t + step) - path.position(t - step)) / (2 * step)
        np.testing.assert_allclose(path.velocity(t), rate, atol=1e-6)


def test_without_waypoints_the_path_is_the_paper_s_cosine_move():
    path = end_effector_path(PathConfig(), START)
    np.testing.assert_allclose(path.position(10.0), START + PathConfig().displacement, atol=1e-12)


def test_the_path_source_outputs_the_waypoint_path_from_its_start():
    source = EndEffectorPathSource(PathConfig(duration=5.0, waypoints=WAYPOINTS))
    context = source.CreateDefaultContext()
    source.set_start(context, START)
    simulator = Simulator(source, context)
    simulator.AdvanceTo(2.5)
    np.testing.assert_allclose(source.get_position_output_port().Eval(context), START + WAYPOINTS[1][1:],
                               atol=1e-12)


@pytest.mark.parametrize("waypoints, words", [
    ("[[1.0, 0.2, 0.0]]", r"path.waypoints\[0\] must be 4 finite numbers"),
    ("[[1.0, 0.2, 0.0, 0.0], [0.5, 0.0, 0.0, 0.0]]", "times must increase"),
    ("[[0.0, 0.2, 0.0, 0.0]]", "from above 0"),
    ("[[12.0, 0.2, 0.0, 0.0]]", "at most path.duration = 10 s"),
])
def test_bad_waypoints_are_named(waypoints, words):
    with pytest.raises(ScenarioError, match=words):
        simulate(load_scenario("paper_sim1", overrides=[f"path.waypoints={waypoints}"]))


@pytest.mark.slow
def test_the_bundled_circle_is_followed_through_every_waypoint():
    scenario = load_scenario("circle")
    result = simulate(scenario)
    start = result.end_effector_desired_position[0]
    k = int(np.argmin(np.abs(result.t - 4.0)))  # halfway round, on the log's grid
    np.testing.assert_allclose(result.end_effector_desired_position[k], start + [-0.3, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(result.end_effector_desired_position[-1], start, atol=1e-9)  # back where it began
    assert np.max(result.tracking_error()) < 0.002  # m
    assert np.min(result.margin) > 0
