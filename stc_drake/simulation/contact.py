"""The robot as a dynamic plant on the ground: the contact plant, its actuators, and a fall.

A discrete MultibodyPlant (SAP, point contact) holds the robot with its trunk
floating over a ground half-space. Every wheel and arm joint has an actuator
whose PD gains (declared in the model) make it track a desired state: the
motion the planner commands (`joint_reference`). The systems that turn the
plant's state into what the planner reads (`plant_state_adapter`), give the
feed-forward torques (`feedforward`) and turn its contact forces into
per-support normal forces, the centre of pressure and the trunk's tilt
(`support_contacts`) have modules of their own; `contact_robot` wires them.
"""

import contextlib
import logging
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike
from pydrake.geometry import (
    AddContactMaterial,
    CollisionFilterDeclaration,
    GeometrySet,
    HalfSpace,
    ProximityProperties,
    RoleAssign,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import Context, DiagramBuilder

from stc_drake.config.simulation import SimulationConfig
from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.geometry.hull import clockwise_hull
from stc_drake.planning.ground_forces import GroundContacts, wheel_drive_torques

# Ground contact: a stiff point contact (N/m, combined k₁k₂/(k₁+k₂) = 5e5 N/m) sinks the
# robot by about 0.2 mm. SAP's near-rigid regime would otherwise soften the wheels'
# contacts to about 6e4 N/m, because its estimate of the Delassus operator sees the
# light wheels (tilting the trunk by 0.3° at rest); 0.1 keeps that regime for
# stiffer contacts only.
POINT_CONTACT_STIFFNESS = 1.0e6
NEAR_RIGID_THRESHOLD = 0.1
SETTLING_TIME = 0.5  # s the robot rests on the ground before a run starts
SUPPORT_MATCH_TOLERANCE = 0.005  # m, from a support polygon vertex to its contact point
LOADED_FORCE = 1.0  # N: a support carrying less than this is unloaded (lifted off)
TIPPED_TILT = math.radians(5.0)  # rad: a trunk tilted further than this has tipped over
RESTING_TILT = math.radians(1.0)  # rad: a trunk tilted less than this at the end stands (at rest on the
# stiff contacts it tilts by about 0.1°)


def tipped_over(tilt: ArrayLike, final_normal_forces: ArrayLike, polygon) -> bool:
    """Whether a contact run fell over, as a person would say it did: how it ends.

    It fell when at its end the trunk lies tilted past TIPPED_TILT, or the supports still
    loaded (≥ LOADED_FORCE) span no polygon while the trunk is tilted by more than RESTING_TILT:
    it is going over. On three supports that is any one lifted; on TIAGo's six, the rear casters
    may unload while the robot stands. A trunk that tilted further on the way and came back to
    stand is no fall (`SimulationResult.tilt_recovered` tells of it), nor a support unloaded under
    a level trunk, a wheel chattering as it slips, which the slip reports.

    Args:
        tilt: The trunk's tilt over the run (rad).
        final_normal_forces: Each support's normal force at the run's end (N), in the
            polygon's order.
        polygon: The SupportPolygon.

    Returns:
        True when the run fell over.
    """
    tilt = np.asarray(tilt, dtype=float)
    if tilt[-1] > TIPPED_TILT:
        return True
    standing = polygon.vertices[np.asarray(final_normal_forces) >= LOADED_FORCE]
    return len(clockwise_hull(standing[:, :2])) < 3 and tilt[-1] > RESTING_TILT


def contact_material(friction: float) -> ProximityProperties:
    """The ground's contact properties; obstacles get them too.

    Args:
        friction: The Coulomb friction coefficient, static and dynamic.

    Returns:
        ProximityProperties with POINT_CONTACT_STIFFNESS (N/m) and that friction.
    """
    properties = ProximityProperties()
    AddContactMaterial(point_stiffness=POINT_CONTACT_STIFFNESS, friction=CoulombFriction(friction, friction),
                       properties=properties)
    return properties


def contact_plant_config(config: SimulationConfig) -> MultibodyPlantConfig:
    """The MultibodyPlantConfig the contact robot is tuned for: a discrete SAP plant of
    `config.time_step` (s), point contact; pass it to `AddMultibodyPlant` for a world of one's own."""
    return MultibodyPlantConfig(
        time_step=config.time_step, discrete_contact_approximation="sap", contact_model="point",
        sap_near_rigid_threshold=NEAR_RIGID_THRESHOLD, use_sampled_output_ports=False)


def add_contact_plant(builder: DiagramBuilder, model_loader: Callable, config: SimulationConfig):
    """Adds a discrete SAP MultibodyPlant and its SceneGraph to `builder`, with the ground and the robot.

    Args:
        builder: The DiagramBuilder to add the plant to.
        model_loader: `model_loader(plant)` adds the robot and returns its model instance.
        config: The simulation's settings: the plant's `time_step` (s) and `friction`.

    Returns:
        (plant, scene_graph, model instance), the plant not yet finalized.
    """
    plant, scene_graph = AddMultibodyPlant(contact_plant_config(config), builder)
    return plant, scene_graph, add_contact_model(plant, scene_graph, model_loader, config.friction)


def add_contact_model(plant: MultibodyPlant, scene_graph, model_loader: Callable, friction: float, *,
                      ground: bool = True):
    """Adds the robot to an unfinalized contact plant, with the ground (a half-space at z = 0) if asked.

    The ground and every robot geometry with friction get `friction`, so that their combined
    coefficient is exactly that; the robot's own geometries do not collide with one another.

    Args:
        plant: The plant, not yet finalized, registered with `scene_graph`.
        scene_graph: Its SceneGraph.
        model_loader: `model_loader(plant)` adds the robot and returns its model instance.
        friction: The Coulomb coefficient of the ground and the robot.
        ground: Register the ground on the plant's world body.

    Returns:
        The robot's model instance.
    """
    instance = model_loader(plant)
    coulomb = CoulombFriction(friction, friction)
    if ground:
        plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform(), HalfSpace(), "ground",
                                        contact_material(friction))
    inspector = scene_graph.model_inspector()
    robot_geometries = [geometry for body in plant.GetBodyIndices(instance)
                        for geometry in plant.GetCollisionGeometriesForBody(plant.get_body(body))]
    for geometry in robot_geometries:
        properties = ProximityProperties(inspector.GetProximityProperties(geometry))
        if (not properties.HasProperty("material", "coulomb_friction")
                or properties.GetProperty("material", "coulomb_friction").dynamic_friction() > 0.0):
            properties.UpdateProperty("material", "coulomb_friction", coulomb)
        properties.UpdateProperty("material", "point_contact_stiffness", POINT_CONTACT_STIFFNESS)
        scene_graph.AssignRole(plant.get_source_id(), geometry, properties, RoleAssign.kReplace)
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(GeometrySet(robot_geometries)))
    return instance


