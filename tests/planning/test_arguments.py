"""The arrays given to the public functions and methods of the planner and the geometry: a
wrong shape or a NaN is one ValueError that names the argument, its shape and what was given."""

import re

import numpy as np
import pytest

from stc_drake.config.planner import ControllerConfig, PathConfig
from stc_drake.geometry.differential_drive import DifferentialDriveGeometry, nonholonomic_constraint, nonholonomic_map
from stc_drake.geometry.support_polygon import SupportPolygon, stability_twists, zero_moment_point
from stc_drake.planning.controller import StcQpController
from stc_drake.planning.monitor import ZmpMonitor
from stc_drake.planning.path import CosinePath, EndEffectorPathSource
from stc_drake.planning.stc_qp import ControllerStatus, StcQp

Q = np.radians([0.0, 0.0, 0.0, 60.0, -30.0, -100.0])  # the paper's start, as q (m, rad)
AT_REST = np.zeros(5)


@pytest.fixture(scope="module")
def qp(robot):
    return StcQp(robot, ControllerConfig(), 10.0)


@pytest.fixture(scope="module")
def hand(robot):
    context = robot.plant.CreateDefaultContext()
    robot.set_state(context, Q, AT_REST)
    return robot.end_effector_position(context)


def _solve_arguments(hand, **changed):
    arguments = {"t": 1.0, "q": Q, "previous_command": AT_REST, "desired_position": hand,
                 "desired_velocity": np.zeros(3), "external_force": None, "tilt": None}
    arguments.update(changed)
    return arguments


def _solve(qp, arguments):
    keyword = {key: arguments.pop(key) for key in ("external_force", "tilt")}
    return qp.solve(*arguments.values(), **keyword)


