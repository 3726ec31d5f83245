"""The robot on contact physics, wired for the planner.

        acceleration ─▶ joint_reference ─▶ plant (desired state) ◀── feedforward ◀─ configuration,
                                            │  SAP, ground, actuators            command, acceleration
                                            ├─▶ plant_state_adapter ─▶ configuration, velocity, wheel_angles
                                            ├─▶ trunk_imu ─▶ trunk_tilt (roll, pitch, their rates)
                                            ├─▶ support_contacts ─▶ normal_forces, centre_of_pressure, tilt,
                                            │                       wheel_slip
                                            └─▶ joint_torques (net actuation, in the order of q̇_v)

Before the run the robot settles on the ground for SETTLING_TIME at the
scenario's initial pose, its joints held there; the run starts from that
state, which is the diagram's default.
"""

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from pydrake.common.value import AbstractValue
from pydrake.geometry import ProximityProperties, Role, RoleAssign, SceneGraph
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import CoulombFriction, ExternallyAppliedSpatialForce, MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import (
    ConstantValueSource,
    ConstantVectorSource,
    LogVectorOutput,
    MatrixGain,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from stc_drake.config.checks import check_simulation_config
from stc_drake.config.scenario import Scenario
from stc_drake.errors import ScenarioError, scenario_error
from stc_drake.geometry.differential_drive import BASE_POSE_SIZE, WHEEL_COUNT
from stc_drake.planning.clearance import has_ground
from stc_drake.planning.estimator import noise_scales
from stc_drake.planning.names import system_prefix
from stc_drake.planning.ports import spatial_force
from stc_drake.robots.actuators import check_contact_actuators, complete_actuators
from stc_drake.robots.model_files import add_scenario_robot
from stc_drake.robots.robot_model import RobotModel
from stc_drake.simulation.contact import (
    SETTLING_TIME,
    SUPPORT_MATCH_TOLERANCE,
    actuator_order,
    actuator_torques,
    add_contact_model,
    add_contact_plant,
    contact_material,
    deformable_warning_silenced,
)
from stc_drake.simulation.faults import EndEffectorPushes, Measurement, perturb_plant, true_scenario
from stc_drake.simulation.feedforward import InverseDynamicsFeedforward
from stc_drake.simulation.imu import TrunkImu
from stc_drake.simulation.joint_reference import JointReference
from stc_drake.simulation.kinematic_robot import RobotPorts
from stc_drake.simulation.plant_state_adapter import PlantStateAdapter
from stc_drake.simulation.signals import PLANT_STATE
from stc_drake.simulation.support_contacts import SupportContacts


@dataclass
class SettledRobot:
    """The contact plant's positions after settling, and the (body name, geometry name) of
    the collision geometries that carry the support polygon's vertices, in its order."""

    positions: np.ndarray
    support_keys: list


def contact_plant(builder: DiagramBuilder, scenario: Scenario, *, plant: MultibodyPlant | None = None,
                  scene_graph: SceneGraph | None = None, ground: bool = True):
    """A finalized contact plant of the scenario's robot in `builder`: (plant, scene_graph,
    model instance, RobotModel of it, actuator matrix P of `actuator_order`). Its casters
    (the supports off the wheels) are frictionless: they swivel and roll. It is the true robot
    of the scenario's faults (`true_scenario`; the masses are set in a context by
    `perturb_plant`).

    Given a `plant` of one's own (unfinalized, with its `scene_graph`, in `builder`), the robot
    and, if `ground`, the ground are added to it and it is finalized (`check_world`)."""
    scenario = true_scenario(scenario)
    description = scenario.robot

    def add_robot_with_actuators(plant):
        instance = add_scenario_robot(plant, scenario, contact_material(scenario.simulation.friction))
        try:
            complete_actuators(plant, instance, description.wheel_joints + description.arm_joints,
                               description.actuator_gains)
        except ValueError as error:
            raise ScenarioError(str(error)) from None
        return instance

    if plant is None:
        plant, scene_graph, instance = add_contact_plant(builder, add_robot_with_actuators, scenario.simulation)
    else:
        check_world(plant, scene_graph, scenario.simulation.time_step)
        instance = add_contact_model(plant, scene_graph, add_robot_with_actuators, scenario.simulation.friction,
                                     ground=ground)
        check_names_apart(plant, instance)
    plant.Finalize()
    if plant.num_positions() != plant.num_positions(instance):
        raise ScenarioError(
            f"plant: its other bodies move ({plant.num_positions() - plant.num_positions(instance)} positions of "
            "their own); the contact robot reads the whole plant's state, so weld them to the world "
            "(WeldFrames) or give the robot a plant of its own")
    inspector = scene_graph.model_inspector()
    if not ground and not has_ground(inspector):
        raise ScenarioError("ground: False, but the plant has no half-space to stand on; the planner's obstacle rows "
                            "take every shape that is neither the robot's nor a half-space for an obstacle, a floor "
                            "of boxes too, so give the ground as a HalfSpace (or leave ground=True)")
    robot = RobotModel(plant, description, inspector)
    free_casters(plant, scene_graph, robot)
    return plant, scene_graph, instance, robot, actuator_order(robot, plant)


def check_names_apart(plant: MultibodyPlant, instance) -> None:
    """Raises ScenarioError where a body of one's own has the name of one of the robot's: the robot's
    parts are found by their names."""
    shared = sorted(body.name() for body in (plant.get_body(index) for index in plant.GetBodyIndices(instance))
                    if plant.NumBodiesWithName(body.name()) > 1)
    if shared:
        raise ScenarioError(f"plant: its bodies {shared} have the names of the robot's; rename yours, since the "
                            "robot's parts are found by their names")


def check_world(plant: MultibodyPlant, scene_graph: SceneGraph | None, time_step: float) -> None:
    """Raises ScenarioError where a plant of one's own cannot take the contact robot: finalized
    already, without its SceneGraph, or stepping at another time step than simulation.time_step."""
    if plant.is_finalized():
        raise ScenarioError("plant: it is finalized already; add the contact robot before plant.Finalize() "
                            "(add_contact_robot finalizes it)")
    if scene_graph is None or not plant.geometry_source_is_registered():
        raise ScenarioError("plant: give it with its SceneGraph (plant, scene_graph = AddMultibodyPlant(...)); "
                            "the robot stands on the ground through its contact geometry")
    if plant.time_step() != time_step:
        raise ScenarioError(f"plant: its time step is {plant.time_step()} s, simulation.time_step is {time_step} s; "
                            "make it with AddMultibodyPlant(contact_plant_config(scenario.simulation), builder)")


def geometry_key(plant: MultibodyPlant, inspector, geometry) -> tuple:
    """(body name, geometry name) of a geometry: its name alone need not be unique."""
    return plant.GetBodyFromFrameId(inspector.GetFrameId(geometry)).name(), inspector.GetName(geometry)


def support_keys(robot: RobotModel) -> list:
    """Per support polygon vertex, the (body name, geometry name) of the collision shape standing
    there (`geometry_key`); raises ValueError for a vertex no shape stands within
    SUPPORT_MATCH_TOLERANCE of."""
    points = robot.from_model.support_points if robot.from_model is not None else ()
    keys = []
    for i, vertex in enumerate(robot.polygon.vertices):
        gaps = [math.dist(point.point[:2], vertex[:2]) for point in points]
        nearest = int(np.argmin(gaps)) if gaps else None
        if nearest is None or gaps[nearest] > SUPPORT_MATCH_TOLERANCE:
            raise ValueError(
                f"robot.support_polygon: vertex {i + 1} at {np.round(vertex, 4).tolist()} m (trunk frame) "
                f"touches no collision shape of the model within {SUPPORT_MATCH_TOLERANCE * 1e3:g} mm; "
                "contact mode needs a collision shape at each support")
        keys.append((points[nearest].body, points[nearest].geometry))
    return keys


def free_casters(plant: MultibodyPlant, scene_graph: SceneGraph, robot: RobotModel) -> None:
    """Takes the friction off the collision shapes that stand on the ground but are not wheels."""
    points = robot.from_model.support_points if robot.from_model is not None else ()
    casters = {(point.body, point.geometry) for point in points if not point.on_wheel}
    inspector = scene_graph.model_inspector()
    for geometry in inspector.GetAllGeometryIds(Role.kProximity):
        if geometry_key(plant, inspector, geometry) in casters:
            properties = ProximityProperties(inspector.GetProximityProperties(geometry))
            properties.UpdateProperty("material", "coulomb_friction", CoulombFriction(0.0, 0.0))
            scene_graph.AssignRole(plant.get_source_id(), geometry, properties, RoleAssign.kReplace)


def held_robot(scenario: Scenario, model: RobotModel) -> tuple[Diagram, Context, RobotModel]:
    """The contact plant of `scenario` alone, without a planner: its robot at the initial pose,
    every joint held there by its PD (with the gravity feed-forward of `model`, the planner's
    RobotModel, if the scenario asks for feed-forward).

    Args:
        scenario: The Scenario.
        model: The planner's RobotModel.

    Returns:
        (the Diagram, its context with the robot at the initial pose, the contact plant's
        RobotModel).
    """
    builder = DiagramBuilder()
    plant, scene_graph, instance, robot, P = contact_plant(builder, scenario)
    q0 = scenario.initial_configuration(model)
    joints = np.concatenate([np.zeros(WHEEL_COUNT), q0[BASE_POSE_SIZE:]])
    desired = builder.AddSystem(ConstantVectorSource(np.kron(np.eye(2), P) @ np.concatenate(
        [joints, np.zeros_like(joints)])))
    builder.Connect(desired.get_output_port(), plant.get_desired_state_input_port(instance))
    rest = np.zeros_like(joints)
    # The wheels are held by their PD, which gives the ground what friction it can take.
    torques = (actuator_torques(model, P, model.plant.CreateDefaultContext(), q0, rest, rest,
                                external_force=spatial_force(scenario.external_force), drive_wheels=False)
               if scenario.simulation.feedforward else np.zeros(P.shape[0]))
    feedforward = builder.AddSystem(ConstantVectorSource(torques))
    builder.Connect(feedforward.get_output_port(), plant.get_actuation_input_port(instance))
    push_end_effector(builder, plant, robot, scenario.external_force)
    diagram = builder.Build()
    with deformable_warning_silenced():  # Drake says it once, at the first context of a contact plant
        context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    perturb_plant(plant, plant_context, instance, scenario.robot.base_body, scenario.simulation.faults)
    plant.SetPositions(plant_context, robot.plant_positions(q0))
    return diagram, context, robot


def replayed_robot(scenario: Scenario, model: RobotModel, times: ArrayLike, commands: ArrayLike,
                   accelerations: ArrayLike) -> tuple[Diagram, Context, MultibodyPlant]:
    """The contact robot of a run of `scenario`, driven by the planner's logged outputs in place
    of the planner: the same robot, on the same motion, without a planner to pay for.

    It is built as a run builds it (`add_contact_robot`: settled, with its actuators,
    feed-forward and faults), and logs the robot's signals (its configuration, wheel angles,
    normal forces, …, and the plant's state) every log period in loggers named `log_<signal>`.

    A sample at t holds the planner's output of the period that ends at t, so each is held
    from half a plant step after the sample before: at the period's first step the plant
    still reads the last period's (as it does the planner's, whose update of that instant it
    does not see), and the feed-forward's update one step later reads the new one. Given the
    `velocity_command` and `acceleration` of a contact run logged every control period, the
    robot moves exactly as it did in that run (those of a kinematic run play its plan open
    loop on contact physics).

    Args:
        scenario: The Scenario, whose simulation section sets the contact robot up (its mode
            aside).
        model: The planner's RobotModel.
        times: The sample times (s): 0, Δt, 2Δt, … for the control period Δt.
        commands: The planner's velocity_command at each (rad/s), one row per sample.
        accelerations: Its acceleration at each (rad/s²), one row per sample.

    Returns:
        (the Diagram, its context with the true robot of the faults, the contact plant).

    Raises:
        ValueError: If the times are not the control period's multiples from 0, or the commands
            or accelerations are not one row of q̇_v's size per sample.
        ScenarioError: What contact physics cannot run of the scenario (`add_contact_robot`).
    """
    times = np.asarray(times, dtype=float)
    period = scenario.controller.period
    if times.ndim != 1 or times.size < 2 or not np.allclose(times, period * np.arange(times.size),
                                                            rtol=0, atol=1e-9):
        raise ValueError(f"times: a run logged at its control period ({period} s) from 0 is replayed, not "
                         f"samples at {times[:3]}…")
    rows = (times.size, model.reduced_velocity_count)
    held = []
    for name, values in (("commands", commands), ("accelerations", accelerations)):
        values = np.asarray(values, dtype=float)
        if values.shape != rows:
            raise ValueError(f"{name}: one row of {rows[1]} per sample time ({rows}), not {values.shape}")
        held.append(PiecewisePolynomial.ZeroOrderHold(
            np.concatenate([[0.0], times + 0.5 * scenario.simulation.time_step]),
            np.vstack([values, values[-1:]]).T))
    builder = DiagramBuilder()
    command, acceleration = (builder.AddNamedSystem(f"replayed_{name}", TrajectorySource(trajectory))
                             for name, trajectory in zip(("command", "acceleration"), held))
    ports, plant, _ = add_contact_robot(builder, scenario=scenario, model=model, command=command.get_output_port(),
                                        acceleration=acceleration.get_output_port())
    for name, port in {"configuration": ports.configuration, "wheel_angles": ports.wheel_angles,
                       **ports.signals}.items():  # the robot's signals, logged as a run logs them
        LogVectorOutput(port, builder, scenario.log_period).set_name(f"log_{name}")
    diagram = builder.Build()
    with deformable_warning_silenced():
        context = diagram.CreateDefaultContext()
    instance = plant.GetBodyByName(scenario.robot.base_body).model_instance()
    perturb_plant(plant, plant.GetMyMutableContextFromRoot(context), instance, scenario.robot.base_body,
                  scenario.simulation.faults)
    return diagram, context, plant


def settle(scenario: Scenario, model: RobotModel) -> SettledRobot:
    """The SettledRobot of `scenario`: its `held_robot` standing at the initial pose for
    SETTLING_TIME."""
    diagram, context, robot = held_robot(scenario, model)
    Simulator(diagram, context).AdvanceTo(SETTLING_TIME)
    positions = robot.plant.GetPositions(robot.plant.GetMyContextFromRoot(context))
    return SettledRobot(positions=positions, support_keys=support_keys(robot))


def push_end_effector(builder: DiagramBuilder, plant: MultibodyPlant, robot: RobotModel, force, *,
                      name: str = "end_effector_push") -> None:
    """Applies the constant world-frame `force` (N) to `robot`'s end effector, at its origin, in
    the contact `plant`, from a source system called `name`; nothing for a zero force."""
    if not np.any(force):
        return
    frame = robot.end_effector_frame
    push = ExternallyAppliedSpatialForce()
    push.body_index = frame.body().index()
    push.p_BoBq_B = frame.GetFixedPoseInBodyFrame().translation()
    push.F_Bq_W = SpatialForce(np.zeros(3), np.asarray(force, dtype=float))
    source = builder.AddNamedSystem(name, ConstantValueSource(AbstractValue.Make([push])))
    builder.Connect(source.get_output_port(), plant.get_applied_spatial_force_input_port())


def check_contact_robot(scenario: Scenario, model: RobotModel) -> None:
    """Raises ValueError where contact mode cannot run `scenario`'s robot: a support polygon
    vertex on which no collision shape stands, or a planned joint without one actuator with
    PD gains. (The simulation section itself is checked with the scenario's values.)

    Args:
        scenario: the Scenario, in contact mode.
        model: the planner's RobotModel of it.

    Raises:
        ValueError: naming the field or joint at fault.
    """
    support_keys(model)
    check_contact_actuators(model.plant, model.wheel_joints + model.arm_joints, scenario.robot.actuator_gains)


def add_contact_robot(builder: DiagramBuilder, *, scenario: Scenario, model: RobotModel, command: OutputPort,
                      acceleration: OutputPort, name: str | None = None, plant: MultibodyPlant | None = None,
                      scene_graph: SceneGraph | None = None,
                      ground: bool = True) -> tuple[RobotPorts, MultibodyPlant, SceneGraph]:
    """Adds the contact plant of `scenario`, settled, driven by the planner's `command` and
    `acceleration` through its actuators; its settings are checked here first
    (`check_contact_robot`), as `resolve` checks a scenario's.

    Given a `plant` of one's own with its `scene_graph` (from `AddMultibodyPlant`, made with
    `contact_plant_config(scenario.simulation)`, and holding one's own bodies welded to the world:
    a table, a shelf, a crate), the robot joins it as a model instance, the ground too if
    `ground`, and the plant is finalized here. Connect `scene_graph.get_query_output_port()` to
    the planner's `geometry_query` and its obstacle rows keep the robot clear of those bodies.

    Args:
        builder: the DiagramBuilder.
        scenario: the Scenario, whose simulation section sets the plant up.
        model: the planner's RobotModel.
        command: the planner's velocity_command output port.
        acceleration: the planner's acceleration output port.
        name: Prefixed, as "NAME.", to the names of the systems added (and of the plant and its
            SceneGraph where they are made here), so that several robots share one diagram; None
            for none.
        plant: A MultibodyPlant of one's own, not yet finalized, or None for one of the robot's own.
        scene_graph: That plant's SceneGraph.
        ground: With a plant of one's own, register the ground (a half-space at z = 0 with
            simulation.friction) on its world body; False for a ground of one's own, which must be
            a HalfSpace (any other shape is an obstacle to the planner's rows).

    Returns:
        (RobotPorts, the contact plant, its SceneGraph).

    Raises:
        ScenarioError: what contact mode cannot run, named; a plant of one's own that is
            finalized, has no SceneGraph, steps at another time step, has bodies that move or that
            bear the names of the robot's, or (with `ground` False) has no half-space.
    """
    try:
        check_simulation_config(scenario.simulation, scenario.controller.period)
        check_contact_robot(scenario, model)
    except ValueError as error:
        raise scenario_error(error) from None
    return build_contact_robot(builder, scenario, model, command, acceleration, name=name, plant=plant,
                               scene_graph=scene_graph, ground=ground)


def build_contact_robot(builder: DiagramBuilder, scenario: Scenario, model: RobotModel, command: OutputPort,
                        acceleration: OutputPort, *, name: str | None = None, plant: MultibodyPlant | None = None,
                        scene_graph: SceneGraph | None = None,
                        ground: bool = True) -> tuple[RobotPorts, MultibodyPlant, SceneGraph]:
    """`add_contact_robot` without its checks, for a scenario that `resolve` has checked."""
    prefix = system_prefix(name)
    own_plant = plant is None
    config, period = scenario.simulation, scenario.controller.period
    settled = settle(scenario, model)
    plant, scene_graph, instance, robot, P = contact_plant(builder, scenario, plant=plant, scene_graph=scene_graph,
                                                           ground=ground)
    if own_plant and name is not None:
        plant.set_name(prefix + "plant")
        scene_graph.set_name(prefix + "scene_graph")
    plant.SetDefaultPositions(instance, settled.positions)
    q0 = scenario.initial_configuration(model)
    wheel_angles = robot.wheel_angles_from_plant(settled.positions)

    reference = builder.AddNamedSystem(prefix + "joint_reference", JointReference(
        np.concatenate([wheel_angles, q0[BASE_POSE_SIZE:]]), config.time_step, P))
    adapter = builder.AddNamedSystem(prefix + "plant_state_adapter",
                                     PlantStateAdapter(robot, q0[2], wheel_angles))
    inspector = scene_graph.model_inspector()
    by_key = {geometry_key(plant, inspector, geometry): geometry for geometry in inspector.GetAllGeometryIds()}
    wheels = [plant.GetCollisionGeometriesForBody(joint.child_body()) for joint in robot.wheel_joints]
    supports = builder.AddNamedSystem(prefix + "support_contacts", SupportContacts(
        robot, [by_key[key] for key in settled.support_keys], wheels))
    # The actuators' torques (PD and feed-forward, within their effort limits), in the order of q̇_v.
    torques = builder.AddNamedSystem(prefix + "joint_torques", MatrixGain(P.T))
    builder.Connect(plant.get_net_actuation_output_port(instance), torques.get_input_port())
    builder.Connect(acceleration, reference.get_acceleration_input_port())
    builder.Connect(reference.get_desired_state_output_port(), plant.get_desired_state_input_port(instance))
    builder.Connect(plant.get_state_output_port(), adapter.get_plant_state_input_port())
    builder.Connect(plant.get_state_output_port(), supports.get_plant_state_input_port())
    builder.Connect(plant.get_contact_results_output_port(), supports.get_contact_results_input_port())
    if config.feedforward:
        feedforward = builder.AddNamedSystem(prefix + "feedforward", InverseDynamicsFeedforward(
            model, P, period, config.time_step, spatial_force(scenario.external_force)))
        builder.Connect(adapter.get_configuration_output_port(), feedforward.get_configuration_input_port())
        builder.Connect(command, feedforward.get_velocity_command_input_port())
        builder.Connect(acceleration, feedforward.get_acceleration_input_port())
        actuation = feedforward.get_actuation_output_port()
    else:
        actuation = builder.AddNamedSystem(
            prefix + "no_feedforward", ConstantVectorSource(np.zeros(P.shape[0]))).get_output_port()
    builder.Connect(actuation, plant.get_actuation_input_port(instance))
    faults = config.faults
    if np.any(faults.push.force):
        pushes = builder.AddNamedSystem(prefix + "end_effector_pushes", EndEffectorPushes(
            robot.end_effector_frame, scenario.external_force, faults.push))
        builder.Connect(pushes.get_applied_forces_output_port(), plant.get_applied_spatial_force_input_port())
    else:
        push_end_effector(builder, plant, robot, scenario.external_force, name=prefix + "end_effector_push")
    measured_configuration = measured_velocity = None
    noise = faults.state_noise
    if faults.delay_periods or noise.any:
        measurement = builder.AddNamedSystem(prefix + "measurement", Measurement(
            *noise_scales(model, noise), period, faults.delay_periods, scenario.simulation.seed))
        builder.Connect(adapter.get_configuration_output_port(), measurement.get_configuration_input_port())
        builder.Connect(adapter.get_velocity_output_port(), measurement.get_velocity_input_port())
        measured_configuration = measurement.get_configuration_output_port()
        measured_velocity = measurement.get_velocity_output_port()
    imu = builder.AddNamedSystem(prefix + "trunk_imu", TrunkImu(
        robot, math.radians(faults.imu_noise.tilt_deg), math.radians(faults.imu_noise.rate_deg_s), period,
        scenario.simulation.seed))
    builder.Connect(plant.get_state_output_port(), imu.get_plant_state_input_port())
    ports = RobotPorts(
        configuration=adapter.get_configuration_output_port(), velocity=adapter.get_velocity_output_port(),
        wheel_angles=adapter.get_wheel_angles_output_port(),
        signals={"normal_forces": supports.get_normal_forces_output_port(),
                 "centre_of_pressure": supports.get_centre_of_pressure_output_port(),
                 "tilt": supports.get_tilt_output_port(),
                 "wheel_slip": supports.get_wheel_slip_output_port(),
                 "joint_torques": torques.get_output_port(),
                 PLANT_STATE: plant.get_state_output_port()},
        measured_configuration=measured_configuration, measured_velocity=measured_velocity,
        trunk_tilt=imu.get_trunk_tilt_output_port())
    return ports, plant, scene_graph
