"""PAL Robotics' TIAGo from example-robot-data, checked against its URDF read by hand."""

import math
from xml.etree import ElementTree

import numpy as np
import pytest
from pydrake.geometry import Mesh, SceneGraph
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import ControllerConfig
from stc_drake.errors import ModelWarning, ScenarioError
from stc_drake.geometry.differential_drive import base_acceleration_bias, nonholonomic_constraint, nonholonomic_map
from stc_drake.planning.controller import StcQpController
from stc_drake.planning.monitor import ZmpMonitor
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.robots.model_files import load_robot
from stc_drake.robots.packages import installed_package_folder
from stc_drake.simulation.contact import tipped_over
from stc_drake.simulation.contact_robot import contact_plant, geometry_key
from stc_drake.simulation.run import simulate

pytestmark = pytest.mark.slow

GRAVITY = 9.81
URDF = "robots/tiago_description/robots/tiago_no_hand.urdf"
CASTERS = ["caster_front_right", "caster_front_left", "caster_back_right", "caster_back_left"]


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("tiago_reach")


@pytest.fixture(scope="module")
def tiago(scenario):
    with pytest.warns(ModelWarning):
        return load_robot(scenario)


@pytest.fixture(scope="module")
def urdf():
    return ElementTree.parse(installed_package_folder("example-robot-data") / URDF).getroot()


def _origin(urdf, joint):
    element = urdf.find(f"joint[@name='{joint}']/origin")
    return (np.array(element.get("xyz").split(), dtype=float),
            np.array(element.get("rpy", "0 0 0").split(), dtype=float))


def _pose(urdf, joint):
    xyz, rpy = _origin(urdf, joint)
    return RigidTransform(RollPitchYaw(rpy), xyz)


def _urdf_contact_points(urdf):
    """The six ground contacts in base_footprint, from the URDF's joint origins and shapes."""
    X_FB = _pose(urdf, "base_footprint_joint")  # base_link in base_footprint
    radius = float(urdf.find("link[@name='wheel_left_link']/collision/geometry/cylinder").get("radius"))
    points = []
    for wheel in ("wheel_left_joint", "wheel_right_joint"):
        centre = X_FB @ _pose(urdf, wheel).translation()
        points.append(centre - [0.0, 0.0, radius])
    for caster in CASTERS:
        centre = X_FB @ _pose(urdf, f"{caster}_1_joint") @ _pose(urdf, f"{caster}_2_joint").translation()
        sphere = float(urdf.find(f"link[@name='{caster}_2_link']/collision/geometry/sphere").get("radius"))
        points.append(centre - [0.0, 0.0, sphere])
    return np.array(points)


def test_the_base_geometry_read_from_the_model_is_the_urdfs(tiago, urdf):
    y_left, y_right = _origin(urdf, "wheel_left_joint")[0][1], _origin(urdf, "wheel_right_joint")[0][1]
    radius = float(urdf.find("link[@name='wheel_left_link']/collision/geometry/cylinder").get("radius"))
    assert tiago.geometry.wheel_radius == pytest.approx(radius, abs=1e-12)
    assert tiago.geometry.half_track == pytest.approx(y_left, abs=1e-12) == pytest.approx(-y_right, abs=1e-12)
    assert tiago.geometry.axle_offset == pytest.approx(_origin(urdf, "wheel_left_joint")[0][0], abs=1e-12)
    # base_link sits a wheel radius above base_footprint, so the ground is the footprint's plane.
    assert _origin(urdf, "base_footprint_joint")[0][2] == pytest.approx(radius)
    assert tiago.polygon.height == pytest.approx(0.0, abs=1e-12)


def test_the_support_polygon_is_the_clockwise_hull_of_the_six_contact_points(tiago, urdf):
    points = _urdf_contact_points(urdf)
    np.testing.assert_allclose(points[:, 2], 0.0, atol=1e-12)  # all six touch the ground
    vertices = tiago.polygon.vertices
    assert len(vertices) == 6  # every contact is a corner of the hull
    for point in points:
        assert np.min(np.linalg.norm(vertices[:, :2] - point[:2], axis=1)) < 1e-9
    edges = np.roll(vertices, -1, axis=0) - vertices
    turns = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    assert np.all(turns < 0)  # clockwise seen from above
    np.testing.assert_allclose(vertices[0, :2], points[1, :2], atol=1e-9)  # starting at the right wheel
    assert sorted(p.on_wheel for p in tiago.from_model.support_points) == [False] * 4 + [True] * 2


