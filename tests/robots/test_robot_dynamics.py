"""Frames and signs of the support wrench, checked against independent computations."""

import numpy as np
import pytest
from pydrake.multibody.tree import MultibodyForces

from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import ControllerConfig
from stc_drake.geometry.differential_drive import base_acceleration_bias, nonholonomic_map
from stc_drake.planning.controller import StcQpController
from stc_drake.planning.monitor import ZmpMonitor
from stc_drake.robots.model_files import load_robot
from stc_drake.robots.robot_model import check_gravity_route, gravity_as_base_acceleration

GRAVITY = 9.81
CONFIGURATIONS = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.3, -0.2, np.pi, np.radians(-120), np.radians(-30), np.radians(-100)],
    [1.0, 2.0, 0.7, np.radians(60), np.radians(-30), np.radians(-100)],
    [-0.5, 0.1, -2.0, 1.0, 0.8, -1.2],
]
MOTIONS = [  # (q̇_v, q̈_v)
    ([3.0, 1.0, 0.5, -0.4, 0.3], [2.0, -1.0, 1.0, 0.5, -2.0]),
    ([-2.0, 4.0, -1.0, 1.0, 2.0], [-5.0, 3.0, -1.5, 1.8, 0.2]),
]


def trunk_frame_point(robot, q, p_W):
    return robot.trunk_pose(q).inverse() @ p_W


