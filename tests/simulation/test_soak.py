"""A randomised soak: whatever is asked, at any period, on any polygon, the robot stays upright.

Random stable starts, random and often infeasible paths, control periods from
1 to 50 ms, support polygons of 3 to 32 vertices (regular and random convex)
and λ0 of 0, the default and ten times it; a third of the robots carry a
payload of up to 2 kg, and a third of the runs have up to three random
obstacles around the start. A sixth of the runs are on TIAGo (example-robot-data),
on the hexagon of its wheels and casters, from random torso and arm poses. In every sample of every run the ZMP stays
inside, no limit is exceeded, nothing is non-finite, no shape comes nearer an
obstacle than the safety distance (less 1 mm), and the run ends statically
stable. `pytest tests/simulation/test_soak.py --soak-scenarios 1000 -s` runs a
larger soak and prints its counts.
"""

import time
import warnings

import numpy as np
import pytest

from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import ControllerConfig, PathConfig
from stc_drake.config.robot import SHAPES, ObstacleConfig, PayloadConfig, RobotDescription
from stc_drake.config.scenario import Scenario
from stc_drake.errors import ScenarioError, UnstableStartWarning
from stc_drake.planning.clearance import least_clearance
from stc_drake.planning.monitor import ZmpMonitor
from stc_drake.planning.qp import CONSTRAINT_TOLERANCE
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.robots.model_files import load_robot
from stc_drake.robots.synthetic import regular_support_polygon
from stc_drake.simulation.diagram import build_diagram
from stc_drake.simulation.run import simulate

pytestmark = pytest.mark.slow

SEED = 20261214
STABLE_MARGIN = 0.005  # m: starts closer to the edge than this are drawn again
PERIODS = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05]  # s
WEIGHTS = [0.0, ControllerConfig.stability_weight, 10 * ControllerConfig.stability_weight]
POLYGON_CENTRE = np.array([-0.035, 0.0])  # m, in the trunk frame


def random_polygon(rng):
    """Clockwise vertices (m, trunk frame) of a regular or a random convex polygon of 3–32 vertices."""
    count = int(rng.integers(3, 33))
    if rng.random() < 0.5:
        return regular_support_polygon(count, radius=rng.uniform(0.10, 0.20))
    # Distinct angles on an ellipse: always strictly convex.
    angles = np.sort(rng.choice(np.arange(720), size=count, replace=False))[::-1] * np.pi / 360
    axes = rng.uniform(0.10, 0.20, size=2)
    return [[POLYGON_CENTRE[0] + axes[0] * np.cos(a), POLYGON_CENTRE[1] + axes[1] * np.sin(a), -0.1]
            for a in angles]


def random_payload(rng):
    """No payload, or one of up to 2 kg up to 5 cm off the end effector."""
    if rng.random() < 2 / 3:
        return PayloadConfig()
    mass = rng.uniform(0.2, 2.0)
    a, b, c = rng.uniform(0.02, 0.15, size=3)  # a solid box's edges (m)
    moments = mass / 12 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    return PayloadConfig(mass=mass, centre_of_mass=rng.uniform(-0.05, 0.05, size=3).tolist(), inertia=moments.tolist())


def random_obstacles(rng):
    """No obstacles, or one to three boxes, spheres and cylinders 0.3–1.2 m from the start."""
    if rng.random() < 2 / 3:
        return []
    obstacles = []
    for i in range(int(rng.integers(1, 4))):
        shape = str(rng.choice(list(SHAPES)))
        size = {"box": rng.uniform(0.05, 0.4, size=3), "sphere": rng.uniform(0.03, 0.2, size=1),
                "cylinder": [rng.uniform(0.03, 0.2), rng.uniform(0.1, 0.8)]}[shape]
        bearing, distance = rng.uniform(0, 2 * np.pi), rng.uniform(0.3, 1.2)
        obstacles.append(ObstacleConfig(
            name=f"o{i}", shape=shape, size=[float(s) for s in size],
            position=[distance * np.cos(bearing), distance * np.sin(bearing), rng.uniform(0.0, 0.8)],
            rpy_deg=rng.uniform(-180, 180, size=3).tolist()))
    return obstacles


def starts_clear(scenario):
    """Whether the robot starts farther than the safety distance (and 1 cm) from every obstacle."""
    if not scenario.obstacles:
        return True
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableStartWarning)  # a start too near is drawn again
        try:
            diagram = build_diagram(scenario)
        except ScenarioError as error:  # and so is one inside an obstacle: TIAGo's arm reaches far
            if "inside an obstacle" in str(error):
                return False
            raise
    start = least_clearance(diagram.robot, diagram.planner_scene_graph, [scenario.initial_configuration(diagram.robot)])
    return start[0] > scenario.controller.obstacles.safety_distance + 0.01