@pytest.mark.parametrize("argument, value, message", [
    ("previous_command", np.zeros(6), "StcQp.solve: previous_command must have shape (5,) (the robot's velocities q̇_v "
                                      "in rad/s), got (6,)"),
    ("previous_command", np.zeros((5, 1)), "StcQp.solve: previous_command must have shape (5,) (the robot's "
                                           "velocities q̇_v in rad/s), got (5, 1)"),
    ("previous_command", [0.0, 0.0, np.nan, 0.0, 0.0], "StcQp.solve: previous_command must be finite (the robot's "
                                                       "velocities q̇_v in rad/s), got nan at entry 2"),
    ("q", Q[:5], "StcQp.solve: q must have shape (6,) (the configuration q = (x_t, y_t, θ_t, 3 arm joints) in m and "
                 "rad), got (5,)"),
    ("q", [0.0, 0.0, np.inf, 1.0, -0.5, -1.7], "StcQp.solve: q must be finite (the configuration q = (x_t, y_t, θ_t, "
                                               "3 arm joints) in m and rad), got inf at entry 2"),
    ("t", np.nan, "StcQp.solve: t must be finite (the time in s), got nan"),
    ("t", "soon", "StcQp.solve: t must be a number (the time in s), got 'soon'"),
    ("desired_position", np.zeros(2), "StcQp.solve: desired_position must have shape (3,) (the end effector's desired "
                                      "position in m, world frame), got (2,)"),
    ("desired_position", "here", "StcQp.solve: desired_position must be numbers of shape (3,) (the end effector's "
                                 "desired position in m, world frame), got 'here'"),
    ("desired_velocity", [0.0, -np.inf, 0.0], "StcQp.solve: desired_velocity must be finite (the end effector's "
                                              "desired velocity in m/s, world frame), got -inf at entry 1"),
    ("external_force", np.zeros(3), "StcQp.solve: external_force must have shape (6,) (a spatial force [τ; f] on the "
                                    "end effector in N·m and N, world frame), got (3,)"),
    ("external_force", [0, 0, 0, 0, 0, np.nan], "StcQp.solve: external_force must be finite (a spatial force [τ; f] "
                                                "on the end effector in N·m and N, world frame), got nan at entry 5"),
    ("tilt", np.zeros(3), "StcQp.solve: tilt must have shape (4,) (the trunk's tilt (φ, ϑ, ω_x, ω_y) in rad and "
                          "rad/s), got (3,)"),
])
def test_solve_names_an_argument_of_the_wrong_shape_or_not_finite(qp, hand, argument, value, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        _solve(qp, _solve_arguments(hand, **{argument: value}))


def test_solve_takes_lists_and_arrays_alike(robot, hand):
    """Checked arguments are the same numbers: a list solves as the array does."""
    moving = [0.1, 0.1, 0.0, 0.0, 0.0]
    as_arrays = _solve(StcQp(robot, ControllerConfig(), 10.0), _solve_arguments(
        hand, previous_command=np.array(moving), desired_velocity=np.array([0.02, 0.0, 0.0]), tilt=np.zeros(4)))
    as_lists = _solve(StcQp(robot, ControllerConfig(), 10.0), _solve_arguments(
        hand, q=list(Q), previous_command=moving, desired_position=list(hand), desired_velocity=[0.02, 0, 0],
        tilt=[0, 0, 0, 0]))
    assert as_arrays.status == as_lists.status == ControllerStatus.OK
    np.testing.assert_array_equal(as_lists.command, as_arrays.command)
    assert np.abs(as_arrays.command - moving).max() > 1e-3  # a command of its own, not the one given


def test_linearisation_and_noise_speed_name_their_arguments(qp):
    with pytest.raises(ValueError, match=r"^StcQp.linearisation: previous_command must have shape \(5,\) .*"
                                         r"got \(6,\)$"):
        qp.linearisation(Q, np.zeros(6))
    with pytest.raises(ValueError, match=r"^StcQp.linearisation: q must be finite .*got nan at entry 4$"):
        qp.linearisation([0, 0, 0, 1, np.nan, -1], AT_REST)
    with pytest.raises(ValueError, match=r"^StcQp.linearisation: external_force must have shape \(6,\) .*got \(3,\)$"):
        qp.linearisation(Q, AT_REST, external_force=[0.0, 0.0, -10.0])
    lin = qp.linearisation(Q, AT_REST)
    with pytest.raises(ValueError, match=r"^StcQp.noise_speed: q must have shape \(6,\) .*got \(3,\)$"):
        qp.noise_speed(lin, Q[:3])


def test_the_controller_and_the_monitor_name_their_arguments(robot):
    controller = StcQpController(robot, ControllerConfig(), 10.0)
    context = controller.CreateDefaultContext()
    with pytest.raises(ValueError, match=r"^StcQpController.set_previous_command: command must have shape \(5,\) "
                                         r"\(the robot's velocities q̇_v in rad/s\), got \(6,\)$"):
        controller.set_previous_command(context, np.zeros(6))
    controller.set_previous_command(context, [0.1, 0.2, 0.3, 0.4, 0.5])
    np.testing.assert_array_equal(context.get_discrete_state(0).get_value(), [0.1, 0.2, 0.3, 0.4, 0.5])
    monitor = ZmpMonitor(robot)
    plant_context = robot.plant.CreateDefaultContext()
    for arguments, message in [
            ((Q[:5], AT_REST, AT_REST), r"ZmpMonitor.evaluate: q must have shape \(6,\)"),
            ((Q, AT_REST[:4], AT_REST), r"ZmpMonitor.evaluate: qdot_v must have shape \(5,\)"),
            ((Q, AT_REST, [0, 0, 0, 0, np.inf]), r"ZmpMonitor.evaluate: qddot_v must be finite .*got inf at entry 4")]:
        with pytest.raises(ValueError, match=message):
            monitor.evaluate(plant_context, *arguments)
    with pytest.raises(ValueError, match=r"external_force must have shape \(6,\) .*got \(4,\)"):
        monitor.evaluate(plant_context, Q, AT_REST, AT_REST, external_force=np.zeros(4))
    # A force of 3 is a force at the hand's origin: 10 N forward at height h above the ground moves the
    # ZMP forward by 10 h / (m g), worked from the plant here (the trunk heads along world x).
    rest = monitor.evaluate(plant_context, Q, AT_REST, AT_REST)
    pushed = monitor.evaluate(plant_context, Q, AT_REST, AT_REST, external_force=[10.0, 0.0, 0.0])
    robot.set_state(plant_context, Q, AT_REST)
    height = robot.end_effector_position(plant_context)[2] - robot.trunk_pose(Q).translation()[2] - robot.polygon.height
    weight = robot.plant.CalcTotalMass(plant_context) * robot.plant.gravity_field().gravity_vector()[2] * -1.0
    np.testing.assert_allclose(pushed.zmp - rest.zmp, [10.0 * height / weight, 0.0], atol=1e-9)
    assert pushed.margin == pytest.approx(robot.polygon.margin(pushed.zmp))


def test_the_geometry_names_its_arguments(robot):
    polygon = robot.polygon
    with pytest.raises(ValueError, match=r"^stability_twists: force must have shape \(3,\) \(the support force f in "
                                         r"N, trunk frame\), got \(4,\)$"):
        stability_twists(polygon, np.zeros(4), np.zeros(2))
    with pytest.raises(ValueError, match=r"^stability_twists: moment must have shape \(3,\)"):
        stability_twists(polygon, np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match=r"^zero_moment_point: moment must be finite .*got nan at entry 0$"):
        zero_moment_point([0.0, 0.0, 100.0], [np.nan, 0.0, 0.0], -0.1)
    with pytest.raises(ValueError, match=r"^zero_moment_point: plane_height must be finite"):
        zero_moment_point([0.0, 0.0, 100.0], [0.0, 0.0, 0.0], np.inf)
    with pytest.raises(ValueError, match=r"^SupportPolygon.edge_distances: point_xy must have at least 2 entries "
                                         r"\(\(x, y\) of a ground point in m, trunk frame\), got \(1,\)$"):
        polygon.margin([0.0])
    with pytest.raises(ValueError, match=r"^SupportPolygon.edge_distances: point_xy must be finite"):
        polygon.edge_distances([0.0, np.nan])
    geometry = DifferentialDriveGeometry()
    with pytest.raises(ValueError, match=r"^nonholonomic_map: q must have at least 3 entries .*got \(2,\)$"):
        nonholonomic_map([0.0, 0.0], geometry)
    with pytest.raises(ValueError, match=r"^nonholonomic_constraint: q must be finite .*got nan at entry 2$"):
        nonholonomic_constraint([0.0, 0.0, np.nan], geometry)
    with pytest.raises(ValueError, match=r"^DifferentialDriveGeometry.axle_speed_and_yaw_rate: wheel_rates must have "
                                         r"at least 2 entries"):
        geometry.axle_speed_and_yaw_rate([1.0])


def test_the_geometry_gives_the_same_numbers_for_what_it_takes():
    """The paper's triangle: the values of hand-worked wrenches and points, list or array."""
    polygon = SupportPolygon([[0.07, -0.12, -0.1], [-0.14, 0.0, -0.1], [0.07, 0.12, -0.1]])
    weight = [0.0, 0.0, 100.0]  # N, the ground holding 100 N up under the trunk origin
    assert zero_moment_point(weight, [0.0, 0.0, 0.0], -0.1) == pytest.approx([0.0, 0.0])
    # The ZMP 1 cm ahead: τ_y = −0.01 m × 100 N.
    assert zero_moment_point(weight, [0.0, -1.0, 0.0], -0.1) == pytest.approx([0.01, 0.0])
    assert polygon.margin([0.01, 0.0]) == pytest.approx(0.06)  # 1 cm from the front edge at x = 0.07
    twists = stability_twists(polygon, weight, [0.0, -1.0, 0.0])
    assert np.max(twists) == pytest.approx(-0.06 * 100.0)  # u = −d f_z at the nearest edge
    geometry = DifferentialDriveGeometry()
    assert geometry.axle_speed_and_yaw_rate([2.0, 4.0, 9.0]) == pytest.approx((0.15, 0.05 / 0.12 * 1.0))
    assert nonholonomic_map([0.0, 0.0, 0.0, 1.0], geometry).shape == (4, 3)


def test_a_path_names_its_start():
    with pytest.raises(ValueError, match=r"^CosinePath: start must have shape \(3,\) \(the path's start p0 in m, "
                                         r"world frame\), got \(2,\)$"):
        CosinePath(PathConfig(), [0.0, 0.0])
    with pytest.raises(ValueError, match=r"^EndEffectorPathSource: start must be finite"):
        EndEffectorPathSource(PathConfig(), [0.0, np.nan, 0.0])
    source = EndEffectorPathSource(PathConfig())
    context = source.CreateDefaultContext()
    with pytest.raises(ValueError, match=r"^EndEffectorPathSource.set_start: start must have shape \(3,\)"):
        source.set_start(context, np.zeros(4))
    source.set_start(context, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(source.start(context), [0.1, 0.2, 0.3])
