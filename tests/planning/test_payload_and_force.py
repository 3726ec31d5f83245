"""A payload in the hand and a force on it: the ZMP they give, checked against moment
balances worked out by hand, and the linearisation's rates against finite differences."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from stc_drake import add_stc_planner, load_robot
from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import ControllerConfig
from stc_drake.config.robot import PayloadConfig
from stc_drake.config.scenario import Scenario
from stc_drake.errors import ScenarioError
from stc_drake.planning.monitor import ZmpMonitor
from stc_drake.planning.stc_qp import StcQp
from stc_drake.simulation.run import simulate

GRAVITY = 9.81  # m/s², Drake's default
PAYLOAD = PayloadConfig(mass=2.0, centre_of_mass=[0.03, -0.02, 0.05], inertia=[0.004, 0.005, 0.006])
HEADING = np.radians(35.0)  # off the axes, so that frame mix-ups show
ZMP_TOLERANCE = 1e-9  # m: the same rigid-body sums, done two ways


def configuration(scenario, heading=HEADING):
    q = scenario.initial_configuration()
    q[:3] = [0.3, -0.2, heading]
    return q


def world_zmp(robot, q, zmp_in_trunk):
    return robot.trunk_pose(q) @ np.array([*zmp_in_trunk, robot.polygon.height])


def static_reading(robot, q, external_force=None):
    rest = np.zeros(robot.reduced_velocity_count)
    plant_context = robot.plant.CreateDefaultContext()
    return ZmpMonitor(robot).evaluate(plant_context, q, rest, rest, external_force=external_force)


def test_a_static_payload_puts_the_zmp_under_the_joint_centre_of_mass():
    bare, loaded = load_robot(Scenario()), load_robot(Scenario(payload=PAYLOAD))
    q = configuration(Scenario())
    context = bare.plant.CreateDefaultContext()
    bare.plant.SetPositions(context, bare.plant_positions(q))
    robot_mass = bare.plant.CalcTotalMass(context)
    robot_com = bare.plant.CalcCenterOfMassPositionInWorld(context)
    payload_com = bare.end_effector_frame.CalcPoseInWorld(context) @ np.array(PAYLOAD.centre_of_mass)
    expected = (robot_mass * robot_com + PAYLOAD.mass * payload_com) / (robot_mass + PAYLOAD.mass)

    reading = static_reading(loaded, q)
    assert reading.force[2] == pytest.approx((robot_mass + PAYLOAD.mass) * GRAVITY, rel=1e-12)
    np.testing.assert_allclose(world_zmp(loaded, q, reading.zmp)[:2], expected[:2], atol=ZMP_TOLERANCE)
    # The payload moved it by centimetres, not by rounding.
    assert np.linalg.norm(reading.zmp - static_reading(bare, q).zmp) > 0.01


@pytest.mark.parametrize("force", [[20.0, 0.0, 0.0], [0.0, -15.0, 0.0], [0.0, 0.0, -30.0], [12.0, 9.0, 25.0]])
def test_a_static_force_on_the_hand_shifts_the_zmp_by_the_moment_balance_about_the_ground(force):
    robot = load_robot(Scenario())
    q = configuration(Scenario())
    context = robot.plant.CreateDefaultContext()
    robot.plant.SetPositions(context, robot.plant_positions(q))
    weight = robot.plant.CalcTotalMass(context) * GRAVITY
    c = robot.plant.CalcCenterOfMassPositionInWorld(context)
    p = robot.end_effector_position(context)  # the ground is the plane z = 0
    f = np.array(force)
    # Moments about the ZMP z on the ground: weight·(c − z) − f_z·(p − z) + f_h·p_z = 0 per axis.
    expected = (weight * c[:2] - f[2] * p[:2] + p[2] * f[:2]) / (weight - f[2])

    reading = static_reading(robot, q, f)
    assert reading.force[2] == pytest.approx(weight - f[2], rel=1e-12)
    np.testing.assert_allclose(world_zmp(robot, q, reading.zmp)[:2], expected, atol=ZMP_TOLERANCE)


def test_a_force_as_a_spatial_force_adds_its_moment():
    robot = load_robot(Scenario())
    q = configuration(Scenario())
    moment = np.array([0.0, 3.0, 0.0])  # N·m about world y at the hand
    plain, twisted = static_reading(robot, q), static_reading(robot, q, np.concatenate([moment, np.zeros(3)]))
    # The ground supplies the moment's opposite; its y part in the trunk frame shifts x_zmp by τ/f_z.
    shift = robot.trunk_pose(q).rotation().inverse() @ moment
    np.testing.assert_allclose(twisted.zmp - plain.zmp, [shift[1], -shift[0]] / plain.force[2], atol=ZMP_TOLERANCE)


@pytest.mark.parametrize("scenario", [Scenario(), Scenario(payload=PAYLOAD)], ids=["bare", "payload"])
def test_the_wrench_at_rest_changes_as_its_rate_says(scenario):
    """static_rate (gravity, payload and the force that turns with the trunk) against a central
    difference of the wrench at rest along q̇ = K(q) q̇_v."""
    robot = load_robot(scenario)
    qp = StcQp(robot, ControllerConfig(), duration=10.0)
    force = np.array([0.5, -1.0, 2.0, 18.0, -7.0, -12.0])
    q = configuration(scenario)
    rest = np.zeros(robot.reduced_velocity_count)
    lin = qp.linearisation(q, rest, external_force=force)
    step = 1e-6
    for k in range(robot.reduced_velocity_count):
        dq = robot.velocity_map(q)[robot.configuration_rows, k]
        sides = [qp.linearisation(q + sign * step * dq, rest, external_force=force).static
                 for sign in (1.0, -1.0)]
        np.testing.assert_allclose(lin.static_rate[:, k], (sides[0] - sides[1]) / (2 * step), atol=1e-6)
    assert np.any(lin.static_rate[:, :2])  # the turning trunk does move the force's share


def planner_context(robot, external_force=None):
    builder = DiagramBuilder()
    planner = add_stc_planner(builder, robot, ControllerConfig(), duration=10.0)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    planner_context = planner.GetMyMutableContextFromRoot(context)
    q = Scenario().initial_configuration()
    planner.get_configuration_input_port().FixValue(planner_context, q)
    planner.get_velocity_input_port().FixValue(planner_context, np.zeros(robot.reduced_velocity_count))
    start = robot.end_effector_position_at(q)
    planner.get_end_effector_desired_position_input_port().FixValue(planner_context, start + [0.01, 0, 0])
    planner.get_end_effector_desired_velocity_input_port().FixValue(planner_context, [0.05, 0.0, 0.0])
    if external_force is not None:
        planner.get_end_effector_external_force_input_port().FixValue(planner_context, external_force)
    return planner, context


def test_an_unconnected_force_port_is_no_force(robot):
    unconnected = planner_context(robot)
    zero = planner_context(robot, np.zeros(3))
    pushed = planner_context(robot, [0.0, 0.0, -40.0])
    commands = [p.controller.next_update(p.controller.GetMyContextFromRoot(c)).command
                for p, c in (unconnected, zero, pushed)]
    margins = [p.GetOutputPort("margin").Eval(p.GetMyContextFromRoot(c))[0] for p, c in (unconnected, zero, pushed)]
    np.testing.assert_array_equal(commands[0], commands[1])
    assert margins[0] == margins[1] != margins[2]
    assert not np.allclose(commands[0], commands[2])


@pytest.mark.parametrize("system", ["controller", "monitor"])
def test_a_nan_force_is_rejected_by_name(robot, system):
    planner, context = planner_context(robot, [np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="end_effector_external_force"):
        if system == "controller":
            planner.controller.next_update(planner.controller.GetMyContextFromRoot(context))
        else:
            planner.GetOutputPort("margin").Eval(planner.GetMyContextFromRoot(context))


def test_a_force_port_of_another_size_is_refused(robot):
    with pytest.raises(ValueError, match="3 components .* or 6"):
        ZmpMonitor(robot, external_force_size=4)


@pytest.mark.parametrize("setting, message", [
    ("payload.mass=-1", "payload.mass"),
    ("payload.inertia=[0.1,0.01,0.01]", "triangle inequality"),
    ("payload.centre_of_mass=[0,0]", "payload.centre_of_mass"),
    ("external_force=[1,2]", "external_force"),
])
def test_a_bad_payload_or_force_is_named(setting, message):
    from stc_drake.simulation.diagram import build_diagram
    with pytest.raises(ScenarioError, match=message):
        build_diagram(load_scenario("paper_sim1", overrides=[setting]))


@pytest.mark.slow
def test_a_pushed_run_keeps_the_zmp_inside_where_the_monitor_sees_the_force():
    scenario = load_scenario("paper_sim1", overrides=["external_force=[0,-15,0]", "path.duration=5"])
    result = simulate(scenario)
    assert np.min(result.margin) >= 0.0
    robot = load_robot(scenario)
    # The logged margin is the pushed robot's: recompute the last sample at rest by hand.
    reading = static_reading(robot, result.configuration[-1], np.concatenate([np.zeros(3), scenario.external_force]))
    assert result.static_margin[-1] == pytest.approx(robot.polygon.margin(reading.zmp), abs=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("contact", [False, True], ids=["kinematic", "contact"])
def test_the_carried_payload_tips_the_robot_without_the_stc_and_not_with_it(paper_run, contact):
    with_stc, without = paper_run("carry_payload", contact), paper_run("carry_payload_no_stc", contact)
    assert np.min(with_stc.margin) >= 0.0 and np.all(with_stc.status == 0)
    assert np.min(without.margin) < -0.01  # centimetres outside, not rounding
    if contact:
        assert not with_stc.tipped and np.min(with_stc.normal_forces) > 10.0  # N on every support
        assert without.tipped


@pytest.mark.slow
def test_the_push_scenario_needs_the_stc(paper_scenario):
    pushed = paper_scenario("push_force")
    assert np.min(simulate(pushed).margin) >= 0.0
    pushed.controller = ControllerConfig(enforce_stc=False, stability_weight=0.0)
    assert np.min(simulate(pushed).margin) < -0.01


@pytest.mark.slow
def test_on_contact_physics_the_pushed_robots_centre_of_pressure_is_the_monitors_zmp(paper_scenario):
    """The plant, pushed for real, against the monitor's −J(q)ᵀF, on a ground of μ = 2 (the
    planner assuming its default 0.6): every support keeps the planner's 2 N floor but for
    the 0.3 N its loads may miss the plant's (docs/physical_limits.md)."""
    scenario = paper_scenario("push_force")
    scenario.simulation.mode, scenario.simulation.friction = "contact", 2.0
    result = simulate(scenario)
    assert not result.tipped and np.min(result.normal_forces) > scenario.controller.min_support_force - 0.3
    assert result.centre_of_pressure_error() < 1e-3  # m RMS, as for the unpushed paper runs
    # Without the force in the monitor, the same plant's centre of pressure is centimetres off.
    robot = load_robot(scenario)
    unpushed = [static_reading(robot, q).zmp for q in result.configuration[-10:]]
    assert np.min(np.linalg.norm(result.centre_of_pressure[-10:] - unpushed, axis=1)) > 0.02


