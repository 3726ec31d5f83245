"""Robots in a diagram of one's own: two robots with their planners share one diagram, each
moving as it does alone, in both modes; a robot joins a plant of one's own beside one's own
bodies, and its planner keeps clear of them through that plant's SceneGraph."""

import numpy as np
import pytest
from pydrake.geometry import Box, HalfSpace, ProximityProperties, Role
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from stc_drake import (
    ObstacleConfig,
    Scenario,
    ScenarioError,
    SimulationConfig,
    add_contact_robot,
    add_kinematic_robot,
    add_stc_planner,
    contact_plant_config,
    load_robot,
    load_scenario,
    simulate,
)

PERIOD = 0.02  # s
ROBOTS = {  # name: (initial arm (deg), heading (deg), the hand's displacement (m))
    "left": ([30.0, -20.0, -90.0], 0.0, [0.0, 0.2, 0.0]),
    "right": ([10.0, -30.0, -80.0], 90.0, [0.15, 0.0, -0.05]),
}


def add_robot(builder, name, duration, contact):
    """One robot with its planner and its own path under `name` (None: unnamed); returns its
    configuration and margin loggers."""
    arm, heading, displacement = ROBOTS[name or "left"]
    scenario = Scenario(initial_arm_deg=arm, initial_heading_deg=heading,
                        simulation=SimulationConfig(mode="contact" if contact else "kinematic"))
    robot = load_robot(scenario)
    q0 = scenario.initial_configuration(robot)
    start = robot.end_effector_position_at(q0)
    path = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        [0.0, duration], np.column_stack([start, start + displacement]), np.zeros(3), np.zeros(3))
    prefix = f"{name}." if name else ""
    source = builder.AddNamedSystem(prefix + "path", TrajectorySource(path, output_derivative_order=1))
    split = builder.AddNamedSystem(prefix + "split_path", Demultiplexer([3, 3]))
    planner = add_stc_planner(builder, robot, scenario.controller, duration=duration, name=name)
    command = planner.get_velocity_command_output_port()
    if contact:
        ports, _, _ = add_contact_robot(builder, scenario=scenario, model=robot, command=command,
                                        acceleration=planner.get_acceleration_output_port(), name=name)
    else:
        ports, _, _ = add_kinematic_robot(builder, robot, None, q0, PERIOD, command, name=name)
    builder.Connect(source.get_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(0), planner.get_end_effector_desired_position_input_port())
    builder.Connect(split.get_output_port(1), planner.get_end_effector_desired_velocity_input_port())
    builder.Connect(ports.configuration, planner.get_configuration_input_port())
    builder.Connect(ports.velocity, planner.get_velocity_input_port())
    return (LogVectorOutput(ports.configuration, builder, PERIOD), LogVectorOutput(planner.get_margin_output_port(),
                                                                                   builder, PERIOD))


def run(names, duration, contact):
    """The (configuration, margin) logs of each robot of `names`, all in one diagram."""
    builder = DiagramBuilder()
    loggers = {name: add_robot(builder, name, duration, contact) for name in names}
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(duration)
    context = simulator.get_context()
    return {name: tuple(logger.FindLog(context).data() for logger in pair) for name, pair in loggers.items()}


@pytest.mark.parametrize("contact, duration", [(False, 3.0), pytest.param(True, 1.0, marks=pytest.mark.slow)])
def test_two_robots_share_a_diagram_each_as_it_moves_alone(contact, duration):
    """Same logs to the last bit, together and alone: nothing of one reaches the other."""
    together = run(["left", "right"], duration, contact)
    for name in ("left", "right"):
        alone = run([name], duration, contact)[name]
        for shared, single in zip(together[name], alone):
            np.testing.assert_array_equal(shared, single)
    left, right = together["left"][0], together["right"][0]
    assert np.linalg.norm(left[:, -1] - left[:, 0]) > 0.05  # each moved, and not as the other
    assert not np.allclose(left, right)


def test_unnamed_the_systems_keep_their_names_and_named_ones_take_the_prefix():
    """Without a name, the names of before; with one, each system under "NAME."; a name Drake's
    paths cannot hold is refused with the argument's name."""
    builder = DiagramBuilder()
    add_robot(builder, None, 2.0, contact=False)
    add_robot(builder, "right", 2.0, contact=False)
    names = {system.get_name() for system in builder.GetSystems()}
    assert {"stc_planner", "base", "arm", "split_command", "configuration"} <= names
    assert {"right.stc_planner", "right.base", "right.arm", "right.split_command", "right.configuration"} <= names
    robot = load_robot(Scenario())
    for name in ("a/b", "", 3):
        with pytest.raises(ValueError, match="name: a robot's name"):
            add_stc_planner(DiagramBuilder(), robot, Scenario().controller, duration=2.0, name=name)


