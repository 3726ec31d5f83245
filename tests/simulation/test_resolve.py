"""resolve: a scenario read against its model once, into an immutable description."""

import dataclasses

import numpy as np
import pytest

from stc_drake import ResolvedScenario, ScenarioError, load_scenario, resolve


def test_the_resolved_scenario_holds_what_the_model_and_the_scenario_give():
    scenario = load_scenario("paper_sim1")
    resolved = resolve(scenario)
    robot = resolved.robot
    q0 = np.array([0.0, 0.0, np.pi, *np.radians([-120.0, -30.0, -100.0])])  # the paper's simulation 1
    np.testing.assert_allclose(resolved.initial_configuration, q0, atol=1e-15)
    np.testing.assert_allclose(resolved.end_effector_start, robot.end_effector_position_at(q0), atol=1e-15)
    assert resolved.braking_time == pytest.approx(8.0 / 6.0)  # the wheels' 8 rad/s at 6 rad/s²
    # At rest the zero-moment point is the centre of mass's ground projection.
    context = robot.plant.CreateDefaultContext()
    robot.set_state(context, q0, np.zeros(robot.reduced_velocity_count))
    assert resolved.initial_margin == pytest.approx(robot.static_margin(context, q0), abs=1e-12)
    np.testing.assert_array_equal(resolved.external_force, np.zeros(6))


def test_the_resolved_scenario_cannot_change():
    scenario = load_scenario("paper_sim1")
    resolved = resolve(scenario)
    with pytest.raises(dataclasses.FrozenInstanceError):
        resolved.braking_time = 1.0
    with pytest.raises(ValueError):
        resolved.initial_configuration[0] = 1.0
    scenario.controller.period = 0.005  # the caller's scenario is the caller's
    assert resolved.scenario.controller.period == 0.02
    assert isinstance(resolved, ResolvedScenario)


def test_a_value_the_model_refuses_is_one_scenario_error():
    scenario = load_scenario("paper_sim1")
    scenario.initial_arm_deg = [-120.0, -95.0, -100.0]  # arm joint 2 beyond its ±90°
    with pytest.raises(ScenarioError, match="initial_arm_deg: joint 'arm_joint_2' starts at -95°"):
        resolve(scenario)