@contextlib.contextmanager
def deformable_warning_silenced():
    """Within: Drake does not warn that deformable bodies cannot touch a half space.

    A contact plant has no deformable bodies.

    Yields:
        None, with Drake's log at the error level.
    """
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        drake_log.setLevel(level)


def actuator_order(robot, plant: MultibodyPlant) -> np.ndarray:
    """P with (actuator inputs) = P · (q̇_v-ordered values): the actuators against the joints.

    Args:
        robot: The RobotModel, with its wheel and arm joints.
        plant: The contact plant that holds the robot.

    Every joint has exactly one actuator, with PD gains: `check_contact_actuators` checks that
    when the scenario is resolved, before the plant is built.

    Returns:
        P (actuators × joints), one 1 per column.
    """
    joints = robot.wheel_joints + robot.arm_joints
    actuators = [plant.get_joint_actuator(index) for index in plant.GetJointActuatorIndices()]
    P = np.zeros((len(actuators), len(joints)))
    for column, joint in enumerate(joints):
        (row,) = [row for row, actuator in enumerate(actuators) if actuator.joint().index() == joint.index()]
        P[row, column] = 1.0
    return P


def actuator_torques(robot, actuator_matrix: ArrayLike, plant_context: Context, q: ArrayLike, qdot_v: ArrayLike,
                     qddot_v: ArrayLike, *, external_force: ArrayLike | None = None,
                     drive_wheels: bool = True, contacts: GroundContacts | None = None) -> np.ndarray:
    """The torques that the motion (q, q̇_v, q̈_v) of `robot` needs at its joints.

    Gravity included, less what an `external_force` [τ; f] on the end effector (world frame,
    at its origin) supplies. Each wheel's also drives the robot: r times the ground's
    longitudinal force on it, which the support wrench fixes (both wheels sit on the axle, and
    the casters carry no horizontal force; `stc_drake.planning.ground_forces`).

    Args:
        robot: The RobotModel.
        actuator_matrix: P of `actuator_order`.
        plant_context: Scratch context of the robot's plant (its state is overwritten).
        q: The configuration (m, rad).
        qdot_v: q̇_v (rad/s).
        qddot_v: q̈_v (rad/s²).
        external_force: [τ; f] on the end effector (world frame, at its origin; N·m, N), or None.
        drive_wheels: Add the wheels' share of the ground's longitudinal forces (False: the
            wheels' own inertia alone, as for wheels held still by their PD).
        contacts: The robot's GroundContacts (None makes them), for a caller that asks often.

    Returns:
        The torques (N·m), in the plant's actuator order P of `actuator_order`.
    """
    forces = robot.inverse_dynamics(plant_context, q, qdot_v, qddot_v, external_force=external_force)
    joints = robot.joint_generalized_forces(forces)
    if drive_wheels:
        wrench = robot.trunk_wrench_matrix(q, forces[:, np.newaxis])[:, 0]
        contacts = contacts or GroundContacts.of(robot.polygon, robot.geometry)
        joints[:WHEEL_COUNT] += wheel_drive_torques(contacts, wrench, robot.geometry.wheel_radius)
    return np.asarray(actuator_matrix) @ joints