def test_a_six_component_port_takes_a_spatial_force(robot):
    force = np.array([4.0, -3.0, -25.0])
    builder = DiagramBuilder()
    planners = [add_stc_planner(builder, robot, ControllerConfig(), duration=10.0, external_force_size=size)
                for size in (3, 6)]
    planners[1].set_name("six_component_planner")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    q = Scenario().initial_configuration()
    start = robot.end_effector_position_at(q)
    readings = []
    for planner, value in zip(planners, (force, np.concatenate([np.zeros(3), force]))):
        planner_context = planner.GetMyMutableContextFromRoot(context)
        planner.get_configuration_input_port().FixValue(planner_context, q)
        planner.get_velocity_input_port().FixValue(planner_context, np.zeros(robot.reduced_velocity_count))
        planner.get_end_effector_desired_position_input_port().FixValue(planner_context, start + [0.01, 0, 0])
        planner.get_end_effector_desired_velocity_input_port().FixValue(planner_context, [0.05, 0.0, 0.0])
        planner.get_end_effector_external_force_input_port().FixValue(planner_context, value)
        controller = planner.controller
        readings.append((controller.next_update(controller.GetMyContextFromRoot(context)).command,
                         planner.GetOutputPort("zmp").Eval(planner_context)))
    np.testing.assert_array_equal(readings[0][0], readings[1][0])
    np.testing.assert_array_equal(readings[0][1], readings[1][1])


def test_the_payload_body_has_its_mass_properties_in_the_end_effector_frame():
    """The scenario's numbers, read back from the plant: its centre of mass and principal
    moments along the end-effector frame's axes, the body welded at that frame."""
    robot = load_robot(Scenario(payload=PAYLOAD))
    plant = robot.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, robot.plant_positions(configuration(Scenario())))
    body = plant.GetBodyByName("payload")
    X_WE = robot.end_effector_frame.CalcPoseInWorld(context)
    X_WB = body.EvalPoseInWorld(context)
    np.testing.assert_allclose(X_WB.GetAsMatrix4(), X_WE.GetAsMatrix4(), atol=1e-12)
    inertia = body.default_spatial_inertia()
    assert inertia.get_mass() == PAYLOAD.mass
    np.testing.assert_allclose(inertia.get_com(), PAYLOAD.centre_of_mass, atol=1e-15)
    about_com = inertia.Shift(inertia.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
    np.testing.assert_allclose(about_com, np.diag(PAYLOAD.inertia), atol=1e-15)
