"""The differential-drive base: paper eqs. 1 and 3 and the exact integration."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.systems.analysis import Simulator

from stc_drake.geometry.differential_drive import (
    DifferentialDriveGeometry,
    advance_base_pose,
    base_acceleration_bias,
    base_velocity,
    nonholonomic_constraint,
    nonholonomic_map,
)
from stc_drake.simulation.integrators import JointIntegrator, NonholonomicBase

GEOMETRY = DifferentialDriveGeometry(wheel_radius=0.05, half_track=0.12, axle_offset=0.07)
angles = st.floats(-10.0, 10.0)
rates = st.floats(-8.0, 8.0)


@pytest.mark.slow
@settings(max_examples=200)
@given(st.lists(angles, min_size=4, max_size=9))
def test_constraint_annihilates_the_map(q):
    A = nonholonomic_constraint(q, GEOMETRY)
    K = nonholonomic_map(q, GEOMETRY)
    assert K.shape == (len(q), len(q) - 1)
    np.testing.assert_allclose(A @ K, 0.0, atol=1e-15)
    # K has full column rank: every wheel and arm rate moves the robot.
    assert np.linalg.matrix_rank(K) == len(q) - 1


def test_map_matches_the_wheel_geometry():
    """Driving both wheels at ω moves the axle at rω along the heading; opposite turns it."""
    theta = 0.3
    K = nonholonomic_map([0, 0, theta], GEOMETRY)
    np.testing.assert_allclose(K @ [1.0, 1.0], [0.05 * np.cos(theta), 0.05 * np.sin(theta), 0.0])
    # ω_R = −ω_L = 1: yaw rate r/b, and the trunk origin, d behind the axle, swings sideways.
    x_dot, y_dot, theta_dot = K @ [-1.0, 1.0]
    assert theta_dot == pytest.approx(0.05 / 0.12)
    np.testing.assert_allclose([x_dot, y_dot],
                               0.07 * theta_dot * np.array([np.sin(theta), -np.cos(theta)]))


def closed_form_arc(pose, wheel_rates, t):
    """The trunk pose after t seconds, from the circle the axle centre runs on."""
    x, y, theta = pose
    r, b, d = GEOMETRY.wheel_radius, GEOMETRY.half_track, GEOMETRY.axle_offset
    v = r * (wheel_rates[0] + wheel_rates[1]) / 2
    w = r * (wheel_rates[1] - wheel_rates[0]) / (2 * b)
    axle = np.array([x + d * np.cos(theta), y + d * np.sin(theta)])
    if w == 0:
        axle = axle + v * t * np.array([np.cos(theta), np.sin(theta)])
    else:
        radius = v / w
        centre = axle + radius * np.array([-np.sin(theta), np.cos(theta)])
        axle = centre + radius * np.array([np.sin(theta + w * t), -np.cos(theta + w * t)])
    heading = theta + w * t
    return np.array([axle[0] - d * np.cos(heading), axle[1] - d * np.sin(heading), heading])


@pytest.mark.parametrize("wheel_rates", [(2.0, 3.0), (4.0, 4.0), (-1.5, 2.5), (3.0, -3.0)])
def test_base_system_follows_the_closed_form_arc(wheel_rates):
    pose0 = (0.4, -0.2, 2.0)
    base = NonholonomicBase(GEOMETRY, pose0, period=0.02)
    context = base.CreateDefaultContext()
    base.get_wheel_velocities_input_port().FixValue(context, wheel_rates)
    simulator = Simulator(base, context)
    for t in (0.013, 0.5, 1.37, 3.0):  # between samples and on them
        simulator.AdvanceTo(t)
        pose = base.get_pose_output_port().Eval(context)
        np.testing.assert_allclose(pose, closed_form_arc(pose0, wheel_rates, t), atol=1e-12)
        np.testing.assert_allclose(base.get_wheel_angles_output_port().Eval(context),
                                   np.array(wheel_rates) * t, atol=1e-12)


@settings(max_examples=100)
@given(angles, rates, rates)
def test_exact_arc_solves_the_kinematic_ode(theta, left, right):
    """d/dt of the advanced pose equals K(q) q̇_v (as the matrix and as `base_velocity`'s
    scalars), and its second derivative K̇ q̇_v."""
    pose = np.array([0.1, 0.2, theta])
    h = 1e-4
    plus = advance_base_pose(pose, (left, right), h, GEOMETRY)
    minus = advance_base_pose(pose, (left, right), -h, GEOMETRY)
    velocity = nonholonomic_map(pose, GEOMETRY) @ [left, right]
    np.testing.assert_allclose((plus - minus) / (2 * h), velocity, atol=1e-6)
    np.testing.assert_allclose(base_velocity(theta, (left, right), GEOMETRY), velocity, rtol=0, atol=1e-12)
    acceleration = (plus - 2 * pose + minus) / h**2
    np.testing.assert_allclose(acceleration, base_acceleration_bias(theta, (left, right), GEOMETRY),
                               atol=1e-4)


def test_base_velocity_output_is_the_world_frame_rate():
    base = NonholonomicBase(GEOMETRY, (0, 0, np.pi / 2), period=0.02)
    context = base.CreateDefaultContext()
    base.get_wheel_velocities_input_port().FixValue(context, [2.0, 2.0])
    np.testing.assert_allclose(base.get_velocity_output_port().Eval(context), [0.0, 0.1, 0.0],
                               atol=1e-15)


def test_geometry_rejects_a_non_positive_radius():
    with pytest.raises(ValueError, match="wheel_radius"):
        DifferentialDriveGeometry(wheel_radius=0.0)


def test_a_non_finite_wheel_rate_is_rejected_by_name():
    base = NonholonomicBase(GEOMETRY, (0, 0, 0), period=0.02)
    base.set_name("base")
    context = base.CreateDefaultContext()
    base.get_wheel_velocities_input_port().FixValue(context, [np.nan, 1.0])
    with pytest.raises(ValueError, match="base: input 'wheel_velocities' is not finite"):
        base.get_pose_output_port().Eval(context)


def test_set_pose_moves_the_base_in_its_context():
    base = NonholonomicBase(GEOMETRY, (0, 0, 0), period=0.02)
    context = base.CreateDefaultContext()
    base.get_wheel_velocities_input_port().FixValue(context, [0.0, 0.0])
    base.set_pose(context, (1.0, -2.0, 0.5), wheel_angles=(0.1, 0.2))
    np.testing.assert_array_equal(base.get_pose_output_port().Eval(context), [1.0, -2.0, 0.5])
    np.testing.assert_array_equal(base.get_wheel_angles_output_port().Eval(context), [0.1, 0.2])
    other = base.CreateDefaultContext()
    base.get_wheel_velocities_input_port().FixValue(other, [0.0, 0.0])
    assert np.all(base.get_pose_output_port().Eval(other) == 0)  # another context is untouched


def test_joint_integrator_is_exact_for_a_command_held_between_samples():
    """Rate 1.5 rad/s until t = 0.4 s, then −2 rad/s: the position is the integral, at any time."""
    arm = JointIntegrator([0.3], period=0.02)
    context = arm.CreateDefaultContext()
    simulator = Simulator(arm, context)
    arm.get_velocity_input_port().FixValue(context, [1.5])
    # Change the rate just after the sample at 0.4 s, as the controller's command does;
    # a change before it would count from the previous sample at 0.38 s.
    simulator.AdvanceTo(0.4 + 1e-9)
    arm.get_velocity_input_port().FixValue(context, [-2.0])
    for t in (0.41, 0.437, 1.0):
        simulator.AdvanceTo(t)
        expected = 0.3 + 1.5 * 0.4 - 2.0 * (t - 0.4)
        assert arm.get_position_output_port().Eval(context)[0] == pytest.approx(expected, abs=1e-12)


def test_finite_input_check_names_the_port_and_ignores_mere_overflow():
    from stc_drake.planning.ports import eval_finite_inputs
    arm = JointIntegrator([0.0, 0.0], period=0.02)
    arm.set_name("arm")
    context = arm.CreateDefaultContext()
    port = arm.get_velocity_input_port()
    port.FixValue(context, [1e308, 1e308])  # finite, though their sum overflows
    np.testing.assert_array_equal(eval_finite_inputs(arm, context, (port,))[0], [1e308, 1e308])
    port.FixValue(context, [1.0, np.inf])
    with pytest.raises(ValueError, match="arm: input 'velocity' is not finite"):
        eval_finite_inputs(arm, context, (port,))
