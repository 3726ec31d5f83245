"""The reference robot model against the numbers of docs/reference_robot.md."""

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from stc_drake.config.scenario import Scenario
from stc_drake.errors import ScenarioError
from stc_drake.robots.model_files import add_robot, load_robot, models_directory

BODIES = {  # mass (kg), CoM in the body frame (m), principal inertia (kg·m²)
    "base_link": (10.23, [0, 0, 0], [3.06, 2.12, 1.51]),
    "left_wheel": (0.2, [0, 0, 0], [1.25e-4, 2.5e-4, 1.25e-4]),
    "right_wheel": (0.2, [0, 0, 0], [1.25e-4, 2.5e-4, 1.25e-4]),
    "link1": (2.321, [0, 0, 0.10], [0.020, 0.020, 0.0061]),
    "link2": (2.15, [0, 0, 0.15], [0.019, 0.020, 0.0072]),
    "link3": (2.923, [0, 0, 0.15], [0.0181, 0.0201, 0.0096]),
}
JOINTS = {  # position (deg), velocity (rad/s), acceleration (rad/s²) limits
    "arm_joint_1": (350, 2.5, 2.0),
    "arm_joint_2": (90, 2.0, 2.0),
    "arm_joint_3": (160, 3.0, 2.5),
    "left_wheel_joint": (None, 8.0, 6.0),
    "right_wheel_joint": (None, 8.0, 6.0),
}


@pytest.fixture(scope="module")
def plant():
    plant = MultibodyPlant(0.0)
    add_robot(plant)
    plant.Finalize()
    return plant


@pytest.mark.parametrize("name", BODIES)
def test_body_inertia(plant, name):
    mass, com, inertia = BODIES[name]
    M = plant.GetBodyByName(name).default_spatial_inertia()
    assert M.get_mass() == pytest.approx(mass)
    np.testing.assert_allclose(M.get_com(), com, atol=1e-12)
    np.testing.assert_allclose(M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3(),
                               np.diag(inertia), atol=1e-12)


@pytest.mark.parametrize("name", JOINTS)
def test_joint_limits(plant, name):
    position, velocity, acceleration = JOINTS[name]
    joint = plant.GetJointByName(name)
    if position is None:
        assert joint.position_upper_limits()[0] == np.inf
    else:
        assert joint.position_upper_limits()[0] == pytest.approx(np.radians(position))
        assert joint.position_lower_limits()[0] == pytest.approx(-np.radians(position))
    assert joint.velocity_upper_limits()[0] == velocity
    assert joint.velocity_lower_limits()[0] == -velocity
    assert joint.acceleration_upper_limits()[0] == acceleration
    assert joint.acceleration_lower_limits()[0] == -acceleration


def test_arm_at_zero_points_up_with_the_end_effector_0_85_m_above_the_trunk(plant):
    context = plant.CreateDefaultContext()
    X = plant.GetFrameByName("end_effector").CalcPoseInWorld(context)
    np.testing.assert_allclose(X.translation(), [0, 0, 0.05 + 0.20 + 0.30 + 0.30], atol=1e-12)
    # Joint 2 positive tilts the arm towards +x.
    plant.GetJointByName("arm_joint_2").set_angle(context, 0.1)
    assert plant.GetFrameByName("end_effector").CalcPoseInWorld(context).translation()[0] > 0


def test_model_loads_through_any_parsers_package_map():
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(models_directory() / "package.xml"))
    parser.AddModels(url="package://stc_drake/stc_robot.urdf")
    plant.Finalize()
    assert plant.num_positions() == 12


def test_missing_model_is_a_clear_error():
    with pytest.raises(ValueError, match="could not find the robot model.*no_such_robot.urdf"):
        add_robot(MultibodyPlant(0.0), "package://stc_drake/no_such_robot.urdf")


def _with_mimic_fingers(tmp_path):
    """The reference model with two prismatic fingers on its last link, the second a <mimic> of the
    first, as a Panda's hand has."""
    from xml.etree import ElementTree

    from stc_drake.robots.synthetic import reference_model, write_model
    tree = reference_model()
    root = tree.getroot()
    for k in (1, 2):
        link = ElementTree.SubElement(root, "link", name=f"finger{k}")
        inertial = ElementTree.SubElement(link, "inertial")
        ElementTree.SubElement(inertial, "mass", value="0.01")
        ElementTree.SubElement(inertial, "inertia", ixx="1e-6", iyy="1e-6", izz="1e-6", ixy="0", ixz="0", iyz="0")
        joint = ElementTree.SubElement(root, "joint", name=f"finger_joint{k}", type="prismatic")
        ElementTree.SubElement(joint, "parent", link="link3")
        ElementTree.SubElement(joint, "child", link=f"finger{k}")
        ElementTree.SubElement(joint, "origin", xyz=f"0 {0.01 * (-1) ** k} 0.3")
        ElementTree.SubElement(joint, "axis", xyz="0 1 0")
        ElementTree.SubElement(joint, "limit", lower="0", upper="0.04", effort="20", velocity="0.2")
        if k == 2:
            ElementTree.SubElement(joint, "mimic", joint="finger_joint1")
    return write_model(tree, tmp_path / "mimic_fingers.urdf")


def test_mimic_fingers_held_together_run_with_both_welded(tmp_path):
    scenario = Scenario(model_url=_with_mimic_fingers(tmp_path))
    scenario.robot.held_joints = {"finger_joint1": 0.02, "finger_joint2": 0.02}
    robot = load_robot(scenario)
    assert robot.plant.num_constraints() == 0  # the coupling goes with the welds
    for name in ("finger_joint1", "finger_joint2"):
        assert robot.plant.GetJointByName(name).num_velocities() == 0
    from stc_drake.simulation.diagram import build_diagram
    assert build_diagram(scenario).initial_margin > 0  # and the whole scenario resolves


@pytest.mark.parametrize("held", [{}, {"finger_joint1": 0.02}])
def test_a_mimic_joint_not_held_with_its_leader_is_refused_by_name(tmp_path, held):
    scenario = Scenario(model_url=_with_mimic_fingers(tmp_path))
    scenario.robot.held_joints = held
    with pytest.raises(ScenarioError, match=r"joint 'finger_joint2' follows 'finger_joint1' through a <mimic>.*"
                                            r"hold both \(robot.held_joints"):
        load_robot(scenario)