@pytest.mark.parametrize("seed", range(4))
def test_k_annihilates_a_and_the_plants_wheels_roll_without_slipping(tiago, seed):
    rng = np.random.default_rng(seed)
    lower, upper = tiago.arm_position_limits()
    q = np.concatenate([rng.uniform(-2, 2, 2), [rng.uniform(-math.pi, math.pi)], rng.uniform(lower, upper)])
    qdot_v = rng.uniform(-1, 1, tiago.reduced_velocity_count)
    np.testing.assert_allclose(nonholonomic_constraint(q, tiago.geometry) @ nonholonomic_map(q, tiago.geometry),
                               0.0, atol=1e-15)
    plant = tiago.plant
    context = plant.CreateDefaultContext()
    tiago.set_state(context, q, qdot_v)
    v = plant.GetVelocities(context)
    world = plant.world_frame()
    for joint in tiago.wheel_joints:
        wheel = joint.child_body()
        centre = wheel.EvalPoseInWorld(context).translation()
        contact_in_wheel = wheel.EvalPoseInWorld(context).inverse() @ (centre - [0, 0, tiago.geometry.wheel_radius])
        J = plant.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV, wheel.body_frame(),
                                                    contact_in_wheel, world, world)
        np.testing.assert_allclose(J @ v, 0.0, atol=1e-12)  # the contact point is at rest


def test_at_rest_the_zmp_is_the_centre_of_mass_ground_projection(tiago, urdf):
    plant = tiago.plant
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(3)
    lower, upper = tiago.arm_position_limits()
    for _ in range(3):
        q = np.concatenate([rng.uniform(-1, 1, 2), [rng.uniform(-math.pi, math.pi)], rng.uniform(lower, upper)])
        rest = np.zeros(tiago.reduced_velocity_count)
        reading = ZmpMonitor(tiago).evaluate(context, q, rest, rest)
        com_W = plant.CalcCenterOfMassPositionInWorld(context)
        com_T = tiago.trunk_pose(q).inverse() @ com_W
        mass = sum(float(link.find("inertial/mass").get("value")) for link in urdf.iter("link")
                   if link.find("inertial") is not None)  # the head's links too: held, not gone
        np.testing.assert_allclose(reading.force, [0, 0, mass * GRAVITY], rtol=1e-12)
        np.testing.assert_allclose(reading.zmp, com_T[:2], atol=1e-12)


def test_the_head_is_welded_where_the_scenario_holds_it(scenario, urdf):
    held = load_scenario("tiago_reach", overrides=["robot.held_joints={head_1_joint: 30.0, head_2_joint: -20.0}"])
    with pytest.warns(ModelWarning):
        robot = load_robot(held)
    plant = robot.plant
    assert plant.num_velocities() == 6 + robot.reduced_velocity_count  # the free base and q̇_v, nothing else
    context = plant.CreateDefaultContext()
    X_PC = plant.CalcRelativeTransform(context, plant.GetBodyByName("head_1_link").body_frame(),
                                       plant.GetBodyByName("head_2_link").body_frame())
    X_by_hand = _pose(urdf, "head_2_joint") @ RigidTransform(RollPitchYaw(0, 0, math.radians(-20.0)), [0, 0, 0])
    np.testing.assert_allclose(X_PC.GetAsMatrix4(), X_by_hand.GetAsMatrix4(), atol=1e-12)
    X_torso_head = plant.CalcRelativeTransform(context, plant.GetBodyByName("torso_lift_link").body_frame(),
                                               plant.GetBodyByName("head_1_link").body_frame())
    np.testing.assert_allclose(RollPitchYaw(X_torso_head.rotation()).vector(), [0, 0, math.radians(30.0)],
                               atol=1e-12)


