"""Obstacles: the velocity dampers keep every robot shape at least the safety distance away,
measured from the logged configurations alone; their rows are the signed distance's rate."""

import dataclasses

import numpy as np
import pytest

from stc_drake import build_diagram
from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import ControllerConfig, ObstacleAvoidanceConfig
from stc_drake.config.robot import ObstacleConfig
from stc_drake.config.scenario import Scenario
from stc_drake.errors import ScenarioError
from stc_drake.planning.clearance import Clearance
from stc_drake.planning.ground_forces import block_shortfall
from stc_drake.planning.qp import BINDING_TOLERANCE, CONSTRAINT_TOLERANCE
from stc_drake.planning.rows import Phase
from stc_drake.planning.rows.obstacles import OBSTACLE
from stc_drake.planning.stc_qp import ControllerStatus, StcQp, unmet_families
from stc_drake.simulation.run import simulate

SAFETY = ObstacleAvoidanceConfig().safety_distance
SAMPLE_TOLERANCE = 1e-3  # m: what the issue allows between control periods
TRACKING = 1e-3  # m


@pytest.fixture(scope="module")
def course_runs():
    runs = {}

    def run(name, *overrides):
        if (name, overrides) not in runs:
            scenario = load_scenario(f"obstacle_course:{name}", overrides=overrides)
            runs[name, overrides] = scenario, simulate(scenario)
        return runs[name, overrides]
    return run


@pytest.mark.slow
def test_the_course_is_steered_around_at_the_safety_distance_while_the_hand_tracks(course_runs, obstacle_clearance):
    scenario, result = course_runs("around")
    clearance = obstacle_clearance(scenario, result.configuration)
    assert np.min(clearance) >= SAFETY - SAMPLE_TOLERANCE
    np.testing.assert_allclose(result.clearance, clearance, atol=1e-9)  # the summary's own measure
    assert np.max(result.tracking_error()) < TRACKING
    assert np.all(result.status == ControllerStatus.OK)
    assert np.min(result.margin) >= 0.0


@pytest.mark.slow
def test_without_the_dampers_the_same_course_runs_into_the_crate(course_runs, obstacle_clearance):
    scenario, result = course_runs("around", "controller.obstacles.max_pairs=0")
    assert np.min(obstacle_clearance(scenario, result.configuration)) < 0.0  # the check can fail


@pytest.mark.slow
def test_a_target_inside_the_crate_relaxes_the_task_and_nothing_enters_it(course_runs, obstacle_clearance):
    scenario, result = course_runs("into")
    assert np.min(obstacle_clearance(scenario, result.configuration)) >= SAFETY - SAMPLE_TOLERANCE
    assert np.count_nonzero(result.status == ControllerStatus.TASK_RELAXED) > 0
    assert result.tracking_error()[-1] > 0.05  # it stopped short
    assert np.min(result.margin) >= 0.0


@pytest.mark.parametrize("seed, wheel_angles", [(0, (0.0, 0.0)), (1, (0.0, 0.0)), (2, (1.3, -2.1)),
                                                (3, (-0.4, 2.9))])
