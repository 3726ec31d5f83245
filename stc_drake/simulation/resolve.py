"""A scenario resolved: read against its robot model once, every value checked once.

`resolve(scenario)` is the one boundary where a scenario is checked. It checks
the values that need no model, reads the model (packages, meshes, held joints,
payload, obstacles) into a plant registered with its own SceneGraph, reads the
base geometry and support polygon from the model's shapes, and checks the
scenario against the model: the initial configuration, the controller's
settings for this robot, the brake and the obstacle dampers. What cannot be run
raises one ScenarioError naming the field; a start that is unstable, or too near
an obstacle, warns (UnstableStartWarning). The diagram is then built from the
ResolvedScenario without checking anything again.
"""

import copy
import warnings
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import SceneGraph

from stc_drake.config import checks
from stc_drake.config.scenario import Scenario
from stc_drake.config.sensors import StateNoiseConfig
from stc_drake.errors import ScenarioError, ScenarioNotice, UnstableStartWarning, scenario_error
from stc_drake.planning.clearance import least_clearance
from stc_drake.planning.ground_forces import SUPPORT_FLOOR, block_shortfall
from stc_drake.planning.joint_box import braking_time
from stc_drake.planning.monitor import stability_reading
from stc_drake.planning.ports import spatial_force
from stc_drake.planning.qp import RowBlock
from stc_drake.planning.recipe import custom_planner, has_stability_rows, is_custom_planner
from stc_drake.planning.room import (
    CENTRE_OF_MASS,
    JOINT_ANGLE,
    JOINT_POSITION,
    PAYLOAD_MASS,
    PUSH_FORCE,
    RoomAtRest,
    room_at_rest,
)
from stc_drake.planning.rows import Phase
from stc_drake.planning.rows.ground import GroundForceRows
from stc_drake.planning.rows.push_energy import PushEnergyRows
from stc_drake.planning.rows.uncertainty import Uncertainty
from stc_drake.planning.rows.zmp import ZmpRows
from stc_drake.planning.stc_qp import StcQp
from stc_drake.robots.model_files import read_robot
from stc_drake.robots.robot_model import RobotModel
from stc_drake.simulation.contact_robot import check_contact_robot


@dataclass(frozen=True)
class ResolvedScenario:
    """A scenario checked against its robot model.

    Attributes:
        scenario: a copy of the Scenario, as resolved.
        robot: the planner's RobotModel: the model read, the base geometry, polygon and limits.
        scene_graph: the SceneGraph holding the robot's geometry (and the obstacles), for the
            diagram to adopt; it belongs to one diagram.
        initial_configuration: q(0) = (x_t, y_t, θ_t, q_m…) (m, rad; m for a prismatic joint).
        end_effector_start: the end effector's world position at q(0) (m).
        external_force: the constant spatial force [τ; f] on the end effector (world frame, N·m, N).
        braking_time: T_b of the brake that certifies every command (s).
        initial_margin: the ZMP's stability margin at rest at q(0) (m, positive inside).
    """

    scenario: Scenario
    robot: RobotModel
    scene_graph: SceneGraph
    initial_configuration: np.ndarray
    end_effector_start: np.ndarray
    external_force: np.ndarray
    braking_time: float
    initial_margin: float


def _tell_the_estimator(scenario: Scenario) -> None:
    """Gives controller.estimator the measurement's noise and delay where it leaves them None: the
    simulation's faults in contact mode (the only mode with a measurement), none in kinematic mode."""
    estimator, faults = scenario.controller.estimator, scenario.simulation.faults
    contact = scenario.simulation.contact
    if estimator.measurement_noise is None:
        estimator.measurement_noise = copy.deepcopy(faults.state_noise) if contact else StateNoiseConfig()
    if estimator.delay_periods is None:
        estimator.delay_periods = faults.delay_periods if contact else 0