def test_the_torso_lift_is_planned_in_metres(tiago, scenario):
    assert tiago.arm_joints[0].name() == "torso_lift_joint"
    assert tiago.arm_scenario_scale[0] == 1.0 and tiago.arm_scenario_scale[1] == pytest.approx(math.pi / 180)
    q0 = scenario.initial_configuration(tiago)
    assert q0[3] == scenario.initial_arm_deg[0] == 0.15  # m
    lower, upper = tiago.arm_position_limits()
    assert (lower[0], upper[0]) == (0.0, 0.35)
    scenario_too_high = load_scenario("tiago_reach")
    scenario_too_high.initial_arm_deg[0] = 0.5
    with pytest.raises(ScenarioError, match=r"torso_lift_joint' starts at 0.5 m, outside its limits \[0 m, 0.35 m\]"):
        simulate(scenario_too_high)


def test_tiago_reach_with_the_stc_keeps_inside_tracks_and_respects_every_limit(tiago):
    scenario = load_scenario("tiago_reach")
    result = simulate(scenario)
    assert np.all(result.status == ControllerStatus.OK)
    assert np.min(result.margin) >= 0.0
    assert np.max(result.tracking_error()) < 1e-3
    desired = result.end_effector_desired_position
    np.testing.assert_allclose(desired[-1] - desired[0], [0.6, 0.0, 0.3], atol=1e-12)
    lower_v, upper_v = tiago.velocity_limits()
    lower_a, upper_a = tiago.acceleration_limits()
    lower_q, upper_q = tiago.arm_position_limits()
    assert np.all(result.velocity_command >= lower_v - 1e-6) and np.all(result.velocity_command <= upper_v + 1e-6)
    assert np.all(result.acceleration >= lower_a - 1e-6) and np.all(result.acceleration <= upper_a + 1e-6)
    arm = result.configuration[:, 3:]
    assert np.all(arm >= lower_q - 1e-6) and np.all(arm <= upper_q + 1e-6)
    assert np.max(result.configuration[:, 0]) > 0.3  # the base drives


def test_in_contact_mode_tiago_stays_on_its_wheels_and_casters():
    scenario = load_scenario("tiago_reach", overrides=["simulation.mode=contact"])
    result = simulate(scenario)
    assert not result.tipped
    assert np.max(result.tilt) < math.radians(0.5)
    # Every wheel and caster carries load throughout: more than a tenth of an even share.
    share = 9.81 * 65.0 / 6
    assert np.min(result.normal_forces) > 0.1 * share
    assert np.max(result.tracking_error()) < 5e-3


def test_the_fast_reach_with_a_load_keeps_a_margin_the_unconstrained_planner_loses():
    """The wheels' 6 N·m (80 % of it planned) cannot give the base the acceleration the path
    asks: the STC run gives way there (TASK_RELAXED, its wheel torque rows binding) and keeps its
    margin; the run without the STC comes within 10 mm of an edge."""
    with_stc, without = simulate(load_scenario("tiago_fast_reach_payload")), \
        simulate(load_scenario("tiago_fast_reach_payload_no_stc"))
    assert set(np.unique(with_stc.status)) <= {ControllerStatus.OK, ControllerStatus.TASK_RELAXED}
    assert with_stc.periods_by_binding[with_stc.binding_families.index("wheel_torque")] > 0
    assert np.min(with_stc.margin) > 0.04
    assert np.min(without.margin) < 0.01


def test_a_missing_robot_package_names_the_extra_to_install(monkeypatch):
    monkeypatch.setattr("stc_drake.robots.packages.installed_package_folder", lambda name: None)
    with pytest.raises(ScenarioError) as error:
        load_robot(load_scenario("tiago_reach"))
    message = str(error.value)
    assert "\n" not in message
    assert message.startswith("model_url: ") and "pip install 'stc-drake[robots]'" in message


