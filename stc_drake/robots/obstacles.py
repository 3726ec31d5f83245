"""Obstacles: anchored collision geometry in the world, registered through a plant.

The planner keeps its distance to them (`clearance`); Meshcat and the
figures draw them; in contact mode the robot can touch them.
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Box, Cylinder, ProximityProperties, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant

SHAPES = {"box": 3, "sphere": 1, "cylinder": 2}  # shape: the numbers of its size
OBSTACLE_PREFIX = "obstacle_"
OBSTACLE_COLOUR = np.array([0.55, 0.35, 0.25, 0.8])  # RGBA


@dataclass
class ObstacleConfig:
    """One anchored obstacle. shape: box, sphere or cylinder; size: its full lengths
    [x, y, z] (box), [radius] (sphere) or [radius, length] (cylinder, along its z),
    in m; position of its centre (m) and orientation rpy_deg (roll, pitch, yaw in
    degrees), world frame."""

    name: str = ""
    shape: str = "box"
    size: list[float] = field(default_factory=lambda: [0.2, 0.2, 0.2])
    position: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.1])
    rpy_deg: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

    def pose(self) -> RigidTransform:
        """The obstacle's pose in the world."""
        return RigidTransform(RollPitchYaw(np.radians(self.rpy_deg)), np.asarray(self.position, dtype=float))

    def geometry(self):
        """The Drake shape of the obstacle."""
        if self.shape == "box":
            return Box(*self.size)
        if self.shape == "sphere":
            return Sphere(self.size[0])
        return Cylinder(*self.size)


def check_obstacles(obstacles: list[ObstacleConfig]) -> None:
    """Raises ValueError naming the first obstacle entry that is not a shape in the world."""
    names = set()
    for i, obstacle in enumerate(obstacles):
        where = f"obstacles[{i}]"
        if not obstacle.name:
            raise ValueError(f"{where}.name: every obstacle needs a name")
        if obstacle.name in names:
            raise ValueError(f"{where}.name: '{obstacle.name}' names two obstacles")
        names.add(obstacle.name)
        if obstacle.shape not in SHAPES:
            raise ValueError(f"{where}.shape: must be one of {', '.join(SHAPES)}, got '{obstacle.shape}'")
        count = SHAPES[obstacle.shape]
        if len(obstacle.size) != count or not all(np.isfinite(obstacle.size)) or min(obstacle.size) <= 0:
            meaning = {"box": "[x, y, z] lengths", "sphere": "[radius]", "cylinder": "[radius, length]"}
            raise ValueError(f"{where}.size: a {obstacle.shape} needs {count} positive numbers "
                             f"({meaning[obstacle.shape]}, m), got {obstacle.size}")
        for key, value in (("position", obstacle.position), ("rpy_deg", obstacle.rpy_deg)):
            if len(value) != 3 or not all(np.isfinite(value)):
                raise ValueError(f"{where}.{key}: needs 3 finite numbers, got {value}")


def add_obstacles(plant: MultibodyPlant, obstacles: list[ObstacleConfig],
                  proximity: ProximityProperties | None = None) -> None:
    """Registers each obstacle as anchored collision and visual geometry of `plant`'s world
    body, named `obstacle_<name>` (the plant not yet finalized, its SceneGraph registered).
    `proximity`: the contact properties of their collision geometry."""
    check_obstacles(obstacles)
    world = plant.world_body()
    for obstacle in obstacles:
        name = OBSTACLE_PREFIX + obstacle.name
        plant.RegisterCollisionGeometry(world, obstacle.pose(), obstacle.geometry(), name,
                                        ProximityProperties(proximity) if proximity else ProximityProperties())
        plant.RegisterVisualGeometry(world, obstacle.pose(), obstacle.geometry(), name, OBSTACLE_COLOUR)


def footprint(obstacle: ObstacleConfig, samples: int = 48) -> np.ndarray:
    """(k, 2) outline (m, world x y) of the obstacle's shadow on the ground, for drawing."""
    X = obstacle.pose()
    if obstacle.shape == "sphere":
        angles = np.linspace(0.0, 2.0 * np.pi, samples)
        return X.translation()[:2] + obstacle.size[0] * np.column_stack([np.cos(angles), np.sin(angles)])
    if obstacle.shape == "box":
        half = 0.5 * np.asarray(obstacle.size)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    else:
        radius, length = obstacle.size
        angles = np.linspace(0.0, 2.0 * np.pi, samples, endpoint=False)
        ring = np.column_stack([radius * np.cos(angles), radius * np.sin(angles)])
        corners = np.vstack([np.column_stack([ring, np.full(samples, z)]) for z in (-0.5 * length, 0.5 * length)])
    points = (X @ corners.T).T[:, :2]
    return _convex_hull(points)


def _convex_hull(points):
    """The closed convex hull (monotone chain) of 2-D points."""
    pts = sorted(map(tuple, np.round(points, 12)))

    def turn(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def half(sequence):
        hull = []
        for p in sequence:
            while len(hull) >= 2 and turn(hull[-2], hull[-1], p) <= 0:
                hull.pop()
            hull.append(p)
        return hull[:-1]

    hull = half(pts) + half(reversed(pts))
    return np.array(hull + hull[:1])