def random_scenarios(count):
    rng = np.random.default_rng(SEED)
    extras = np.random.default_rng(SEED + 1)  # payloads and obstacles: a stream of their own
    robots = np.random.default_rng(SEED + 2)  # which robot: another
    tiago = load_scenario("tiago_reach")
    scenarios = []
    while len(scenarios) < count:
        if robots.random() < 1 / 6:
            base = Scenario(model_url=tiago.model_url, robot=tiago.robot, payload=random_payload(extras))
        else:
            base = Scenario(robot=RobotDescription(support_polygon=random_polygon(rng)), payload=random_payload(extras))
        robot = load_robot(base)
        monitor = ZmpMonitor(robot)
        plant_context = robot.plant.CreateDefaultContext()
        lower, upper = robot.arm_position_limits()
        zero = np.zeros(robot.reduced_velocity_count)
        heading = rng.uniform(-180, 180)
        q0 = np.concatenate([[0.0, 0.0, np.radians(heading)], rng.uniform(lower, upper)])
        if monitor.evaluate(plant_context, q0, zero, zero).margin < STABLE_MARGIN:
            continue
        period = float(rng.choice(PERIODS))
        direction = rng.uniform(0, 2 * np.pi)
        distance = rng.uniform(0, 2.0)
        scenario = Scenario(
            model_url=base.model_url, robot=base.robot, payload=base.payload, obstacles=random_obstacles(extras),
            initial_heading_deg=heading, initial_arm_deg=(q0[3:] / robot.arm_scenario_scale).tolist(),
            path=PathConfig(duration=rng.uniform(1, 6),
                            displacement=[distance * np.cos(direction), distance * np.sin(direction),
                                          rng.uniform(-0.3, 0.3)],
                            lift=rng.uniform(0, 0.5)),
            controller=ControllerConfig(period=period, stability_weight=float(rng.choice(WEIGHTS))),
            log_period=period)
        if starts_clear(scenario):
            scenarios.append(scenario)
    return scenarios


def check_run(scenario, result, robot, where):
    """The promises of one run, sample by sample; returns the counts of periods by status."""
    period = scenario.controller.period
    for name in ("configuration", "velocity_command", "stability_twists", "predicted_stability_twists", "zmp",
                 "margin", "static_margin", "end_effector_position", "end_effector_desired_position", "replan"):
        assert np.all(np.isfinite(getattr(result, name))), f"{name} not finite in {where}"
    assert result.t[-1] == scenario.path.duration, where
    assert np.all(np.isin(result.status, list(ControllerStatus))), where
    velocity_lower, velocity_upper = robot.velocity_limits()
    acceleration_lower, acceleration_upper = robot.acceleration_limits()
    position_lower, position_upper = robot.arm_position_limits()
    assert np.all(result.velocity_command >= velocity_lower - CONSTRAINT_TOLERANCE), where
    assert np.all(result.velocity_command <= velocity_upper + CONSTRAINT_TOLERANCE), where
    # The command changes once a period, also before a last sample at T off the grid.
    assert np.all(result.acceleration >= acceleration_lower - CONSTRAINT_TOLERANCE / period), where
    assert np.all(result.acceleration <= acceleration_upper + CONSTRAINT_TOLERANCE / period), where
    arm = result.configuration[:, 3:]
    assert np.all(arm >= position_lower - CONSTRAINT_TOLERANCE * period), where
    assert np.all(arm <= position_upper + CONSTRAINT_TOLERANCE * period), where
    assert np.min(result.margin) >= 0.0, f"the ZMP left the polygon ({np.min(result.margin):.4g} m) in {where}"
    assert result.static_margin[-1] > 0.0, f"ends statically unstable in {where}"
    if scenario.obstacles:  # the result's clearance is checked against every pair on its own in test_obstacles
        least = np.min(result.clearance)
        assert least >= scenario.controller.obstacles.safety_distance - 1e-3, \
            f"came {1e3 * least:.1f} mm near an obstacle in {where}"
    return result.periods_by_status


def test_soak(request):
    count = request.config.getoption("--soak-scenarios")
    start = time.perf_counter()
    statuses = np.zeros(len(ControllerStatus), dtype=int)
    least_margin = np.inf
    payloads = obstacle_runs = tiago_runs = 0
    least_clearance_seen = np.inf
    for i, scenario in enumerate(random_scenarios(count)):
        result = simulate(scenario)
        robot = load_robot(scenario)
        where = (f"soak scenario {i} ({scenario.model_url.rpartition('/')[2]}, period {scenario.controller.period} s, "
                 f"{robot.polygon.vertex_count} vertices, λ0 {scenario.controller.stability_weight}, "
                 f"payload {scenario.payload.mass:.2f} kg, {len(scenario.obstacles)} obstacles)")
        statuses += check_run(scenario, result, robot, where)
        payloads += scenario.payload.present
        obstacle_runs += bool(scenario.obstacles)
        tiago_runs += "tiago" in scenario.model_url
        if scenario.obstacles:
            least_clearance_seen = min(least_clearance_seen, float(np.min(result.clearance)))
        least_margin = min(least_margin, float(np.min(result.margin)))
    print(f"\n{count} scenarios in {time.perf_counter() - start:.0f} s, none tipped (least margin "
          f"{1e3 * least_margin:.2f} mm; {payloads} with a payload, {obstacle_runs} among obstacles, "
          f"{tiago_runs} on TIAGo, "
          f"least clearance {1e3 * least_clearance_seen:.1f} mm); periods: "
          + ", ".join(
              f"{n} {status.name.lower()}" for n, status in zip(statuses, ControllerStatus)))
    assert statuses[ControllerStatus.TASK_RELAXED] > 0  # the soak does reach requests beyond the limits
    if count >= 10:
        assert payloads > 0 and obstacle_runs > 0 and tiago_runs > 0
