"""resolve: a scenario read against its model once, into an immutable description."""

import dataclasses
import warnings

import numpy as np
import pytest

from stc_drake import ResolvedScenario, ScenarioError, load_scenario, resolve
from stc_drake.errors import UnstableStartWarning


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


def test_a_start_below_the_support_force_floor_is_warned_of():
    """At rest in simulation 1 the right wheel and the caster carry 37.4 and 35.8 N (three
    supports: the loads are the statics of the weight); a 40 N floor is 4.2 N out of reach."""
    scenario = load_scenario("paper_sim1", overrides=["controller.min_support_force=40"])
    with pytest.warns(UnstableStartWarning, match=r"min_support_force = 40 N \(the least is 35.8 N\), by 4.2 N"):
        resolve(scenario)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        resolve(load_scenario("paper_sim1", overrides=["controller.min_support_force=35"]))


def test_a_push_the_wheels_cannot_hold_is_warned_of():
    """push_force's 20 N at the hand, 0.2 m off the trunk's axis, turns the robot: at rest the
    right wheel, with 17.5 N on it, would have to give 17.4 N of it, more than μ = 0.6 allows."""
    with pytest.warns(UnstableStartWarning, match="the wheels cannot hold it without slipping"):
        resolve(load_scenario("push_force"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        resolve(load_scenario("push_force", overrides=["controller.traction.friction=1.5"]))