CRATE = ObstacleConfig(name="crate", shape="box", size=[0.25, 0.25, 0.4], position=[0.75, -0.12, 0.2])


def own_world_run(scenario):
    """obstacle_course:around's robot in a plant of one's own, with one's own crate: a body welded
    to the world where the scenario has its obstacle; returns the configurations (every period)
    and the least signed distance of the robot's shapes to the crate in that plant's SceneGraph."""
    robot = load_robot(scenario)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(contact_plant_config(scenario.simulation), builder)
    crate = plant.AddRigidBody("crate", plant.AddModelInstance("my_world"), SpatialInertia.SolidBoxWithMass(
        5.0, *CRATE.size))
    plant.WeldFrames(plant.world_frame(), crate.body_frame(), RigidTransform(CRATE.position))
    plant.RegisterCollisionGeometry(crate, RigidTransform(), Box(*CRATE.size), "crate", ProximityProperties())
    planner = add_stc_planner(builder, robot, scenario.controller, monitor_config=scenario.monitor,
                              path=scenario.path, start=robot.end_effector_position_at(
                                  scenario.initial_configuration(robot)))
    ports, plant, scene_graph = add_contact_robot(
        builder, scenario=scenario, model=robot, command=planner.get_velocity_command_output_port(),
        acceleration=planner.get_acceleration_output_port(), plant=plant, scene_graph=scene_graph)
    builder.Connect(ports.configuration, planner.get_configuration_input_port())
    builder.Connect(ports.velocity, planner.get_velocity_input_port())
    builder.Connect(ports.trunk_tilt, planner.get_trunk_tilt_input_port())
    builder.Connect(scene_graph.get_query_output_port(), planner.get_geometry_query_input_port())
    configuration = LogVectorOutput(ports.configuration, builder, PERIOD)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    clearance = []

    def measure(context):  # the crate's distance in the user's own SceneGraph, every period
        query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
        inspector = query.inspector()
        crate_shape = next(g for g in inspector.GetAllGeometryIds() if inspector.GetName(g).endswith("crate"))
        robot_shapes = [g for g in inspector.GetAllGeometryIds(Role.kProximity)
                        if g != crate_shape and not isinstance(inspector.GetShape(g), HalfSpace)]
        clearance.append(min(query.ComputeSignedDistancePairClosestPoints(crate_shape, g).distance
                             for g in robot_shapes))
        return EventStatus.Succeeded()

    simulator.set_monitor(measure)
    simulator.AdvanceTo(scenario.end_time)
    return configuration.FindLog(simulator.get_context()).data(), np.array(clearance)


@pytest.mark.slow
def test_a_robot_in_ones_own_plant_keeps_clear_of_ones_own_crate():
    """The crate of obstacle_course:around as a body of one's own world: the planner reads it
    through that world's SceneGraph and keeps the safety distance, as it does of the scenario's
    obstacle (without the query the robot drives into it), its base on that run's path. The two
    differ only where the true robot's pose (tilted a fraction of a degree, its joints sagging)
    is not the planner's level one: 0.1 mm is a tenth of what a 0.05° tilt moves a shape 1 m up."""
    scenario = load_scenario("obstacle_course:around", overrides=["simulation.mode=contact"])
    with_obstacle = simulate(scenario)
    scenario.obstacles = []
    configurations, clearance = own_world_run(scenario)
    assert clearance.min() >= scenario.controller.obstacles.safety_distance
    assert clearance.min() == pytest.approx(with_obstacle.clearance.min(), abs=1e-4)
    base = configurations[:2].T
    assert base.shape[0] == with_obstacle.t.size
    assert np.max(np.linalg.norm(base - with_obstacle.configuration[:, :2], axis=1)) < 1e-4