def test_a_damper_row_is_minus_the_rate_of_its_signed_distance(seed, wheel_angles, robot_in_scene):
    """Each row against central differences of its pair's signed distance along q̇ = K q̇_v.

    The scene may show the wheels turned while the rows' plant context has them at 0, as the
    controller's has: a tyre's closest point must then still move as the tyre's surface does,
    not as the wheel's material point at the context's angle would (that one's spin would
    count as approach). Drake computes the pairs with a sphere, and box–box pairs, exactly;
    the robot's cylinders against a box or a cylinder go through an iterative (GJK) solver
    whose witness points are approximate, so those pairs are not held to this tolerance."""
    rng = np.random.default_rng(seed)
    obstacles = [ObstacleConfig(name="box", size=[0.2, 0.3, 0.5], position=[0.35, 0.1, 0.25], rpy_deg=[0, 0, 20]),
                 ObstacleConfig(name="ball", shape="sphere", size=[0.08], position=[-0.1, 0.4, 0.4]),
                 ObstacleConfig(name="post", shape="cylinder", size=[0.05, 0.8], position=[-0.35, -0.2, 0.4])]
    robot, diagram, plant, scene_graph = robot_in_scene(Scenario(obstacles=obstacles))
    clearance = Clearance(robot, ObstacleAvoidanceConfig(influence_distance=2.0, max_pairs=40), braking_time=4 / 3)
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    scene_context = scene_graph.GetMyContextFromRoot(context)
    lower, upper = robot.arm_position_limits()
    q = np.concatenate([rng.uniform(-0.05, 0.05, 2), [rng.uniform(-np.pi, np.pi)], rng.uniform(lower, upper) * 0.8])

    def distances(q):
        plant.SetPositions(plant_context, robot.plant_positions(q, wheel_angles))
        found = clearance.nearest_pairs(scene_graph.get_query_output_port().Eval(scene_context))
        return {names: distance for distance, *_, names in found}

    now = distances(q)
    rows_context = plant.CreateDefaultContext()
    robot.set_state(rows_context, q, np.zeros(robot.reduced_velocity_count))
    rows = clearance.rows(rows_context, robot.velocity_map(q), scene_graph.get_query_output_port().Eval(scene_context))
    exact = [row for row, names in enumerate(rows.pairs)
             if "ball" in names[1] or "link" not in names[0] and "post" not in names[1]]
    assert len(exact) >= 6 and any("tyre" in rows.pairs[row][0] for row in exact)
    step = 1e-6
    for k in range(robot.reduced_velocity_count):
        dq = robot.velocity_map(q)[robot.configuration_rows, k]
        ahead, behind = distances(q + step * dq), distances(q - step * dq)
        for row in exact:
            names = rows.pairs[row]
            rate = (ahead[names] - behind[names]) / (2 * step)
            assert -rows.matrix[row, k] == pytest.approx(rate, abs=1e-6), (names, k)
            assert rows.distances[row] == now[names]
    # The bound is ξ (d − d_s)/(d_i − d_s), and unused rows constrain nothing.
    d_i, d_s = 2.0, SAFETY
    np.testing.assert_allclose(rows.bound[:len(rows.pairs)],
                               clearance.gain * (rows.distances[:len(rows.pairs)] - d_s) / (d_i - d_s))
    assert np.all(rows.matrix[len(rows.pairs):] == 0) and np.all(rows.bound[len(rows.pairs):] == 1)


def test_the_robot_does_not_see_itself_nor_the_ground_as_an_obstacle():
    diagram = build_diagram(load_scenario("obstacle_course:around"))
    context = diagram.CreateDefaultContext()
    query = diagram.planner_scene_graph.get_query_output_port().Eval(
        diagram.planner_scene_graph.GetMyContextFromRoot(context))
    inspector = query.inspector()
    names = {frozenset((inspector.GetName(p.id_A), inspector.GetName(p.id_B)))
             for p in query.ComputeSignedDistancePairwiseClosestPoints(np.inf)}
    assert names and all(any(name.startswith("obstacle_") for name in pair) for pair in names)


def test_obstacles_are_drawn(tmp_path):
    diagram = build_diagram(load_scenario("obstacle_course:around"))
    inspector = diagram.scene_graph.model_inspector()
    from pydrake.geometry import Role
    illustrated = [inspector.GetName(g) for g in inspector.GetAllGeometryIds(Role.kIllustration)]
    assert "obstacle_crate" in illustrated


@pytest.mark.parametrize("setting, message", [
    ("controller.obstacles.gain=5", "gain .* above"),
    ("controller.obstacles.influence_distance=0.01", "influence_distance"),
    ("controller.obstacles.max_pairs=2.5", "max_pairs: expected a whole number"),
    ("obstacles=[{name: a, shape: cone}]", r"obstacles\[0\].shape"),
    ("obstacles=[{name: a, shape: sphere, size: [1, 2]}]", r"obstacles\[0\].size"),
    ("obstacles=[{name: a}, {name: a}]", r"obstacles\[1\].name"),
])
def test_a_bad_obstacle_setting_is_named(setting, message):
    with pytest.raises(ScenarioError, match=message):
        build_diagram(load_scenario("paper_sim1", overrides=[setting]))


