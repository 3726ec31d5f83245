"""Nothing assumes three arm joints or a triangle of supports."""

import numpy as np
import pytest

from stc_drake.controller import ControllerStatus
from stc_drake.model import models_directory
from stc_drake.path import PathConfig
from stc_drake.robot import RobotDescription
from stc_drake.scenario import Scenario
from stc_drake.simulation import simulate

FOURTH_LINK = """
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.0005" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="arm_joint_4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.30"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="100" velocity="2" drake:acceleration="2"/>
  </joint>
  <frame name="tool" link="link4" xyz="0 0 0.10" rpy="0 0 0"/>
</robot>
"""
# Two casters at the back: a rectangle, clockwise seen from above.
RECTANGLE = [[0.07, -0.12, -0.1], [-0.14, -0.12, -0.1], [-0.14, 0.12, -0.1], [0.07, 0.12, -0.1]]


@pytest.fixture
def four_joint_scenario(tmp_path):
    urdf = (models_directory() / "stc_robot.urdf").read_text().replace("</robot>", FOURTH_LINK)
    model = tmp_path / "four_joint_robot.urdf"
    model.write_text(urdf)
    return Scenario(
        model_url=str(model),
        robot=RobotDescription(
            arm_joints=["arm_joint_1", "arm_joint_2", "arm_joint_3", "arm_joint_4"],
            end_effector_frame="tool"),
        initial_heading_deg=0.0,
        initial_arm_deg=[60.0, -30.0, -100.0, 20.0],
        path=PathConfig(duration=4.0, displacement=[0.3, 0.1, 0.0], lift=0.05))


def test_four_joint_arm(four_joint_scenario):
    four_joint_scenario.controller.stability_weight = 0.0  # the constraint ū ≤ 0 stays on
    result = simulate(four_joint_scenario)
    assert result.q.shape == (201, 7)
    assert result.qdot_v.shape == (201, 6)
    assert np.all(result.status == ControllerStatus.OK)
    assert np.all(result.u <= 0)
    assert np.max(result.tracking_error()) < 1e-3
    np.testing.assert_allclose(result.ee_desired[-1] - result.ee_desired[0], [0.3, 0.1, 0.0], atol=1e-12)


def test_rectangular_support(paper_scenario):
    scenario = paper_scenario("paper_sim2")
    scenario.robot.support_polygon = RECTANGLE
    result = simulate(scenario)
    assert result.u.shape == (501, 4)
    assert np.all(result.status == ControllerStatus.OK)
    assert np.all(result.u <= 0)
    assert np.max(result.tracking_error()) < 1e-3
    # u_i = −f_z · (distance from edge i), and opposite edges' distances add up to the
    # rectangle's width (0.24 m) and length (0.21 m), whatever f_z is.
    np.testing.assert_allclose((result.u[:, 0] + result.u[:, 2]) / (result.u[:, 1] + result.u[:, 3]),
                               0.24 / 0.21, rtol=1e-9)


def test_a_wrong_joint_name_lists_the_ones_the_model_has(four_joint_scenario):
    four_joint_scenario.robot.arm_joints[3] = "arm_joint_five"
    with pytest.raises(ValueError, match="arm_joint_five.*arm_joint_4"):
        simulate(four_joint_scenario)


def test_base_geometry_must_match_the_models_wheels(four_joint_scenario):
    four_joint_scenario.robot.half_track = 0.15
    with pytest.raises(ValueError, match="left_wheel_joint.*half_track"):
        simulate(four_joint_scenario)