@pytest.mark.parametrize("q", CONFIGURATIONS)
def test_at_rest_the_zmp_is_the_centre_of_mass_ground_projection(robot, q):
    monitor = ZmpMonitor(robot)
    plant = robot.plant
    context = plant.CreateDefaultContext()
    zero = np.zeros(5)
    reading = monitor.evaluate(context, q, zero, zero)
    com_T = trunk_frame_point(robot, q, plant.CalcCenterOfMassPositionInWorld(context))
    weight = plant.CalcTotalMass(context) * GRAVITY
    np.testing.assert_allclose(reading.force, [0, 0, weight], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(reading.zmp, com_T[:2], atol=1e-12)
    np.testing.assert_allclose(reading.twists, -weight * robot.polygon.edge_distances(com_T[:2]),
                               atol=1e-9)


def plant_context_at(robot, q, qdot_v):
    context = robot.plant.CreateDefaultContext()
    robot.set_state(context, q, qdot_v)
    return context


@pytest.mark.parametrize("q", CONFIGURATIONS[1:])
@pytest.mark.parametrize("qdot_v, qddot_v", MOTIONS)
def test_support_wrench_is_the_rate_of_change_of_momentum_minus_gravity(robot, q, qdot_v, qddot_v):
    """F^S about a fixed world point = dh/dt − weight moment, by central differences."""
    q, qdot_v, qddot_v = (np.array(x, dtype=float) for x in (q, qdot_v, qddot_v))
    plant = robot.plant
    point = np.array([0.3, -0.4, 0.0])  # fixed in the world
    qdot = nonholonomic_map(q, robot.geometry) @ qdot_v
    qddot = nonholonomic_map(q, robot.geometry) @ qddot_v
    qddot[:3] += base_acceleration_bias(q[2], qdot_v, robot.geometry)

    def momentum(h):
        q_h = q + h * qdot + 0.5 * h * h * qddot
        context = plant_context_at(robot, q_h, qdot_v + h * qddot_v)
        return plant.CalcSpatialMomentumInWorldAboutPoint(context, point).get_coeffs()

    h = 1e-4
    h_dot = (momentum(h) - momentum(-h)) / (2 * h)  # [angular; linear] about the point, world frame
    context = plant_context_at(robot, q, qdot_v)
    mass = plant.CalcTotalMass(context)
    com = plant.CalcCenterOfMassPositionInWorld(context)
    weight = np.array([0, 0, -mass * GRAVITY])
    expected_force_W = h_dot[3:] - weight
    expected_moment_W = h_dot[:3] - np.cross(com - point, weight)

    reading = ZmpMonitor(robot).evaluate(context, q, qdot_v, qddot_v)
    R_WT = robot.trunk_pose(q).rotation()
    force_W = R_WT @ reading.force
    moment_about_point_W = R_WT @ reading.moment + np.cross(
        robot.trunk_pose(q).translation() - point, force_W)
    np.testing.assert_allclose(force_W, expected_force_W, rtol=1e-6, atol=1e-5)
    np.testing.assert_allclose(moment_about_point_W, expected_moment_W, rtol=1e-6, atol=1e-5)


@pytest.mark.parametrize("q", CONFIGURATIONS)
def test_wheels_roll_without_slipping(robot, q):
    """The plant velocity from K(q) leaves each wheel's ground contact point at rest."""
    qdot_v = np.array([2.0, -1.0, 0.3, 0.2, -0.1])
    context = plant_context_at(robot, q, qdot_v)
    for joint in robot.wheel_joints:
        wheel = joint.child_body()
        X_WW = wheel.EvalPoseInWorld(context)
        contact_W = X_WW.translation() - np.array([0, 0, robot.geometry.wheel_radius])
        V = wheel.EvalSpatialVelocityInWorld(context)
        velocity = V.translational() + np.cross(V.rotational(), contact_W - X_WW.translation())
        np.testing.assert_allclose(velocity, 0.0, atol=1e-14)
        assert contact_W[2] == pytest.approx(0.0, abs=1e-15)  # the wheel touches the ground


def test_controller_linearisation_is_exact_at_a_steady_command(robot):
    """With q̇_v = q̇_v,prev (q̈_v = 0) the predicted twists equal the monitor's."""
    controller = StcQpController(robot, ControllerConfig(), duration=10.0)
    context = robot.plant.CreateDefaultContext()
    q = np.array(CONFIGURATIONS[2])
    command = np.array([3.0, 1.0, 0.5, -0.4, 0.3])
    A_T, B_T = controller.qp.command_twists(controller.qp.linearisation(q, command))
    actual = ZmpMonitor(robot).evaluate(context, q, command, np.zeros(5)).twists
    np.testing.assert_allclose(A_T @ command + B_T, actual, rtol=1e-10, atol=1e-9)


def test_controller_linearisation_is_exact_from_rest(robot):
    """From rest, q̇_v over one period means q̈_v = q̇_v/Δt and no velocity terms."""
    config = ControllerConfig()
    controller = StcQpController(robot, config, duration=10.0)
    context = robot.plant.CreateDefaultContext()
    q = np.array(CONFIGURATIONS[1])
    command = np.array([-2.0, 4.0, -1.0, 1.0, 2.0]) * 0.01
    A_T, B_T = controller.qp.command_twists(controller.qp.linearisation(q, np.zeros(5)))
    actual = ZmpMonitor(robot).evaluate(context, q, np.zeros(5), command / config.period).twists
    np.testing.assert_allclose(A_T @ command + B_T, actual, rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("q", CONFIGURATIONS)
def test_linearised_wrenches_are_the_monitors(robot, q):
    """The linearisation's wrench at rest, its bias and its inertia against exact inverse dynamics."""
    controller = StcQpController(robot, ControllerConfig(), duration=10.0)
    monitor = ZmpMonitor(robot)
    context = robot.plant.CreateDefaultContext()
    previous = np.array([3.0, 1.0, 0.5, -0.4, 0.3])
    lin = controller.qp.linearisation(np.array(q), previous)

    def wrench(velocity, acceleration):
        reading = monitor.evaluate(context, np.array(q), velocity, acceleration)
        return np.concatenate([reading.force, reading.moment])
    zero = np.zeros(5)
    np.testing.assert_allclose(lin.static, wrench(zero, zero), atol=1e-9)
    np.testing.assert_allclose(lin.bias, wrench(previous, zero), atol=1e-9)
    acceleration = np.array([2.0, -1.0, 1.0, 0.5, -2.0])
    np.testing.assert_allclose(lin.inertia @ acceleration, wrench(previous, acceleration) - lin.bias, atol=1e-9)
    # The products' rate against a central difference in q̇_v of the monitor's wrench.
    step, h = np.array([0.4, -1.0, 0.2, 0.7, -0.3]), 1e-4
    finite_difference = (wrench(previous + h * step, zero) - wrench(previous - h * step, zero)) / (2 * h)
    np.testing.assert_allclose(lin.products_rate @ step, finite_difference, atol=1e-6)


@pytest.mark.parametrize("q", CONFIGURATIONS)
def test_static_rate_is_the_derivative_of_the_wrench_at_rest(robot, q):
    """static_rate·q̇_v against central differences of the monitor's wrench at rest, moving
    the whole configuration by K q̇_v: only the arm changes it, the base's motion does not."""
    controller = StcQpController(robot, ControllerConfig(), duration=10.0)
    monitor = ZmpMonitor(robot)
    context = robot.plant.CreateDefaultContext()
    q = np.array(q)
    qdot_v = np.array([2.0, -1.0, 0.3, 0.2, -0.1])
    lin = controller.qp.linearisation(q, np.zeros(5))
    qdot = nonholonomic_map(q, robot.geometry) @ qdot_v
    zero, h = np.zeros(5), 1e-6

    def at_rest(q_at):
        reading = monitor.evaluate(context, q_at, zero, zero)
        return np.concatenate([reading.force, reading.moment])
    finite_difference = (at_rest(q + h * qdot) - at_rest(q - h * qdot)) / (2 * h)
    np.testing.assert_allclose(lin.static_rate @ qdot_v, finite_difference, atol=1e-6)
    np.testing.assert_array_equal(lin.static_rate[:, :2], 0.0)


def test_end_effector_jacobian_through_the_nonholonomic_map(robot):
    """J_v q̇_v is the end effector's velocity when the robot moves by q̇ = K q̇_v."""
    controller = StcQpController(robot, ControllerConfig(), duration=10.0)
    q = np.array(CONFIGURATIONS[3])
    qdot_v = np.array([1.0, 2.0, -0.5, 0.4, 0.3])
    lin = controller.qp.linearisation(q, np.zeros(5))
    qdot = nonholonomic_map(q, robot.geometry) @ qdot_v
    h = 1e-6

    def ee(q_at):
        return robot.end_effector_position_at(q_at)
    finite_difference = (ee(q + h * qdot) - ee(q - h * qdot)) / (2 * h)
    np.testing.assert_allclose(lin.task_jacobian @ qdot_v, finite_difference, atol=1e-8)


@pytest.mark.parametrize("q", CONFIGURATIONS)
def test_plant_velocity_map_is_the_papers_K_in_the_plants_order(robot, q):
    K_plant = robot.velocity_map(q)
    np.testing.assert_array_equal(K_plant[robot.configuration_rows], nonholonomic_map(q, robot.geometry))
    # The wheel joints turn at their own rates, and nothing else moves the plant.
    wheel_rows = [joint.velocity_start() for joint in robot.wheel_joints]
    np.testing.assert_array_equal(K_plant[wheel_rows], np.eye(2, 5))
    other = np.setdiff1d(np.arange(K_plant.shape[0]), np.concatenate([robot.configuration_rows, wheel_rows]))
    np.testing.assert_array_equal(K_plant[other], 0.0)
    # `plant_velocities`, which writes K q̇_v without forming K, is that product.
    qdot_v = np.array([3.0, -1.0, 0.5, -0.4, 0.3])
    np.testing.assert_allclose(robot.plant_velocities(q, qdot_v), K_plant @ qdot_v, rtol=0, atol=1e-15)


def test_support_wrench_port_is_force_then_moment_in_the_trunk_frame(robot):
    """At rest with heading θ: f = (0, 0, mg) and τ = c_T × f, whatever θ is."""
    monitor = ZmpMonitor(robot)
    context = monitor.CreateDefaultContext()
    q = np.array(CONFIGURATIONS[2])
    monitor.get_configuration_input_port().FixValue(context, q)
    monitor.get_velocity_input_port().FixValue(context, np.zeros(5))
    monitor.get_acceleration_input_port().FixValue(context, np.zeros(5))
    wrench = monitor.get_support_wrench_output_port().Eval(context)
    plant_context = plant_context_at(robot, q, np.zeros(5))
    weight = robot.plant.CalcTotalMass(plant_context) * GRAVITY
    com_T = trunk_frame_point(robot, q, robot.plant.CalcCenterOfMassPositionInWorld(plant_context))
    np.testing.assert_allclose(wrench[:3], [0, 0, weight], atol=1e-9)
    np.testing.assert_allclose(wrench[3:], np.cross(com_T, [0, 0, weight]), atol=1e-9)


@pytest.mark.parametrize("name", ["paper_sim2", "carry_payload", "tiago_fast_reach_payload"])
def test_inverse_dynamics_is_the_plants_with_gravity_apart(name):
    """`inverse_dynamics` takes gravity as the base accelerating up at g, in one call: on random
    states of the reference robot, with a payload, and of TIAGo (torso, held head and payload),
    it is Drake's M v̇ + C v less the plant's own gravity forces, every entry, to 1e-9 of their
    scale."""
    robot = load_robot(load_scenario(name))
    plant = robot.plant
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(3)
    lower, upper = robot.arm_position_limits()
    nv = robot.reduced_velocity_count
    for _ in range(10):
        q = np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(lower, upper)])
        qdot_v, qddot_v = rng.uniform(-2, 2, nv), rng.uniform(-5, 5, nv)
        forces = robot.inverse_dynamics(context, q, qdot_v, qddot_v)
        K = robot.set_state(context, q, qdot_v)
        vdot = K @ qddot_v + robot.velocity_map_bias(q, qdot_v)
        expected = (plant.CalcInverseDynamics(context, vdot, MultibodyForces(plant))
                    - plant.CalcGravityGeneralizedForces(context))
        np.testing.assert_allclose(forces, expected, rtol=0, atol=1e-9 * np.max(np.abs(expected)))