@pytest.mark.slow
def test_the_course_on_contact_physics_neither_touches_nor_tips(course_runs, obstacle_clearance):
    scenario, result = course_runs("around", "simulation.mode=contact")
    assert not result.tipped
    assert np.min(obstacle_clearance(scenario, result.configuration)) >= SAFETY - SAMPLE_TOLERANCE
    assert np.max(result.tracking_error()) < 2 * TRACKING


def test_a_start_inside_an_obstacle_is_refused_and_one_too_near_is_warned_of():
    from stc_drake.errors import UnstableStartWarning
    inside = "obstacles=[{name: wall, shape: box, size: [0.1, 1.0, 0.5], position: [0.0, 0.0, 0.25]}]"
    with pytest.raises(ScenarioError, match="starts .* mm inside an obstacle"):
        build_diagram(load_scenario("paper_sim1", overrides=[inside]))
    # The trunk's back face is 0.185 m behind its origin, facing +x at 180°: 2 cm from a wall at x = 0.215 m.
    near = "obstacles=[{name: wall, shape: box, size: [0.01, 1.0, 0.5], position: [0.210, 0.0, 0.25]}]"
    with pytest.warns(UnstableStartWarning, match="from an obstacle, inside the safety distance"):
        build_diagram(load_scenario("paper_sim1", overrides=[near]))


def test_an_obstacle_footprint_is_its_shadow_on_the_ground():
    from stc_drake.robots.obstacles import footprint
    box = footprint(ObstacleConfig(name="b", size=[0.2, 0.4, 0.1], position=[1.0, 2.0, 0.5], rpy_deg=[0, 0, 90]))
    np.testing.assert_allclose(box.min(axis=0), [0.8, 1.9], atol=1e-12)
    np.testing.assert_allclose(box.max(axis=0), [1.2, 2.1], atol=1e-12)
    lying = footprint(ObstacleConfig(name="c", shape="cylinder", size=[0.1, 0.4], rpy_deg=[90, 0, 0]))
    np.testing.assert_allclose(lying.max(axis=0), [0.1, 0.2], atol=1e-12)


@pytest.mark.slow
def test_one_diagram_simulated_again_in_fresh_contexts_repeats_its_run():
    """Nothing the dampers keep between periods may point into a context that is gone: the
    bench's replays, which run one diagram in one fresh Simulator after another, once found
    fewer pairs on the second run and then NaN rows, when the shapes' poses were kept by
    reference into the first run's SceneGraph context."""
    from stc_drake.tools import bench
    diagram = build_diagram(load_scenario("obstacle_course:around"))
    pair_counts = [bench.timed_solves(diagram)[1] for _ in range(3)]
    assert pair_counts[0] > 5 and pair_counts[0] == pair_counts[1] == pair_counts[2]


def _with_obstacle_row(qp, lin, row, bound):
    """`lin` with one obstacle row `row`·v ≤ `bound` and the rest of its `clearance.size` rows unused."""
    matrix = np.zeros((qp.clearance.size, row.size))
    bounds = np.ones(qp.clearance.size)
    matrix[0], bounds[0] = row, bound
    return dataclasses.replace(lin, clearance=(matrix, bounds))


@pytest.fixture(scope="module")
def moving_robot(robot):
    """An StcQp of the reference robot, and its Linearisation driving forward at 3 rad/s a wheel."""
    qp = StcQp(robot, ControllerConfig(), duration=10.0)
    q = np.array([0.0, 0.0, 0.0, np.radians(60), np.radians(-30), np.radians(-100)])
    previous = np.array([3.0, 3.0, 0.1, -0.1, 0.05])
    return qp, q, qp.linearisation(q, previous)


