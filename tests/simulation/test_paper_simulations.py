"""The paper's two simulations, with and without the stability twist constraint."""

import numpy as np
import pytest

from stc_drake.planning.qp import CONSTRAINT_TOLERANCE
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.simulation.diagram import build_diagram

STC_RUNS = ["paper_sim1", "paper_sim2"]
TRACKING_TOLERANCE = 1e-3  # m, the requirement


@pytest.mark.parametrize("name", STC_RUNS)
def test_with_stc_the_zmp_never_leaves_the_support_polygon(paper_run, name):
    result = paper_run(name)
    assert result.t.size == 501 and result.t[-1] == pytest.approx(10.0)
    assert np.all(result.stability_twists <= 0.0)
    assert np.all(result.margin > 0.0)
    assert np.all(result.status == ControllerStatus.OK)


@pytest.mark.parametrize("name", STC_RUNS)
def test_end_effector_tracks_the_path_within_a_millimetre(paper_run, name):
    result = paper_run(name)
    assert np.max(result.tracking_error()) < TRACKING_TOLERANCE
    # The path itself: a 0.764 m move along world x with a 0.159 m rise and fall.
    move = result.end_effector_desired_position[-1] - result.end_effector_desired_position[0]
    np.testing.assert_allclose(move, [6 * 10 / (25 * np.pi), 0, 0], atol=1e-12)
    mid = np.argmin(np.abs(result.t - 5.0))
    desired = result.end_effector_desired_position
    assert desired[mid, 2] - desired[0, 2] == pytest.approx(10 / (20 * np.pi))


@pytest.mark.slow
@pytest.mark.parametrize("name", STC_RUNS + ["paper_sim1_no_stc", "paper_sim2_no_stc"])
def test_every_joint_stays_within_its_limits(robot, paper_scenario, paper_run, name):
    result = paper_run(name)
    period = paper_scenario(name).controller.period
    velocity_lower, velocity_upper = robot.velocity_limits()
    acceleration_lower, acceleration_upper = robot.acceleration_limits()
    position_lower, position_upper = robot.arm_position_limits()
    assert np.all(result.velocity_command >= velocity_lower - CONSTRAINT_TOLERANCE)
    assert np.all(result.velocity_command <= velocity_upper + CONSTRAINT_TOLERANCE)
    assert np.all(result.acceleration >= acceleration_lower - CONSTRAINT_TOLERANCE / period)
    assert np.all(result.acceleration <= acceleration_upper + CONSTRAINT_TOLERANCE / period)
    arm = result.configuration[:, 3:]
    assert np.all(arm >= position_lower - CONSTRAINT_TOLERANCE * period)
    assert np.all(arm <= position_upper + CONSTRAINT_TOLERANCE * period)


def test_wheels_turn_much_faster_in_simulation_2_between_5_and_6_seconds(paper_run):
    """The paper's Fig. 3(a) against Fig. 4(a)."""
    def peak_wheel_rate(result):
        window = (result.t >= 5.0) & (result.t <= 6.0)
        return np.max(np.abs(result.velocity_command[window, :2]))
    assert peak_wheel_rate(paper_run("paper_sim2")) > 2.0 * peak_wheel_rate(paper_run("paper_sim1"))


@pytest.mark.parametrize("name", STC_RUNS)
def test_the_base_heading_changes_during_the_move(paper_run, name):
    """The nonholonomic constraint turns the base (the paper's Fig. 3(e), 4(e))."""
    heading = paper_run(name).configuration[:, 2]
    assert np.ptp(heading) > np.radians(10)


@pytest.mark.parametrize("name", STC_RUNS)
def test_without_stc_the_zmp_leaves_the_polygon(paper_run, name):
    baseline = paper_run(f"{name}_no_stc")
    assert np.max(baseline.stability_twists) > 0.0
    assert np.min(baseline.margin) < 0.0
    # With STC the ZMP keeps further from the edges on average.
    assert np.mean(paper_run(name).margin) > np.mean(baseline.margin)


@pytest.mark.parametrize("name", STC_RUNS)
def test_predicted_twists_are_the_exact_model_but_for_the_products_of_the_change(
        paper_run, paper_scenario, name):
    """Two independent computations of u, compared at each solve instant.

    The controller linearises the velocity products (Coriolis, K̇ q̇_v), which are
    quadratic in q̇_v, at the previous command v0, and is otherwise exact, so it
    misses exactly the products of v1 − v0:
    u_monitor(q, v1, a) − u_predicted = u_monitor(q, v1 − v0, 0) − u_monitor(q, 0, 0).
    """
    result = paper_run(name)
    diagram = build_diagram(paper_scenario(name))
    monitor = diagram.monitor
    plant_context = diagram.plant.CreateDefaultContext()

    def twists(q, velocity, acceleration):
        return monitor.evaluate(plant_context, q, velocity, acceleration).twists
    zero = np.zeros(result.velocity_command.shape[1])
    for k in range(0, result.t.size - 1, 7):
        # solve k: q(kΔt), v0 → v1
        q, v0, v1 = result.configuration[k], result.velocity_command[k], result.velocity_command[k + 1]
        predicted = result.predicted_stability_twists[k + 1]
        actual = twists(q, v1, result.acceleration[k + 1])
        products_of_the_change = twists(q, v1 - v0, zero) - twists(q, zero, zero)
        np.testing.assert_allclose(actual - predicted, products_of_the_change, atol=1e-9)
