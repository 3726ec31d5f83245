"""The base read from the model: wheel radius, half track, axle offset and support polygon.

Everything is in the base body's frame B at the model's nominal pose. The
wheel joints must turn about +y of B (positive rotation drives forward), on
bodies welded to the base. A wheel's radius is the height of its joint axis
above the lowest point of its collision shapes; that point's height is the
ground's. The supports are the shapes of the wheels and of the bodies welded
to the base (casters) whose lowest points lie on the ground, within
GROUND_TOLERANCE; the support polygon is the convex hull of those points,
clockwise from above, starting at the right wheel's contact.
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, Mesh, SceneGraphInspector, Sphere
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RevoluteJoint
from pydrake.systems.framework import Context

from stc_drake.geometry.hull import clockwise_hull

GROUND_TOLERANCE = 1e-3  # m: a shape whose lowest point is this near the ground is a support
AXIS_TOLERANCE = 1e-3  # how far a wheel axis may stray from +y of the base (unit vector components, ≈ rad)
AGREEMENT_TOLERANCE = 1e-6  # m: how closely the two wheels must agree on radius and axle offset
FLAT_TOLERANCE = 1e-5  # m: points of a shape this near its lowest are on the ground together
DISK_POINTS = 16  # points on the bottom circle of an upright cylinder


@dataclass(frozen=True)
class SupportPoint:
    """A point where the robot stands on the ground.

    Attributes:
        geometry: The collision shape's name.
        body: The name of its body.
        point: The point (x, y, z) in the base frame (m).
        on_wheel: Whether it is on a wheel.
    """

    geometry: str
    body: str
    point: tuple
    on_wheel: bool


@dataclass(frozen=True)
class BaseFromModel:
    """The base geometry the model implies (m), and its support polygon.

    Attributes:
        wheel_radius: r (m).
        half_track: b (m).
        axle_offset: d (m).
        ground_height: z of the ground in the base frame (m).
        support_polygon: The polygon's vertices (n × 3, base frame, clockwise).
        support_points: The SupportPoints it is the hull of.
    """

    wheel_radius: float
    half_track: float
    axle_offset: float
    ground_height: float
    support_polygon: list
    support_points: tuple


def wheel_axle(plant: MultibodyPlant, base_body, wheel_joint, context: Context | None = None) -> np.ndarray:
    """The wheel joint's origin in the base frame (m).

    Args:
        plant: The finalized plant.
        base_body: The base body.
        wheel_joint: The wheel's joint.
        context: The plant context to read it at (default: the nominal pose; only welds
            lie between them).

    Returns:
        The origin's position (m), base frame.

    Raises:
        ValueError: Unless it is a revolute joint about +y of the base, on a body welded to it.
    """
    name = wheel_joint.name()
    welded = {body.index() for body in plant.GetBodiesWeldedTo(base_body)}
    if wheel_joint.parent_body().index() not in welded:
        raise ValueError(f"robot.wheel_joints: '{name}' hangs from '{wheel_joint.parent_body().name()}', "
                         f"which is not welded to the base body '{base_body.name()}'")
    if not isinstance(wheel_joint, RevoluteJoint):
        raise ValueError(f"robot.wheel_joints: '{name}' must be a revolute or continuous joint")
    context = context or plant.CreateDefaultContext()
    X_BF = plant.CalcRelativeTransform(context, base_body.body_frame(), wheel_joint.frame_on_parent())
    axis = X_BF.rotation().matrix() @ wheel_joint.revolute_axis()
    if np.max(np.abs(axis - [0.0, 1.0, 0.0])) > AXIS_TOLERANCE:
        raise ValueError(f"robot.wheel_joints: '{name}' turns about {np.round(axis, 6).tolist()} in the base "
                         f"frame; stc-drake needs +y, so that positive rotation drives forward")
    return X_BF.translation()


def read_base(plant: MultibodyPlant, inspector: SceneGraphInspector, base_body, wheel_joints) -> BaseFromModel:
    """The BaseFromModel of a finalized plant whose geometry `inspector` knows.

    Args:
        plant: The finalized plant.
        inspector: The model inspector of its SceneGraph.
        base_body: The base body.
        wheel_joints: The wheel joints, left then right.

    Returns:
        The base geometry and support polygon, at the model's nominal pose.

    Raises:
        ValueError: For a model that does not make a differential drive (the message names the
            robot field at fault).
    """
    context = plant.CreateDefaultContext()
    base_frame = base_body.body_frame()
    axles = [wheel_axle(plant, base_body, joint, context) for joint in wheel_joints]
    wheel_bodies = [joint.child_body() for joint in wheel_joints]
    contacts = []
    for joint, body in zip(wheel_joints, wheel_bodies):
        points = [p for _, p in _shape_lowest_points(plant, inspector, context, base_frame, body)]
        if not points:
            raise ValueError(f"robot.wheel_radius: wheel '{body.name()}' (of '{joint.name()}') has no collision "
                             "shape to read its radius from; give robot.wheel_radius")
        contacts.append(float(np.vstack(points)[:, 2].min()))
    radii = [axle[2] - contact for axle, contact in zip(axles, contacts)]
    _agree("robot.wheel_radius", "radius", radii, wheel_joints)
    _agree("robot.axle_offset", "axle offset x", [axle[0] for axle in axles], wheel_joints)
    if not axles[0][1] > 0 > axles[1][1]:
        raise ValueError(f"robot.wheel_joints: the left wheel ('{wheel_joints[0].name()}') must be at +y and the "
                         f"right one at −y of the base, they are at y = {axles[0][1]:.6g} and {axles[1][1]:.6g} m")
    _agree("robot.half_track", "distance from the base's x axis", [axles[0][1], -axles[1][1]], wheel_joints)
    ground = float(np.mean(contacts))

    supports = []
    carriers = [(body, True) for body in wheel_bodies] + [
        (body, False) for body in plant.GetBodiesWeldedTo(base_body)]
    for body, on_wheel in carriers:
        for geometry, points in _shape_lowest_points(plant, inspector, context, base_frame, body):
            low = float(points[:, 2].min())
            if low < ground - GROUND_TOLERANCE:
                raise ValueError(
                    f"robot.support_polygon: collision shape '{inspector.GetName(geometry)}' of '{body.name()}' "
                    f"reaches {(ground - low) * 1e3:.3g} mm below the wheels' contact with the ground")
            if low <= ground + GROUND_TOLERANCE:
                supports += [SupportPoint(inspector.GetName(geometry), body.name(),
                                          (float(p[0]), float(p[1]), ground), on_wheel)
                             for p in points if p[2] <= ground + GROUND_TOLERANCE]
    hull = clockwise_hull(np.array([s.point[:2] for s in supports]), start=np.array(
        [axles[1][0], axles[1][1]]))
    if len(hull) < 3:
        raise ValueError(f"robot.support_polygon: the model stands on {len(supports)} points "
                         f"({', '.join(s.geometry for s in supports)}) that span no polygon; "
                         "it needs a caster, or give robot.support_polygon")
    return BaseFromModel(
        wheel_radius=float(np.mean(radii)), half_track=float(axles[0][1]), axle_offset=float(axles[0][0]),
        ground_height=ground, support_polygon=[[float(x), float(y), ground] for x, y in hull],
        support_points=tuple(supports))




def _agree(field, what, values, joints):
    if abs(values[0] - values[1]) > AGREEMENT_TOLERANCE:
        raise ValueError(f"{field}: the wheels disagree on their {what}: {values[0]:.6g} m "
                         f"('{joints[0].name()}') and {values[1]:.6g} m ('{joints[1].name()}')")


def _shape_lowest_points(plant, inspector, context, base_frame, body):
    """(geometry, its lowest points in the base frame) for each collision shape of `body`."""
    X_BA = plant.CalcRelativeTransform(context, base_frame, body.body_frame())
    found = []
    for geometry in plant.GetCollisionGeometriesForBody(body):
        if inspector.GetProximityProperties(geometry) is None:
            continue
        X_BG = X_BA @ inspector.GetPoseInFrame(geometry)
        points = lowest_points(inspector.GetShape(geometry), X_BG.rotation().matrix(), X_BG.translation())
        if len(points):
            found.append((geometry, points))
    return found


def lowest_points(shape, R_BG: np.ndarray, p_BG: np.ndarray) -> np.ndarray:
    """The lowest points of a shape posed at (R_BG, p_BG) in frame B.

    One point for a rounded bottom, the corners of a flat one (those within
    FLAT_TOLERANCE of the lowest, so that a pose rounded in the model file changes
    nothing).

    Args:
        shape: A Drake shape.
        R_BG: The rotation matrix of the shape's frame G in B.
        p_BG: The position of G's origin in B (m).

    Returns:
        (k × 3) points in frame B (m); empty for shapes without a bottom.
    """
    down = R_BG.T @ np.array([0.0, 0.0, -1.0])  # −z of B in the shape's frame
    if isinstance(shape, Sphere):
        local = [shape.radius() * down]
    elif isinstance(shape, Ellipsoid):
        axes = np.array([shape.a(), shape.b(), shape.c()])
        local = [axes**2 * down / np.linalg.norm(axes * down)]
    elif isinstance(shape, (Cylinder, Capsule)):
        # Level (a wheel) when its two ends lie within FLAT_TOLERANCE in height: the middle of the
        # contact line; else the lower end. Upright when its bottom disk is as flat: the disk's rim.
        half_length, radius = 0.5 * shape.length(), shape.radius()
        level = abs(down[2]) * half_length < FLAT_TOLERANCE
        axial = 0.0 if level else math.copysign(half_length, down[2])
        radial = np.array([down[0], down[1], 0.0])
        if isinstance(shape, Capsule):
            local = [np.array([0.0, 0.0, axial]) + radius * down]
        elif np.linalg.norm(radial) * radius < FLAT_TOLERANCE:
            angles = np.linspace(0.0, 2.0 * math.pi, DISK_POINTS, endpoint=False)
            local = [np.array([radius * math.cos(a), radius * math.sin(a), axial]) for a in angles]
        else:
            local = [np.array([0.0, 0.0, axial]) + radius * radial / np.linalg.norm(radial)]
    elif isinstance(shape, Box):
        half = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
        local = [half * (2 * np.array(signs) - 1) for signs in np.ndindex(2, 2, 2)]
    elif isinstance(shape, (Mesh, Convex)):
        hull = shape.GetConvexHull()
        local = [hull.vertex(i) for i in range(hull.num_vertices())]
    else:
        return np.zeros((0, 3))
    points = np.array(local) @ R_BG.T + p_BG
    return points[points[:, 2] <= points[:, 2].min() + FLAT_TOLERANCE]