def test_the_relaxed_program_keeps_the_obstacle_rows_however_hard_the_task_pulls(moving_robot):
    """The hand asked into an obstacle at 1000 m/s: the task gives way, the obstacle row does not
    (a priced slack would be bought once the task's pull outweighs its price)."""
    qp, q, lin = moving_robot
    row = lin.task_jacobian[0]  # the hand's speed along world x, held 1 cm/s below the last command's
    bound = row @ lin.previous - 0.01
    command, status, binding = qp.plan(_with_obstacle_row(qp, lin, row, bound), q, np.array([1000.0, 0.0, 0.0]), 0.0)
    assert status == ControllerStatus.TASK_RELAXED
    assert row @ command <= bound + CONSTRAINT_TOLERANCE
    assert OBSTACLE in binding


def test_a_stop_keeps_an_obstacle_row_a_braking_command_meets(moving_robot):
    """A pair that needs the base to keep backing off (d < d_s): the stop brakes no further than it lets."""
    qp, q, lin = moving_robot
    row = -np.array([1.0, 1.0, 0.0, 0.0, 0.0])  # −(ω_L + ω_R) ≤ −5.9: the wheels keep turning
    command, status = qp.stop(_with_obstacle_row(qp, lin, row, -5.9))
    lower, upper = qp.limits.braking_box(lin.previous)
    assert status == ControllerStatus.SAFE_STOP
    assert row @ command <= -5.9 + CONSTRAINT_TOLERANCE
    assert row @ lower > -5.9  # the hardest braking would not have met it: the row shaped the stop


def test_where_no_braking_command_meets_an_obstacle_row_the_stop_brakes_and_misses_it_least(moving_robot):
    """A row that jumped past what one period's braking takes off (a new pair, features that
    switched): the stop is still a safe stop, and its command is the braking one that comes
    nearest to the row, by the braking box's own corner."""
    qp, q, lin = moving_robot
    row = lin.task_jacobian[0]
    lower, upper = qp.limits.braking_box(lin.previous)
    nearest = np.sum(np.minimum(row * lower, row * upper))  # the least row·v in the box
    command, status = qp.stop(_with_obstacle_row(qp, lin, row, nearest - 0.05))
    assert status == ControllerStatus.SAFE_STOP
    assert np.all(command >= lower - CONSTRAINT_TOLERANCE) and np.all(command <= upper + CONSTRAINT_TOLERANCE)
    assert row @ command == pytest.approx(nearest, abs=1e-6)


def test_a_stop_names_the_moving_rows_its_braking_command_missed(moving_robot):
    """An obstacle row that no command of the period's box meets: the period stops, and the names
    it gives are the families whose moving rows its command breaks, checked row by row here (and,
    for a block with forces of its own, by the best split of them)."""
    qp, q, lin = moving_robot
    row = lin.task_jacobian[0]
    lower, upper = qp.limits.command_box(q, lin.previous)
    least = np.sum(np.minimum(row * lower, row * upper))  # the least row·v in the command box
    blocked = _with_obstacle_row(qp, lin, row, least - 0.05)
    command, status, names = qp.plan(blocked, q, np.zeros(3), 0.0)
    assert status in (ControllerStatus.SAFE_STOP, ControllerStatus.LEAST_TIPPING_STOP)
    assert row @ command > least - 0.05 + BINDING_TOLERANCE
    assert OBSTACLE in names
    by_hand = set()
    for block in qp.blocks(blocked, Phase.MOVING):
        if block.own_variables:  # its rows at the command, with the best split of its forces
            named = unmet_families([block], command)
            missed = block_shortfall(block._replace(bound=block.bound - block.matrix @ command)) > BINDING_TOLERANCE
            assert bool(named) == missed and named <= set(block.families())
            by_hand |= named
        else:
            by_hand.update(name for name, value, bound in zip(block.families(), block.matrix @ command, block.bound)
                           if value > bound + BINDING_TOLERANCE)
    assert names == by_hand