@pytest.mark.parametrize("q", CONFIGURATIONS)
def test_biases_of_several_commands_are_each_commands_base_acceleration(robot, q):
    """`velocity_map_biases` puts each command's base acceleration bias (ẍ_t, ÿ_t of
    `base_acceleration_bias`, held to a finite difference of the base's motion in its own test)
    at the base's translational velocities of the plant, zero elsewhere, row by row; one
    command's `velocity_map_bias` is its row; and K̇ q̇_v is quadratic in the wheel rates: the
    bias of 2 q̇_v is four times that of q̇_v."""
    rng = np.random.default_rng(7)
    commands = rng.uniform(-3, 3, (5, robot.reduced_velocity_count))
    biases = robot.velocity_map_biases(q, commands)
    base = robot.base_body.floating_velocities_start_in_v()  # its velocities are [ω; v], v in the world
    for command, bias in zip(commands, biases):
        expected = np.zeros(robot.plant.num_velocities())
        expected[base + 3:base + 5] = base_acceleration_bias(q[2], command[:2], robot.geometry)[:2]
        np.testing.assert_allclose(bias, expected, rtol=1e-15, atol=0)
        np.testing.assert_array_equal(robot.velocity_map_bias(q, command), bias)
    np.testing.assert_allclose(robot.velocity_map_biases(q, 2.0 * commands), 4.0 * biases, rtol=1e-14, atol=0)
    assert np.abs(biases).max() > 0.01  # m/s²: the wheels turn, so the test sees the turning terms


def test_a_gravity_route_that_is_not_the_plants_gravity_is_refused(robot):
    """The build-time check of the route: the base accelerating up at 2 g is not gravity, and
    the error gives the plant's gravity forces and what the route made of them."""
    plant = robot.plant
    vdot = gravity_as_base_acceleration(plant, robot.base_body, MultibodyForces(plant))
    check_gravity_route(plant, vdot, MultibodyForces(plant))  # the route itself passes
    with pytest.raises(RuntimeError, match=r"accelerating up at g does not give the plant's gravity forces negated, "
                                           r"−τ_g: at \(\d+,\) the plant's is [-0-9.e]+ and the route's [-0-9.e]+; "
                                           r"the plant's is \[.*\], the route's \[.*\]"):
        check_gravity_route(plant, 2.0 * vdot, MultibodyForces(plant))
