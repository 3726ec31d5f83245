"""A randomised soak: whatever is asked, outputs stay finite and the hard constraints hold.

`pytest tests/test_soak.py --soak-scenarios 2000` runs a larger soak.
"""

import numpy as np

from stc_drake.controller import CONSTRAINT_TOLERANCE, ControllerStatus
from stc_drake.diagram import build_diagram
from stc_drake.monitor import ZmpMonitor
from stc_drake.path import PathConfig
from stc_drake.scenario import Scenario
from stc_drake.simulation import simulate

SEED = 20261213
STABLE_MARGIN = 0.005  # m: starts closer to the edge than this are drawn again


def random_scenarios(robot, count):
    rng = np.random.default_rng(SEED)
    monitor = ZmpMonitor(robot)
    plant_context = robot.plant.CreateDefaultContext()
    lower, upper = np.degrees(robot.arm_position_limits())
    zero = np.zeros(robot.reduced_velocity_count)
    scenarios = []
    while len(scenarios) < count:
        heading = rng.uniform(-180, 180)
        arm = rng.uniform(lower, upper)
        q0 = np.concatenate([[0.0, 0.0, np.radians(heading)], np.radians(arm)])
        if monitor.evaluate(plant_context, q0, zero, zero).margin < STABLE_MARGIN:
            continue
        direction = rng.uniform(0, 2 * np.pi)
        distance = rng.uniform(0, 2.0)
        scenarios.append(Scenario(
            initial_heading_deg=heading, initial_arm_deg=arm.tolist(),
            path=PathConfig(duration=rng.uniform(2, 20),
                            displacement=[distance * np.cos(direction), distance * np.sin(direction), 0.0],
                            lift=rng.uniform(0, 0.5))))
    return scenarios


def test_soak(robot, request):
    count = request.config.getoption("--soak-scenarios")
    velocity_lower, velocity_upper = robot.velocity_limits()
    acceleration_lower, acceleration_upper = robot.acceleration_limits()
    position_lower, position_upper = robot.arm_position_limits()
    statuses = np.zeros(3, dtype=int)
    for i, scenario in enumerate(random_scenarios(robot, count)):
        result = simulate(scenario, build_diagram(scenario))
        period = scenario.controller.period
        where = f"scenario {i}: {scenario}"
        for name in ("q", "qdot_v", "u", "u_predicted", "zmp", "margin", "ee", "ee_desired", "replan"):
            assert np.all(np.isfinite(getattr(result, name))), f"{name} not finite in {where}"
        assert np.all(np.isin(result.status, list(ControllerStatus))), where
        assert result.status.size == int(np.floor(scenario.path.duration / period + 1e-9)) + 1, where
        assert np.all(result.qdot_v >= velocity_lower - CONSTRAINT_TOLERANCE), where
        assert np.all(result.qdot_v <= velocity_upper + CONSTRAINT_TOLERANCE), where
        acceleration = np.diff(result.qdot_v, axis=0) / period
        assert np.all(acceleration >= acceleration_lower - CONSTRAINT_TOLERANCE / period), where
        assert np.all(acceleration <= acceleration_upper + CONSTRAINT_TOLERANCE / period), where
        arm = result.q[:, 3:]
        assert np.all(arm >= position_lower - CONSTRAINT_TOLERANCE * period), where
        assert np.all(arm <= position_upper + CONSTRAINT_TOLERANCE * period), where
        solved = result.status != ControllerStatus.SAFE_STOP
        assert np.all(result.u_predicted[solved] <= CONSTRAINT_TOLERANCE), where
        statuses += np.bincount(result.status, minlength=3)
    print(f"\n{count} scenarios, periods: {statuses[0]} ok, {statuses[1]} task relaxed, "
          f"{statuses[2]} safe stop")
    assert statuses[1] > 0  # the soak does reach requests beyond the limits
