"""The robot's footprint: the shadow of its base's collision shapes on the ground, for drawing.

The base is the base body, the bodies welded to it (casters, a fixed torso column) and the
wheels, at the model's nominal pose; the arm is not. The footprint is the convex hull, seen
from above, of points on each shape's surface (a box's corners, rings of a cylinder or
capsule, points spread over a sphere or ellipsoid, a mesh's convex hull) and of the support
polygon's vertices, so that the polygon lies inside it.
"""

import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, Mesh, SceneGraphInspector, Sphere
from pydrake.multibody.plant import MultibodyPlant

from stc_drake.geometry.hull import clockwise_hull

RING_POINTS = 32  # points on each circle of a cylinder or capsule
SPHERE_POINTS = 96  # points spread over a sphere or ellipsoid


def base_footprint(plant: MultibodyPlant, inspector: SceneGraphInspector, base_body, wheel_joints,
                   polygon_vertices) -> np.ndarray:
    """The footprint's outline (module docstring).

    Args:
        plant: The finalized plant.
        inspector: The model inspector of its SceneGraph.
        base_body: The base body.
        wheel_joints: The wheel joints.
        polygon_vertices: The support polygon's vertices (n × 2 or n × 3, base frame, m).

    Returns:
        (k × 2) vertices, clockwise from above (m, base frame x y).
    """
    context = plant.CreateDefaultContext()
    bodies = list(plant.GetBodiesWeldedTo(base_body)) + [joint.child_body() for joint in wheel_joints]
    points = [np.asarray(polygon_vertices, dtype=float)[:, :2]]
    for body in bodies:
        X_BA = plant.CalcRelativeTransform(context, base_body.body_frame(), body.body_frame())
        for geometry in plant.GetCollisionGeometriesForBody(body):
            surface = shape_points(inspector.GetShape(geometry))
            if surface.size:
                X_BG = X_BA @ inspector.GetPoseInFrame(geometry)
                points.append((X_BG.rotation().matrix() @ surface.T).T[:, :2] + X_BG.translation()[:2])
    return clockwise_hull(np.vstack(points))


def shape_points(shape) -> np.ndarray:
    """Points on a Drake shape's surface whose convex hull is (or, for round shapes, nearly is)
    the shape's, in its own frame (m; k × 3; empty for a shape without a bound, a half-space).

    Args:
        shape: A Drake shape.

    Returns:
        The points.
    """
    if isinstance(shape, Box):
        half = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    if isinstance(shape, Sphere):
        return shape.radius() * _unit_sphere()
    if isinstance(shape, Ellipsoid):
        return np.array([shape.a(), shape.b(), shape.c()]) * _unit_sphere()
    if isinstance(shape, Cylinder):
        return np.vstack([_ring(shape.radius(), z) for z in (-0.5 * shape.length(), 0.5 * shape.length())])
    if isinstance(shape, Capsule):
        return np.vstack([shape.radius() * _unit_sphere() + [0.0, 0.0, z]
                          for z in (-0.5 * shape.length(), 0.5 * shape.length())])
    if isinstance(shape, (Convex, Mesh)):
        hull = shape.GetConvexHull()
        return np.array([hull.vertex(i) for i in range(hull.num_vertices())])
    return np.zeros((0, 3))


def _ring(radius, z):
    angles = np.linspace(0.0, 2.0 * np.pi, RING_POINTS, endpoint=False)
    return np.column_stack([radius * np.cos(angles), radius * np.sin(angles), np.full(RING_POINTS, z)])


def _unit_sphere():
    """SPHERE_POINTS unit vectors spread evenly (a Fibonacci lattice), the equator's ring among them."""
    k = np.arange(SPHERE_POINTS) + 0.5
    z = 1.0 - 2.0 * k / SPHERE_POINTS
    angles = np.pi * (1.0 + 5.0 ** 0.5) * k
    lattice = np.column_stack([np.sqrt(1.0 - z * z) * np.cos(angles), np.sqrt(1.0 - z * z) * np.sin(angles), z])
    return np.vstack([lattice, _ring(1.0, 0.0)])