def resolve(scenario: Scenario) -> ResolvedScenario:
    """The ResolvedScenario of `scenario`: its robot read once, every value checked once.

    Args:
        scenario: the Scenario to run.

    Returns:
        The ResolvedScenario.

    Raises:
        ScenarioError: a value that cannot be run, or that disagrees with the robot model; the
            message names the field.
    """
    scenario = copy.deepcopy(scenario)
    try:
        checks.check_scenario_values(scenario)
    except ValueError as error:
        raise scenario_error(error) from None
    _tell_the_estimator(scenario)
    scene_graph = SceneGraph()
    robot = read_robot(scenario, scene_graph)
    q0 = scenario.initial_configuration(robot)
    try:
        checks.check_against_model(scenario, robot)
        checks.check_controller_config(scenario.controller, robot.reduced_velocity_count)
        if is_custom_planner(scenario.controller.planner):
            custom_planner(scenario.controller.planner)  # importable, before anything is built
        brake = braking_time(scenario.controller, robot.velocity_limits(), robot.acceleration_limits())
        checks.check_braking_time(brake, scenario.controller.period, scenario.controller.braking_time > 0)
        checks.check_obstacle_avoidance_config(scenario.controller.obstacles, brake)
        if scenario.simulation.contact:
            check_contact_robot(scenario, robot)
    except ValueError as error:
        raise scenario_error(error) from None
    q0.flags.writeable = False
    plant_context = robot.plant.CreateDefaultContext()
    at_rest = np.zeros(robot.reduced_velocity_count)
    robot.set_state(plant_context, q0, at_rest)
    start = robot.end_effector_position(plant_context)
    external_force = spatial_force(scenario.external_force)
    margin = stability_reading(robot, plant_context, q0, at_rest, at_rest, external_force=external_force).margin
    resolved = ResolvedScenario(
        scenario=scenario, robot=robot, scene_graph=scene_graph, initial_configuration=q0,
        end_effector_start=start, external_force=external_force, braking_time=brake, initial_margin=margin)
    if margin <= 0:
        _warn_of_unstable_start(resolved)
    elif has_stability_rows(scenario.controller):
        _warn_of_a_start_the_planner_cannot_keep(resolved)
    if scenario.obstacles:
        _check_start_clearance(resolved)
    for hint in unit_hints(scenario, robot):
        warnings.warn(ScenarioNotice(hint), stacklevel=3)
    traction, plant_friction = scenario.controller.traction, scenario.simulation.faults.friction
    plant_friction = scenario.simulation.friction if plant_friction is None else plant_friction
    if scenario.simulation.contact and traction.enabled and traction.friction > plant_friction:
        warnings.warn(ScenarioNotice(
            f"controller.traction.friction = {traction.friction:g} assumes more grip than the contact plant's ground "
            f"gives (μ = {plant_friction:g}): the wheels may slip where the plan says they hold"), stacklevel=3)
    return resolved


LONG_DISPLACEMENT = 10.0  # m: a path this long is more likely millimetres than metres


def unit_hints(scenario: Scenario, robot: RobotModel) -> list[str]:
    """Notices of values that look given in the wrong unit: a scenario's angles are degrees, its
    lengths metres.

    Args:
        scenario: The Scenario.
        robot: Its RobotModel (which arm joints are revolute).

    Returns:
        One line per implausible value: arm angles all under 2π in magnitude (and not all 0), a
        heading under 2π (and not 0), a displacement (or a waypoint) over LONG_DISPLACEMENT.
    """
    hints = []
    revolute = np.asarray(scenario.initial_arm_deg, dtype=float)[robot.arm_scenario_scale != 1.0]
    if revolute.size and np.any(revolute) and np.all(np.abs(revolute) < 2 * np.pi):
        hints.append(f"initial_arm_deg: every angle is under 2π in magnitude ({np.round(revolute, 3).tolist()}), "
                     "as radians would be; the scenario's angles are degrees")
    heading = scenario.initial_heading_deg
    if heading and abs(heading) < 2 * np.pi:
        hints.append(f"initial_heading_deg: {heading:g} is under 2π, as radians would be; it is read as degrees")
    if scenario.path.waypoints:
        length = float(np.max(np.linalg.norm(np.asarray(scenario.path.waypoints, dtype=float)[:, 1:], axis=1)))
        key = "path.waypoints"
    else:
        length, key = float(np.linalg.norm(scenario.path.displacement)), "path.displacement"
    if length > LONG_DISPLACEMENT:
        hints.append(f"{key}: {length:.3g} m is a long way for one path; its unit is metres")
    return hints


