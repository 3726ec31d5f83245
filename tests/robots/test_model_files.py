"""The reference robot model against the numbers of docs/reference_robot.md."""

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from stc_drake.robots.model_files import add_robot, models_directory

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