def test_a_package_folder_named_in_the_scenario_is_used(tmp_path, monkeypatch):
    folder = installed_package_folder("example-robot-data")
    link = tmp_path / "my_robots"
    link.symlink_to(folder, target_is_directory=True)
    monkeypatch.setattr("stc_drake.robots.packages.installed_package_folder", lambda name: None)  # only the scenario's
    scenario = load_scenario("tiago_reach", overrides=[f"packages={{example-robot-data: {link}}}"])
    with pytest.warns(ModelWarning):
        robot = load_robot(scenario)
    assert robot.geometry.half_track == pytest.approx(0.2022)
    scenario.packages = {"example-robot-data": str(tmp_path / "nowhere")}
    with pytest.raises(ScenarioError, match=r"^packages.example-robot-data: '.*nowhere' is not a folder$"):
        load_robot(scenario)


def test_the_parsers_warnings_are_one_line(scenario):
    with pytest.warns(ModelWarning) as caught:
        load_robot(scenario)
    messages = [str(w.message) for w in caught if issubclass(w.category, ModelWarning)]
    assert len(messages) == 1 and "\n" not in messages[0]
    for part in ("2 physically invalid inertias", "base_antenna_left_link", "safety_controller",
                 "9 joint friction values", "1 non-simple transmissions"):
        assert part in messages[0]


def test_the_urdf_meshes_are_read_as_obj_so_none_is_lost():
    """arm_1_link's collision shape is a COLLADA mesh, base_link's an STL one, as are the visuals."""
    scene_graph = SceneGraph()
    with pytest.warns(ModelWarning):
        robot = load_robot(load_scenario("tiago_reach"), scene_graph)
    plant, inspector = robot.plant, scene_graph.model_inspector()
    for link, count in (("arm_1_link", 1), ("base_link", 1), ("torso_lift_link", 3)):
        shapes = [inspector.GetShape(g) for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(link))]
        assert len(shapes) == count and all(isinstance(shape, Mesh) and shape.extension() == ".obj"
                                            for shape in shapes)
    hull = inspector.GetShape(plant.GetCollisionGeometriesForBody(plant.GetBodyByName("arm_1_link"))[0]) \
        .GetConvexHull()
    centre, size = hull.CalcBoundingBox()
    low, high = centre - size / 2, centre + size / 2
    np.testing.assert_allclose(low, [-0.0520, -0.0520, -0.0830], atol=5e-4)  # read off the .dae by hand
    np.testing.assert_allclose(high, [0.1760, 0.0870, 0.0380], atol=5e-4)


def test_held_and_planned_joints_are_checked_by_name(scenario):
    bad = load_scenario("tiago_reach", overrides=["robot.held_joints={head_3_joint: 0.0}"])
    with pytest.raises(ScenarioError, match="robot.held_joints.head_3_joint: the model has no joint 'head_3_joint'"):
        load_robot(bad)
    bad = load_scenario("tiago_reach", overrides=["robot.held_joints={head_1_joint: 90.0}"])
    with pytest.raises(ScenarioError, match=r"robot.held_joints.head_1_joint: 90° is outside the joint's limits"):
        load_robot(bad)
    bad = load_scenario("tiago_reach")
    bad.robot.held_joints = {"head_1_joint": 0.0}
    with pytest.warns(ModelWarning), pytest.raises(ScenarioError, match="joint 'head_2_joint' of the model moves"):
        load_robot(bad)
    bad = load_scenario("tiago_reach", overrides=["robot.acceleration_limits={arm_8_joint: 1.0}"])
    with pytest.warns(ModelWarning), pytest.raises(ScenarioError, match="robot.acceleration_limits.arm_8_joint"):
        load_robot(bad)
    bad = load_scenario("tiago_reach", overrides=["robot.half_track=0.2"])
    with pytest.warns(ModelWarning), pytest.raises(ScenarioError, match="robot.half_track: 0.2 m, but the model's"):
        load_robot(bad)