def _check_start_clearance(resolved):
    """Refuses a start inside an obstacle; warns of one nearer than the safety distance."""
    clearance = least_clearance(resolved.robot, resolved.scene_graph, [resolved.initial_configuration])[0]
    safety = resolved.scenario.controller.obstacles.safety_distance
    if clearance < 0:
        raise ScenarioError(f"obstacles: the robot starts {-1e3 * clearance:.1f} mm inside an obstacle")
    if clearance < safety:
        warnings.warn(UnstableStartWarning(
            f"the robot starts {1e3 * clearance:.1f} mm from an obstacle, inside the safety distance "
            f"({1e3 * safety:.0f} mm): the controller moves it away first"), stacklevel=4)


def _warn_of_a_start_the_planner_cannot_keep(resolved):
    """The warnings of a start the planner's own rows at rest refuse: the ground's, and the declared
    push's room; one StcQp and one Linearisation at rest at q(0) for both."""
    qp = StcQp(resolved.robot, resolved.scenario.controller, resolved.scenario.path.duration)
    at_rest = np.zeros(resolved.robot.reduced_velocity_count)
    lin = qp.linearisation(resolved.initial_configuration, at_rest, external_force=resolved.external_force)
    _warn_of_a_start_the_ground_cannot_carry(resolved, qp, lin)
    if any(isinstance(family, PushEnergyRows) for family in qp.recipe):
        _warn_of_a_start_short_of_the_push_room(resolved, qp, lin)


def _warn_of_a_start_the_ground_cannot_carry(resolved, qp, lin):
    """Warns where at rest at q(0) a robot of the declared uncertainty has its ZMP less than δ
    inside, or no split of the support wrench keeps every support at the floor, or keeps the
    wheels inside their friction cones: the planner's own rows at rest, without the room it
    keeps (`ZmpRows` and `GroundForceRows` with their caps off)."""
    controller, polygon, uncertainty = resolved.scenario.controller, resolved.robot.polygon, qp.uncertainty
    if uncertainty.declared:
        # At rest a row holds where its bound is ≥ 0: the nominal robot's; the payload's models'
        # (rows of their own, held as they are); and the whole set's, whose room for the centre of
        # mass and a push the planner keeps no smaller than it is (`uncertainty.kept_tightening`).
        payload_only = Uncertainty(payload_error=uncertainty.payload_error, payload_mass=uncertainty.payload_mass)
        nominal, payloads = (_least_bound(ZmpRows(polygon, controller.zmp_margin, errors, keep_room=False)
                                          .blocks(lin, Phase.STOPPING)) for errors in (Uncertainty(), payload_only))
        room = room_at_rest(lin, polygon, controller.zmp_margin, uncertainty,
                            resolved.robot.arm_scenario_scale != 1.0)
        if nominal >= 0 and room.left < 0:
            warnings.warn(UnstableStartWarning(_no_room_message(room, controller.uncertainty, payloads < 0)),
                          stacklevel=5)
            return
    ground = next(family for family in qp.recipe if isinstance(family, GroundForceRows))
    at_the_floor = GroundForceRows(ground.contacts, ground.limits, keep_floors=False).blocks(lin, Phase.STOPPING)
    if not at_the_floor:
        return  # no floor, friction cone or wheel torque to meet
    block, = at_the_floor
    floors = [i for i, name in enumerate(block.families()) if name == SUPPORT_FLOOR]
    missing = block_shortfall(RowBlock(block.matrix[floors], block.bound[floors], auxiliary=block.auxiliary[floors]))
    if missing > 0:
        contacts = ground.contacts
        loads = contacts.loads(lin.static)[:contacts.count]
        least = f" (the least is {np.min(loads):.1f} N)" if contacts.count == 3 else ""
        problem = (f"no split of its weight keeps every support at controller.min_support_force = "
                   f"{controller.min_support_force:g} N{least}, by {missing:.1f} N")
    else:
        missing = block_shortfall(block)
        if missing <= 0:
            return
        problem = (f"the wheels cannot hold it without slipping or passing their torque limits: their ground "
                   f"forces need more than μ = {controller.traction.friction:g} of their loads, by {missing:.1f} N")
    warnings.warn(UnstableStartWarning(
        f"at rest in the initial configuration {problem}; the controller first moves to raise the loads and "
        "relieve the wheels (expect TASK_RELAXED periods)"), stacklevel=5)


