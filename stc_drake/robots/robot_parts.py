"""A robot's parts found in its plant and checked, once: `find_robot_parts`.

The base body, the wheel and arm joints and the end-effector frame are looked up
by the names of a RobotDescription; the base geometry and the support polygon
are read from the model's shapes where the description leaves them out, and
checked against the model where it gives them; every moving joint must be
planned or held, and every planned joint needs finite limits. Each failure is
one ValueError naming the robot field at fault. `RobotModel` is built on the
RobotParts and holds the dynamics.
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import SceneGraphInspector
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, FrameIndex, PrismaticJoint, RevoluteJoint

from stc_drake.config.checks import check_actuator_gains
from stc_drake.config.robot import RobotDescription
from stc_drake.geometry.differential_drive import WHEEL_COUNT, DifferentialDriveGeometry
from stc_drake.geometry.support_polygon import SupportPolygon
from stc_drake.robots.base_from_model import BaseFromModel, read_base, wheel_axle
from stc_drake.robots.footprint import base_footprint

PLURALS = {"joint": "joints", "body": "bodies", "frame": "frames"}
GEOMETRY_TOLERANCE = 1e-6  # m, agreement between the model's wheels and the base geometry given
GROUND_HEIGHT_TOLERANCE = 1e-6  # m, agreement between a given support polygon's plane and the wheels' ground


@dataclass(frozen=True)
class RobotParts:
    """A robot's parts in its plant, found and checked.

    Attributes:
        plant: the finalized plant.
        base_body: the model's free body.
        wheel_joints: the left and the right wheel joint.
        arm_joints: the planned revolute and prismatic joints.
        end_effector_frame: the end-effector frame.
        from_model: the base as the model's shapes give it (a BaseFromModel), or None where
            it was not read.
        description: the RobotDescription with the base geometry and polygon filled in.
        geometry: the DifferentialDriveGeometry (m).
        polygon: the SupportPolygon in the base body's frame (m).
        footprint: the outline of the base seen from above (k × 2, clockwise, base frame, m):
            its collision shapes' shadow and the polygon (`footprint.base_footprint`), or the
            polygon alone without an inspector.
    """

    plant: MultibodyPlant
    base_body: object
    wheel_joints: tuple
    arm_joints: tuple
    end_effector_frame: object
    from_model: BaseFromModel | None
    description: RobotDescription
    geometry: DifferentialDriveGeometry
    polygon: SupportPolygon
    footprint: np.ndarray


def find_robot_parts(plant: MultibodyPlant, description: RobotDescription | None = None,
                     inspector: SceneGraphInspector | None = None) -> RobotParts:
    """The RobotParts of `description` in `plant`, every check made.

    Args:
        plant: the finalized plant holding the robot.
        description: where the robot's pieces are in the plant (default: the reference robot's).
        inspector: a SceneGraph's model inspector, to read the base geometry and the polygon
            from the model's shapes; without it, `description` must give them.

    Returns:
        The RobotParts.

    Raises:
        ValueError: the plant is not finalized, or it and `description` do not make a robot
            the planner can drive; the message names the robot field at fault.
    """
    description = description or RobotDescription()
    if not plant.is_finalized():
        raise ValueError("the MultibodyPlant must be finalized before building a RobotModel")
    base_body = _find(plant, "base_body", "body", description.base_body)
    if not base_body.is_floating_base_body() or not base_body.has_quaternion_dofs():
        raise ValueError(
            f"robot.base_body: '{description.base_body}' must be a free body of the plant "
            "(no joint to the world), so that the support wrench can be computed")
    if len(description.wheel_joints) != WHEEL_COUNT:
        raise ValueError("robot.wheel_joints: must name the left and the right wheel joint, "
                         f"got {description.wheel_joints}")
    if not description.arm_joints:
        raise ValueError("robot.arm_joints: must name at least one joint")
    wheel_joints = tuple(_one_dof_joint(plant, "wheel_joints", name) for name in description.wheel_joints)
    arm_joints = tuple(_one_dof_joint(plant, "arm_joints", name) for name in description.arm_joints)
    end_effector_frame = _find(plant, "end_effector_frame", "frame", description.end_effector_frame)
    from_model = _read_base(plant, inspector, description, base_body, wheel_joints)
    description = _resolved(description, from_model, base_body)
    try:
        geometry = DifferentialDriveGeometry(description.wheel_radius, description.half_track, description.axle_offset)
    except ValueError as error:
        raise ValueError(f"robot.{error}") from None
    polygon = _polygon(description.support_polygon)
    footprint = (polygon.vertices[:, :2] if inspector is None else
                 base_footprint(plant, inspector, base_body, wheel_joints, polygon.vertices))
    parts = RobotParts(plant=plant, base_body=base_body, wheel_joints=wheel_joints, arm_joints=arm_joints,
                       end_effector_frame=end_effector_frame, from_model=from_model, description=description,
                       geometry=geometry, polygon=polygon, footprint=footprint)
    _check_wheel_placement(parts)
    _check_planned_joints(parts)
    _check_limits(parts)
    check_actuator_gains(description.actuator_gains, [j.name() for j in wheel_joints + arm_joints])
    return parts


def joint_limits(joints, lower_name: str, upper_name: str) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of one kind of limit of one-degree-of-freedom `joints`, e.g.
    ("velocity_lower_limits", "velocity_upper_limits")."""
    lower = np.array([getattr(j, lower_name)()[0] for j in joints])
    upper = np.array([getattr(j, upper_name)()[0] for j in joints])
    return lower, upper