def test_in_contact_mode_the_casters_roll_freely_and_the_wheels_grip():
    """TIAGo's casters are welded spheres: frictionless, they let the base turn on its wheels."""
    scenario = load_scenario("tiago_reach", overrides=["simulation.mode=contact", "simulation.friction=0.7"])
    with pytest.warns(ModelWarning):
        plant, scene_graph, _, robot, _ = contact_plant(DiagramBuilder(), scenario)
    inspector = scene_graph.model_inspector()
    friction = {geometry_key(plant, inspector, g): inspector.GetProximityProperties(g).GetProperty(
        "material", "coulomb_friction").dynamic_friction() for g in plant.GetCollisionGeometriesForBody(
        plant.GetBodyByName("caster_front_left_2_link")) + plant.GetCollisionGeometriesForBody(
        plant.GetBodyByName("wheel_left_link"))}
    assert sorted(friction.values()) == [0.0, 0.7]
    assert friction[next(key for key in friction if key[0] == "caster_front_left_2_link")] == 0.0


def test_on_contact_physics_tiago_turns_to_reach_sideways():
    """With friction on its welded casters the base would not turn at all (heading 0°)."""
    scenario = load_scenario("tiago_reach", overrides=["simulation.mode=contact", "path.displacement=[0.0,0.6,0.3]"])
    result = simulate(scenario)
    assert math.degrees(result.configuration[-1, 2]) > 30.0
    assert np.max(result.tracking_error()) < 0.02 and not result.tipped


def test_tipped_means_ending_past_5_degrees_or_going_over_on_supports_that_span_no_polygon(tiago, robot):
    """On the reference triangle any support lifted under a tilting trunk is a fall; on TIAGo's
    hexagon the rear casters may unload while it stands on its wheels and front casters, but not
    both wheels. A support unloaded under a level trunk is a slipping wheel's chatter, no fall;
    nor is a tilt past 5° the robot came back from."""
    going_over = np.radians([0.0, 0.5, 2.0])  # at the end tilted past RESTING_TILT, 1°
    level = np.radians([0.0, 0.3, 0.1])
    assert tipped_over(going_over, [50.0, 0.0, 50.0], robot.polygon)
    assert not tipped_over(level, [50.0, 0.0, 50.0], robot.polygon)
    assert not tipped_over(going_over, [50.0, 50.0, 50.0], robot.polygon)
    order = [np.argmin(np.linalg.norm(tiago.polygon.vertices[:, :2] - p, axis=1)) for p in
             ([0.0, -0.2022], [-0.1895, -0.102], [-0.1895, 0.102], [0.0, 0.2022], [0.1535, 0.102], [0.1535, -0.102])]
    assert order == list(range(6))  # right wheel, rear casters, left wheel, front casters
    assert not tipped_over(going_over, [100.0, 0.0, 0.0, 100.0, 80.0, 80.0], tiago.polygon)
    assert tipped_over(going_over, [0.0, 0.0, 0.0, 0.0, 200.0, 200.0], tiago.polygon)  # on its front casters
    assert not tipped_over(np.radians([0.0, 6.3, 0.04]), [100.0] * 6, tiago.polygon)  # past 5° once, and back
    assert tipped_over(np.radians([0.0, 30.0, 73.7]), [0.0, 0.0, 0.0, 0.0, 200.0, 200.0], tiago.polygon)
    assert tipped_over(np.radians([0.0, 2.0, 6.0]), [100.0] * 6, tiago.polygon)  # lying past 5° at the end


def _random_motion(tiago, seed):
    rng = np.random.default_rng(seed)
    lower, upper = tiago.arm_position_limits()
    q = np.concatenate([rng.uniform(-1, 1, 2), [rng.uniform(-math.pi, math.pi)],
                        lower + (upper - lower) * rng.uniform(0.1, 0.9, len(lower))])
    nv = tiago.reduced_velocity_count
    return q, rng.uniform(-0.5, 0.5, nv), rng.uniform(-1.0, 1.0, nv)