def _no_room_message(room: RoomAtRest, declared, payload_short: bool) -> str:
    """The warning of a start where the declared set takes more room than there is (`room`), its
    entries named with what each takes; `payload_short`: the payload's models alone lack room."""
    values = {PAYLOAD_MASS: f"{declared.payload_mass:g} kg", CENTRE_OF_MASS: f"{1e3 * declared.centre_of_mass:g} mm",
              PUSH_FORCE: f"{declared.push_force:g} N", JOINT_ANGLE: f"{declared.joint_angle_deg:g}°",
              JOINT_POSITION: f"{1e3 * declared.joint_position:g} mm"}
    by_size = sorted(room.costs.items(), key=lambda item: -item[1])
    taken = [f"{name} {values[name]} " + (f"takes {1e3 * cost:.1f} mm" if cost >= 0 else
                                          f"gives {-1e3 * cost:.1f} mm back") for name, cost in by_size]
    whom = "" if not room.payload_change else (
        f" (for the robot of the set carrying {abs(room.payload_change):g} kg "
        f"{'more' if room.payload_change > 0 else 'less'})")
    lighter = (", though the push is priced at the nominal weight: a robot of the set lighter by it would need "
               f"{100 * declared.mass_scale / (1 - declared.mass_scale):.0f} % more of the push's room"
               if declared.push_force else "")
    scale = (f"; mass_scale {declared.mass_scale:g} takes none of it (it raises the support floor and lowers the "
             f"torque limits{lighter})" if declared.mass_scale else "")
    then = ("the controller stops until it can (expect SAFE_STOP periods)" if payload_short else
            "the controller keeps the ZMP no nearer that edge than it starts and first moves it back into room, "
            "the task giving way; where it can move it no farther, it stops (expect TASK_RELAXED periods, and "
            "SAFE_STOP ones where it stops)")
    shares = [f"controller.zmp_margin keeps {1e3 * room.margin:.1f} mm", *taken]
    return (f"controller.uncertainty leaves no room to move from the start: at rest the ZMP lies "
            f"{1e3 * room.distance:.1f} mm inside edge {room.edge + 1}, of which {', '.join(shares[:-1])} and "
            f"{shares[-1]}: {-1e3 * room.left:.1f} mm more than there is{whom}{scale}; {then}")


def _warn_of_a_start_short_of_the_push_room(resolved, qp, lin):
    """Warns where the centre of mass starts nearer an edge than the declared push's static room
    (`rows.push_energy`): the planner keeps it no nearer, but a push over that edge may tip it.
    `qp` is the scenario's StcQp and `lin` its Linearisation at rest at q(0)."""
    family = next(family for family in qp.recipe if isinstance(family, PushEnergyRows))
    room, distances = family.room(lin, lin.weight), family.distances(lin)
    short = int(np.argmax(room - distances))
    if distances[short] >= room[short]:
        return
    push = resolved.scenario.controller.uncertainty.push
    warnings.warn(UnstableStartWarning(
        f"the centre of mass starts {1e3 * distances[short]:.1f} mm inside edge {short + 1}, short of the "
        f"{1e3 * room[short]:.1f} mm that controller.uncertainty.push ({push.force:g} N for {push.duration:g} s) "
        "needs: the controller keeps it no nearer, but such a push over that edge may tip the robot"), stacklevel=5)


def _least_bound(blocks) -> float:
    """The least bound of a family's rows: at rest, from rest (v = 0), every row holds where it is ≥ 0."""
    return min(float(np.min(block.bound)) for block in blocks)


def _warn_of_unstable_start(resolved):
    message = ("the initial configuration is not stable: its zero-moment point lies outside "
               f"the support polygon (stability margin {1e3 * resolved.initial_margin:.1f} mm)")
    if has_stability_rows(resolved.scenario.controller):
        message += (", and no command keeps the ZMP inside from there: the controller brakes with the "
                    "least tipping (expect LEAST_TIPPING_STOP periods)")
    warnings.warn(UnstableStartWarning(message), stacklevel=4)
