"""The joints' torque rows against the plant's inverse dynamics at random states."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stc_drake.config.planner import ControllerConfig
from stc_drake.planning.rows import Phase
from stc_drake.planning.rows.joint_torques import JointTorqueRows
from stc_drake.planning.stc_qp import StcQp

states = st.lists(st.floats(-1.0, 1.0), min_size=16, max_size=16)


@settings(max_examples=25, deadline=None)
@given(states)
def test_the_planned_joint_forces_are_the_inverse_dynamics_but_for_the_products_of_the_change(robot, values):
    """τ(v) = inertia (v − v_prev)/Δt + products(v_prev) + rate (v − v_prev) + static misses the
    inverse dynamics of (q, v, (v − v_prev)/Δt) by exactly the velocity products of v − v_prev,
    which are quadratic in it."""
    values = np.array(values)
    config = ControllerConfig()
    qp = StcQp(robot, config, 10.0)
    context = robot.plant.CreateDefaultContext()
    q = np.concatenate([values[:2], [np.pi * values[2]], 1.5 * values[3:6]])
    previous = 2.0 * values[6:11]
    command = previous + 0.5 * values[11:16]
    lin = qp.linearisation(q, previous)
    matrix, offset = lin.command_joint_forces()
    planned = matrix @ command + offset
    delta = command - previous
    zero = np.zeros(5)
    exact = robot.joint_generalized_forces(robot.inverse_dynamics(context, q, command, delta / config.period))
    products_of_delta = robot.joint_generalized_forces(
        robot.inverse_dynamics(context, q, delta, zero) - robot.inverse_dynamics(context, q, zero, zero))
    np.testing.assert_allclose(planned + products_of_delta, exact, atol=1e-8)


@pytest.mark.parametrize("seed", range(3))
def test_the_braking_joint_forces_are_the_inverse_dynamics_of_the_brakes_start(robot, seed):
    """At the brake's start q̈_v = −v/T_b with the velocity products of v: exact at v = v_prev."""
    rng = np.random.default_rng(seed)
    qp = StcQp(robot, ControllerConfig(), 10.0)
    context = robot.plant.CreateDefaultContext()
    q = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-1.5, 1.5, 3)])
    previous = rng.uniform(-2, 2, 5)
    lin = qp.linearisation(q, previous)
    matrix, offset = lin.braking_joint_forces()
    exact = robot.joint_generalized_forces(robot.inverse_dynamics(context, q, previous, -previous / qp.braking_time))
    np.testing.assert_allclose(matrix @ previous + offset, exact, atol=1e-8)


def test_the_torque_rows_are_the_limits_two_sided(robot):
    qp = StcQp(robot, ControllerConfig(), 10.0)
    q = np.array([0.0, 0.0, 0.0, 0.3, -0.6, -1.0])
    previous = np.array([1.0, 0.5, 0.3, -0.2, 0.1])
    lin = qp.linearisation(q, previous)
    efforts = np.array([np.inf, np.inf, 3.0, np.inf, 7.0])
    block, = JointTorqueRows(efforts).blocks(lin, Phase.STOPPING)
    assert block.count == 4  # two joints with limits, two sides each; the wheels live in ground_forces
    command = previous + 0.01
    matrix, offset = lin.command_joint_forces()
    torques = (matrix @ command + offset)[[2, 4]]
    expected = np.concatenate([torques - efforts[[2, 4]], -torques - efforts[[2, 4]]])
    np.testing.assert_allclose(np.sort(block.matrix @ command - block.bound), np.sort(expected), atol=1e-12)
    assert JointTorqueRows(np.full(5, np.inf)).blocks(lin, Phase.STOPPING) == []
    wheels_only = JointTorqueRows(np.array([1.0, 1.0, np.inf, np.inf, np.inf]))
    assert wheels_only.blocks(lin, Phase.MOVING) == []  # the wheels' torques are the ground's rows
    with_brake, = JointTorqueRows(efforts).blocks(lin, Phase.MOVING)
    assert with_brake.count == 12 and with_brake.slack is not None and block.slack is None
    assert np.all(np.isfinite(with_brake.matrix))
    # The moving rows: this period's, then the brake's start with and without the products.
    for point, (matrix, offset) in enumerate([lin.command_joint_forces(), lin.braking_joint_forces(),
                                              (-lin.joint_inertia / qp.braking_time, lin.joint_static)]):
        torques = (matrix @ command + offset)[[2, 4]]
        rows = slice(4 * point, 4 * point + 4)
        np.testing.assert_allclose(with_brake.matrix[rows] @ command - with_brake.bound[rows],
                                   np.concatenate([torques - efforts[[2, 4]], -torques - efforts[[2, 4]]]),
                                   atol=1e-12)