@pytest.mark.parametrize("seed", range(3))
def test_tiagos_support_wrench_is_the_rate_of_change_of_momentum_minus_gravity(tiago, seed):
    """With the torso lift and the held head in the plant: F^S about a fixed world point is
    dh/dt − the weight's moment, h by central differences of the plant's spatial momentum."""
    q, qdot_v, qddot_v = _random_motion(tiago, seed)
    plant = tiago.plant
    point = np.array([0.3, -0.4, 0.0])
    qdot = nonholonomic_map(q, tiago.geometry) @ qdot_v
    qddot = nonholonomic_map(q, tiago.geometry) @ qddot_v
    qddot[:3] += base_acceleration_bias(q[2], qdot_v, tiago.geometry)
    context = plant.CreateDefaultContext()

    def momentum(h):
        tiago.set_state(context, q + h * qdot + 0.5 * h * h * qddot, qdot_v + h * qddot_v)
        return plant.CalcSpatialMomentumInWorldAboutPoint(context, point).get_coeffs()

    h = 1e-4
    h_dot = (momentum(h) - momentum(-h)) / (2 * h)  # [angular; linear], world frame
    tiago.set_state(context, q, qdot_v)
    weight = np.array([0, 0, -plant.CalcTotalMass(context) * GRAVITY])
    com = plant.CalcCenterOfMassPositionInWorld(context)
    reading = ZmpMonitor(tiago).evaluate(context, q, qdot_v, qddot_v)
    X_WT = tiago.trunk_pose(q)
    force_W = X_WT.rotation() @ reading.force
    moment_W = X_WT.rotation() @ reading.moment + np.cross(X_WT.translation() - point, force_W)
    np.testing.assert_allclose(force_W, h_dot[3:] - weight, rtol=1e-6, atol=1e-5)
    np.testing.assert_allclose(moment_W, h_dot[:3] - np.cross(com - point, weight), rtol=1e-6, atol=1e-5)


def test_tiagos_linearised_wrenches_are_the_monitors(tiago):
    """The controller's linearisation on 10 planned joints against exact inverse dynamics."""
    q, previous, acceleration = _random_motion(tiago, 7)
    controller = StcQpController(tiago, ControllerConfig(), duration=6.0)
    monitor = ZmpMonitor(tiago)
    context = tiago.plant.CreateDefaultContext()
    lin = controller.qp.linearisation(q, previous)

    def wrench(velocity, acceleration):
        reading = monitor.evaluate(context, q, velocity, acceleration)
        return np.concatenate([reading.force, reading.moment])
    zero = np.zeros(tiago.reduced_velocity_count)
    np.testing.assert_allclose(lin.static, wrench(zero, zero), atol=1e-9)
    np.testing.assert_allclose(lin.bias, wrench(previous, zero), atol=1e-9)
    np.testing.assert_allclose(lin.inertia @ acceleration, wrench(previous, acceleration) - lin.bias, atol=1e-8)
    step, h = np.linspace(-1.0, 1.0, tiago.reduced_velocity_count), 1e-4
    finite_difference = (wrench(previous + h * step, zero) - wrench(previous - h * step, zero)) / (2 * h)
    np.testing.assert_allclose(lin.products_rate @ step, finite_difference, atol=1e-6)


def test_effort_limits_are_the_urdfs_where_an_actuator_carries_them(tiago, urdf):
    """<limit effort> of each planned joint with a simple transmission, read by hand; the two
    wrist joints of the non-simple transmission get no actuator and so no limit."""
    limits = tiago.effort_limits()
    names = [joint.name() for joint in tiago.wheel_joints + tiago.arm_joints]
    for name, limit in zip(names, limits):
        if name in ("arm_6_joint", "arm_7_joint"):
            assert limit == math.inf
        else:
            assert limit == float(urdf.find(f"joint[@name='{name}']/limit").get("effort"))
    assert limits[0] == 6.0 and limits[names.index("arm_1_joint")] == 39.0


def test_robot_effort_limits_replace_the_models(scenario):
    overridden = load_scenario("tiago_reach",
                               overrides=["robot.effort_limits={arm_7_joint: 2.5, wheel_left_joint: 4.0}"])
    with pytest.warns(ModelWarning):
        robot = load_robot(overridden)
    limits = robot.effort_limits()
    assert limits[0] == 4.0 and limits[1] == 6.0 and limits[-1] == 2.5