def _own_world(time_step, *, finalize=False, body=None):
    """A builder, with a plant of one's own at `time_step` (s) holding a welded box called `body`."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(contact_plant_config(SimulationConfig(time_step=time_step)), builder)
    if body is not None:
        box = plant.AddRigidBody(body, plant.AddModelInstance("my_world"), SpatialInertia.SolidBoxWithMass(
            1.0, 0.1, 0.1, 0.1))
        plant.WeldFrames(plant.world_frame(), box.body_frame(), RigidTransform([2.0, 0.0, 0.05]))
        plant.RegisterCollisionGeometry(box, RigidTransform(), Box(0.1, 0.1, 0.1), body, ProximityProperties())
    if finalize:
        plant.Finalize()
    return builder, plant, scene_graph


@pytest.mark.parametrize("world, ground, message", [
    (dict(time_step=0.002), True, "its time step is 0.002 s"),
    (dict(time_step=0.001, finalize=True), True, "finalized already"),
    (dict(time_step=0.001, body="base_link"), True, r"bodies \['base_link'\] have the names of the robot's"),
    (dict(time_step=0.001, body="crate"), False, "no half-space to stand on"),
])
def test_a_plant_of_ones_own_that_cannot_take_the_robot_is_refused_by_name(world, ground, message):
    scenario = Scenario(simulation=SimulationConfig(mode="contact", time_step=0.001))
    robot = load_robot(scenario)
    builder, plant, scene_graph = _own_world(**world)
    planner = add_stc_planner(builder, robot, scenario.controller, duration=2.0)
    with pytest.raises(ScenarioError, match=message):
        add_contact_robot(builder, scenario=scenario, model=robot, command=planner.get_velocity_command_output_port(),
                          acceleration=planner.get_acceleration_output_port(), plant=plant, scene_graph=scene_graph,
                          ground=ground)


def test_in_a_world_with_a_ground_the_planner_pairs_what_its_filters_let_meet():
    """The robot beside one's own crate on a half-space ground: the crate is paired with each of the
    robot's shapes, the ground with none; filtered apart in the context (a held object, a dock), the
    crate is not either, though the pairs were memoised before the filter."""
    from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

    from stc_drake.planning.clearance import robot_obstacle_pairs
    from stc_drake.simulation.contact_robot import contact_plant

    scenario = Scenario(simulation=SimulationConfig(mode="contact"))
    model = load_robot(scenario)
    builder, plant, scene_graph = _own_world(scenario.simulation.time_step, body="crate")
    plant, scene_graph, instance, _, _ = contact_plant(builder, scenario, plant=plant, scene_graph=scene_graph)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), instance,
                       model.plant_positions(scenario.initial_configuration(model)))
    scene_context = scene_graph.GetMyMutableContextFromRoot(context)
    robot = [g for body in plant.GetBodyIndices(instance)
             for g in plant.GetCollisionGeometriesForBody(plant.get_body(body))]
    memo = {}
    for filtered in (False, True):
        if filtered:
            crate = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("crate"))
            scene_graph.collision_filter_manager(scene_context).Apply(
                CollisionFilterDeclaration().ExcludeBetween(GeometrySet(crate), GeometrySet(robot)))
        query = scene_graph.get_query_output_port().Eval(scene_context)
        pairs = robot_obstacle_pairs(query, model.plant, 3.0, memo)
        assert {obstacle for *_, (_, obstacle) in pairs} == (set() if filtered else {"my_world::crate"})
        assert all(name.startswith("stc_robot::") for *_, (name, _) in pairs)
        assert len(pairs) == (0 if filtered else len(robot))  # each robot shape with the crate, 3 m around


def test_the_wire_and_the_estimator_take_the_robots_name_too():
    """Two robots' drivers and planner wires, and their estimators, in one builder on one bus,
    each robot on channels of its own (`wire.status_channel`, `wire.command_channel`): each system
    under its robot's name, and the diagram builds."""
    from pydrake.lcm import DrakeLcm

    from stc_drake import StateNoiseConfig, WireConfig, add_planner_wire, add_robot_driver, add_state_estimator
    from stc_drake.config.planner import EstimatorConfig

    lcm = DrakeLcm("memq://")
    builder = DiagramBuilder()
    for name in ("left", "right"):
        scenario = Scenario(simulation=SimulationConfig(mode="contact"),
                            wire=WireConfig(status_channel=f"{name.upper()}_STATUS",
                                            command_channel=f"{name.upper()}_COMMAND"))
        robot = load_robot(scenario)
        driver = add_robot_driver(builder, scenario, robot, lcm, name=name)
        wire = add_planner_wire(builder, scenario, robot, lcm, name=name)
        noisy = EstimatorConfig(measurement_noise=StateNoiseConfig(position=0.001))
        add_state_estimator(builder, robot, noisy, scenario.controller.period, wire.ports["configuration"],
                            wire.ports["velocity"], driver.ports.velocity, name=name)
    names = {system.get_name() for system in builder.GetSystems()}
    for name in ("left", "right"):
        assert {f"{name}.command_guard", f"{name}.status_sender", f"{name}.status_reader", f"{name}.command_sender",
                f"{name}.plant", f"{name}.state_estimator"} <= names
    assert len(builder.Build().GetSystems()) == len(names)
