"""Nothing assumes three arm joints or a triangle of supports."""

from xml.etree import ElementTree

import numpy as np
import pytest

from stc_drake.config.planner import PathConfig
from stc_drake.config.robot import RobotDescription
from stc_drake.config.scenario import Scenario
from stc_drake.config.simulation import SimulationConfig
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.robots.synthetic import (
    add_arm_joint,
    reference_model,
    synthetic_initial_arm_deg,
    synthetic_robot_urdf,
    write_model,
)
from stc_drake.simulation.run import simulate

# Two casters at the back: a rectangle, clockwise seen from above.
RECTANGLE = [[0.07, -0.12, -0.1], [-0.14, -0.12, -0.1], [-0.14, 0.12, -0.1], [0.07, 0.12, -0.1]]


@pytest.fixture
def four_joint_scenario(tmp_path):
    tree = reference_model()
    add_arm_joint(tree.getroot(), "arm_joint_4", "link3", "link4", origin_z=0.30, axis=(0, 1, 0), limit=2.8,
                  length=0.10, mass=0.5)
    ElementTree.SubElement(tree.getroot(), "frame", name="tool", link="link4", xyz="0 0 0.10", rpy="0 0 0")
    return Scenario(
        model_url=write_model(tree, tmp_path / "four_joint_robot.urdf"),
        robot=RobotDescription(
            arm_joints=["arm_joint_1", "arm_joint_2", "arm_joint_3", "arm_joint_4"],
            end_effector_frame="tool"),
        initial_heading_deg=0.0,
        initial_arm_deg=[60.0, -30.0, -100.0, 20.0],
        path=PathConfig(duration=4.0, displacement=[0.3, 0.1, 0.0], lift=0.05))


@pytest.mark.slow
def test_four_joint_arm(four_joint_scenario):
    four_joint_scenario.controller.stability_weight = 0.0  # the constraint ū ≤ 0 stays on
    result = simulate(four_joint_scenario)
    assert result.configuration.shape == (201, 7)
    assert result.velocity_command.shape == (201, 6)
    assert np.all(result.status == ControllerStatus.OK)
    assert np.all(result.stability_twists <= 0)
    assert np.max(result.tracking_error()) < 1e-3
    desired = result.end_effector_desired_position
    np.testing.assert_allclose(desired[-1] - desired[0], [0.3, 0.1, 0.0], atol=1e-12)


@pytest.mark.slow
def test_rectangular_support(paper_scenario):
    scenario = paper_scenario("paper_sim2")
    scenario.robot.support_polygon = RECTANGLE
    result = simulate(scenario)
    assert result.stability_twists.shape == (501, 4)
    assert np.all(result.status == ControllerStatus.OK)
    assert np.all(result.stability_twists <= 0)
    assert np.max(result.tracking_error()) < 1e-3
    # u_i = −f_z · (distance from edge i), and opposite edges' distances add up to the
    # rectangle's width (0.24 m) and length (0.21 m), whatever f_z is.
    u = result.stability_twists
    np.testing.assert_allclose((u[:, 0] + u[:, 2]) / (u[:, 1] + u[:, 3]),
                               0.24 / 0.21, rtol=1e-9)


def test_a_wrong_joint_name_lists_the_ones_the_model_has(four_joint_scenario):
    four_joint_scenario.robot.arm_joints[3] = "arm_joint_five"
    with pytest.raises(ValueError, match="arm_joint_five.*arm_joint_4"):
        simulate(four_joint_scenario)


def test_base_geometry_must_match_the_models_wheels(four_joint_scenario):
    four_joint_scenario.robot.half_track = 0.15
    with pytest.raises(ValueError, match="robot.half_track: 0.15 m, but the model's wheels give 0.12 m"):
        simulate(four_joint_scenario)


@pytest.mark.slow
def test_a_synthesised_arm_is_a_whole_model_that_stands_on_contact_physics(tmp_path):
    """Generated through the URDF parser: actuators and limits come with every joint."""
    model = tmp_path / "arm_5.urdf"
    model.write_text(synthetic_robot_urdf(5))
    scenario = Scenario(
        model_url=str(model), robot=RobotDescription(arm_joints=[f"arm_joint_{i}" for i in range(1, 6)]),
        initial_arm_deg=synthetic_initial_arm_deg(5),
        path=PathConfig(duration=2.0, displacement=[0.1, 0.0, 0.0], lift=0.02),
        simulation=SimulationConfig(mode="contact"))
    result = simulate(scenario)
    assert result.configuration.shape[1] == 3 + 5 and result.velocity_command.shape[1] == 2 + 5
    assert result.lift_off_time() is None and not result.tipped  # it starts with 10.7 N on its left wheel
    assert np.max(result.tracking_error()) < 2e-3