def acceleration_limits(joints, description: RobotDescription) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) q̈ of `joints` (rad/s², m/s² for a prismatic joint): the model's, or
    description.acceleration_limits where it names the joint."""
    lower, upper = joint_limits(joints, "acceleration_lower_limits", "acceleration_upper_limits")
    for i, joint in enumerate(joints):
        if joint.name() in description.acceleration_limits:
            bound = description.acceleration_limits[joint.name()]
            lower[i], upper[i] = -bound, bound
    return lower, upper


def effort_limits(plant: MultibodyPlant, joints, description: RobotDescription) -> np.ndarray:
    """The torque limit of each of `joints` (N·m, N for a prismatic joint): its actuator's
    effort limit in the model, or description.effort_limits where it names the joint; inf for a
    joint with neither (no actuator, or one without a limit)."""
    actuated = {}
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        actuated[actuator.joint().name()] = actuator.effort_limit()
    return np.array([description.effort_limits.get(joint.name(), actuated.get(joint.name(), math.inf))
                     for joint in joints], dtype=float)


def _find(plant, field, kind, name):
    if kind == "joint":  # a held joint's index is gone, its weld has a new one
        lookup, items = plant.GetJointByName, [plant.get_joint(i) for i in plant.GetJointIndices()]
    elif kind == "body":
        lookup, items = plant.GetBodyByName, [plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies())]
    else:
        lookup, items = plant.GetFrameByName, [plant.get_frame(FrameIndex(i)) for i in range(plant.num_frames())]
    names = [item.name() for item in items]
    if name not in names:
        raise ValueError(f"robot.{field}: the model has no {kind} named '{name}'; "
                         f"its {PLURALS[kind]} are {', '.join(sorted(set(names)))}")
    return lookup(name)


def _one_dof_joint(plant, field, name):
    joint = _find(plant, field, "joint", name)
    if joint.num_velocities() != 1:
        raise ValueError(f"robot.{field}: joint '{name}' must have one degree of freedom, "
                         f"it has {joint.num_velocities()}")
    return joint


def _check_limits(parts):
    """Every wheel and arm joint needs finite velocity and acceleration limits around 0."""
    joints = parts.wheel_joints + parts.arm_joints
    names = {joint.name() for joint in joints}
    for name, bound in parts.description.acceleration_limits.items():
        if name not in names:
            raise ValueError(f"robot.acceleration_limits.{name}: not a wheel or arm joint of the robot "
                             f"({', '.join(sorted(names))})")
        if not (math.isfinite(bound) and bound > 0):
            raise ValueError(f"robot.acceleration_limits.{name}: must be positive and finite, got {bound}")
    for name, bound in parts.description.effort_limits.items():
        if name not in names:
            raise ValueError(f"robot.effort_limits.{name}: not a wheel or arm joint of the robot "
                             f"({', '.join(sorted(names))})")
        if not (math.isfinite(bound) and bound > 0):
            raise ValueError(f"robot.effort_limits.{name}: must be positive and finite (N·m, N for a "
                             f"prismatic joint), got {bound}")
    accelerations = acceleration_limits(joints, parts.description)
    for joint in joints:
        low, high = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
        if not low <= high:
            raise ValueError(f"joint '{joint.name()}' of the model: position lower limit {low:.6g} "
                             f"is above the upper limit {high:.6g}")
    velocities = joint_limits(joints, "velocity_lower_limits", "velocity_upper_limits")
    for kind, (lower, upper) in (("velocity", velocities), ("acceleration", accelerations)):
        bad = [(joint.name(), low, high) for joint, low, high in zip(joints, lower, upper)
               if not (np.isfinite(low) and np.isfinite(high) and low < 0 < high)]
        if not bad:
            continue
        where = ("<limit velocity>" if kind == "velocity" else
                 "drake:acceleration in the model file, or robot.acceleration_limits."
                 + ("/".join(name for name, _, _ in bad) if len(bad) > 1 else bad[0][0]))
        which = (f"joint '{bad[0][0]}'" if len(bad) == 1 else
                 "joints " + ", ".join(f"'{name}'" for name, _, _ in bad))
        got = ", ".join(f"[{low:.6g}, {high:.6g}]" for _, low, high in bad)
        raise ValueError(f"{which} of the model: {kind} limits must be finite with lower < 0 < upper, "
                         f"got {got} (set {where})")


def _check_planned_joints(parts):
    """Every moving joint of the robot is a wheel, an arm joint or held, and each has one role."""
    planned = [joint.name() for joint in parts.wheel_joints + parts.arm_joints]
    twice = sorted({name for name in planned if planned.count(name) > 1})
    if twice:
        raise ValueError(f"robot.arm_joints, robot.wheel_joints: {', '.join(twice)} named twice")
    for index in parts.plant.GetJointIndices(parts.base_body.model_instance()):
        joint = parts.plant.get_joint(index)
        if joint.num_velocities() == 0 or joint.child_body().index() == parts.base_body.index():
            continue
        if joint.name() not in planned:
            raise ValueError(
                f"robot.held_joints: joint '{joint.name()}' of the model moves but is neither a wheel nor an "
                "arm joint; plan it in robot.arm_joints or hold it (robot.held_joints: {name: position})")
        if not isinstance(joint, (RevoluteJoint, PrismaticJoint)):
            raise ValueError(f"robot.arm_joints: '{joint.name()}' is a {joint.type_name()} joint; "
                             "the planner moves revolute and prismatic joints")


def _read_base(plant, inspector, description, base_body, wheel_joints):
    """The BaseFromModel, or None without an inspector, or when the model cannot give it
    (a wheel or caster without a collision shape) but `description` gives it all."""
    if inspector is None:
        return None
    try:
        return read_base(plant, inspector, base_body, list(wheel_joints))
    except ValueError:
        given = (description.wheel_radius, description.half_track, description.axle_offset)
        if None in given or not description.support_polygon:
            raise
        return None


def _resolved(description, derived, base_body):
    """`description` with the base geometry and polygon the model gives filled in, and
    what it gives itself checked against the model's."""
    values = {}
    for name in ("wheel_radius", "half_track", "axle_offset"):
        given = getattr(description, name)
        if given is None and derived is None:
            raise ValueError(f"robot.{name}: not given, and the plant has no SceneGraph to read it from "
                             "(give it, or pass the SceneGraph's model inspector)")
        if given is not None and derived is not None and abs(given - getattr(derived, name)) > GEOMETRY_TOLERANCE:
            raise ValueError(f"robot.{name}: {given:.6g} m, but the model's wheels give "
                             f"{getattr(derived, name):.6g} m (leave it out to take the model's)")
        values[name] = getattr(derived, name) if given is None else float(given)
    polygon = description.support_polygon
    if not polygon:
        if derived is None:
            raise ValueError("robot.support_polygon: not given, and the plant has no SceneGraph to read it "
                             "from (give it, or pass the SceneGraph's model inspector)")
        polygon = derived.support_polygon
    elif derived is not None and abs(_polygon(polygon).height - derived.ground_height) > GROUND_HEIGHT_TOLERANCE:
        raise ValueError(f"robot.support_polygon: its plane is at z = {_polygon(polygon).height:.6g} m in "
                         f"'{base_body.name()}', but the wheels touch the ground at "
                         f"z = {derived.ground_height:.6g} m")
    return dataclasses.replace(description, support_polygon=[list(map(float, v)) for v in polygon], **values)


def _check_wheel_placement(parts):
    """Without the model read, the wheel joints must sit where the given geometry puts them
    (read, the geometry given was checked against the model's in `_resolved`)."""
    if parts.from_model is not None:
        return
    body, geometry = parts.base_body, parts.geometry
    expected = {0: geometry.half_track, 1: -geometry.half_track}
    for index, joint in enumerate(parts.wheel_joints):
        x, y = wheel_axle(parts.plant, body, joint)[:2]
        if (abs(x - geometry.axle_offset) > GEOMETRY_TOLERANCE
                or abs(y - expected[index]) > GEOMETRY_TOLERANCE):
            raise ValueError(
                f"robot.half_track, robot.axle_offset: wheel joint '{joint.name()}' sits at "
                f"x = {x:.6g}, y = {y:.6g} m in "
                f"'{body.name()}', but the base geometry puts it at "
                f"x = {geometry.axle_offset:.6g}, y = {expected[index]:.6g} m "
                "(axle_offset, ±half_track; the left wheel first)")


def _polygon(vertices):
    """The SupportPolygon of robot.support_polygon's vertices; its error names the field."""
    try:
        return SupportPolygon(vertices)
    except ValueError as error:
        raise ValueError(f"robot.support_polygon: {error}") from None
