"""resolve: a scenario read against its model once, into an immutable description."""

import dataclasses
import warnings

import numpy as np
import pytest

from stc_drake import ResolvedScenario, ScenarioError, load_robot, load_scenario, resolve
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


GRAVITY = 9.81  # m/s², the plant's


def _carry_payload_at_rest(uncertainty):
    """carry_payload with `uncertainty`: its scenario, and at its start, worked from the plant:
    the robot's mass (kg, the 2 kg load with it), centre of mass and hand (world, m, the trunk at
    the origin heading along x), the ground's height (m) and edge 1's inward normal and a point."""
    scenario = load_scenario("carry_payload", overrides=[f"controller.uncertainty={uncertainty}"])
    robot = load_robot(scenario)
    q0 = scenario.initial_configuration(robot)
    context = robot.plant.CreateDefaultContext()
    robot.set_state(context, q0, np.zeros(robot.reduced_velocity_count))
    mass = robot.plant.CalcTotalMass(context)
    centre = robot.plant.CalcCenterOfMassPositionInWorld(context)
    hand = robot.end_effector_position(context)
    ground = robot.trunk_pose(q0).translation()[2] + robot.polygon.height
    first, second = robot.polygon.vertices[0, :2], robot.polygon.vertices[1, :2]
    along = (second - first) / np.linalg.norm(second - first)
    inward = np.array([along[1], -along[0]])  # the inside lies to the right of a clockwise edge
    return scenario, mass, centre, hand, ground, lambda point: float(inward @ (point[:2] - first))


def test_an_uncertainty_that_leaves_no_room_to_move_is_warned_of_with_each_entry_s_share():
    """A first guess on carry_payload: the robot's 18 kg and its 2 kg load stand 19.1 mm inside
    edge 1, the hand 0.60 m up. The heavier robot of the set carries 1.5 kg more at the hand,
    moving its ZMP towards edge 1, and an 18 N push at the hand takes P h/W of the rest; the
    mass scale moves no ZMP."""
    scenario, mass, centre, hand, ground, inside = _carry_payload_at_rest(
        "{payload_mass: 1.5, mass_scale: 0.1, push_force: 18.0}")
    heavier = mass + 1.5
    distance = inside(centre)
    payload = distance - inside((mass * centre + 1.5 * hand) / heavier)
    push = 18.0 * (hand[2] - ground) / (heavier * GRAVITY)
    short = payload + push + 0.002 - distance
    assert (round(1e3 * distance, 1), round(1e3 * push, 1), round(1e3 * payload, 1)) == (19.1, 51.0, 17.1)
    with pytest.warns(UnstableStartWarning) as caught:
        resolve(scenario)
    message = " ".join(str(warning.message) for warning in caught)
    assert (f"controller.uncertainty leaves no room to move from the start: at rest the ZMP lies "
            f"{1e3 * distance:.1f} mm inside edge 1, of which controller.zmp_margin keeps 2.0 mm, push_force 18 N "
            f"takes {1e3 * push:.1f} mm and payload_mass 1.5 kg takes {1e3 * payload:.1f} mm: {1e3 * short:.1f} mm "
            "more than there is (for the robot of the set carrying 1.5 kg more); mass_scale 0.1 takes none of it"
            ) in message
    assert "expect TASK_RELAXED periods, and SAFE_STOP ones" in message


def test_a_modest_uncertainty_that_fits_the_room_at_the_start_is_not_warned_of():
    """0.5 kg either way and a 3 N push take 6.0 and 8.9 mm of carry_payload's 17.1 mm (19.1 mm
    inside edge 1, less the 2 mm margin)."""
    scenario, mass, centre, hand, ground, inside = _carry_payload_at_rest(
        "{payload_mass: 0.5, mass_scale: 0.1, push_force: 3.0}")
    heavier = mass + 0.5
    payload = inside(centre) - inside((mass * centre + 0.5 * hand) / heavier)
    push = 3.0 * (hand[2] - ground) / (heavier * GRAVITY)
    assert inside(centre) - 0.002 - payload - push == pytest.approx(0.0022, abs=1e-4)  # m left
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        resolve(scenario)
