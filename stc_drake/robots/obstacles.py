"""Obstacles: anchored collision geometry in the world, registered through a plant.

The planner keeps its distance to them (`clearance`); Meshcat and the
figures draw them; in contact mode the robot can touch them.
"""

import numpy as np
from pydrake.geometry import Box, Cylinder, ProximityProperties, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant

from stc_drake.config.robot import ObstacleConfig
from stc_drake.geometry.hull import clockwise_hull

OBSTACLE_PREFIX = "obstacle_"
OBSTACLE_COLOUR = np.array([0.55, 0.35, 0.25, 0.8])  # RGBA


def obstacle_pose(obstacle: ObstacleConfig) -> RigidTransform:
    """The obstacle's pose in the world.

    Args:
        obstacle: The obstacle.

    Returns:
        The pose of its centre, from `position` (m) and `rpy_deg` (degrees).
    """
    return RigidTransform(RollPitchYaw(np.radians(obstacle.rpy_deg)), np.asarray(obstacle.position, dtype=float))


def obstacle_shape(obstacle: ObstacleConfig):
    """The Drake shape of the obstacle.

    Args:
        obstacle: The obstacle; its shape is taken as checked (box, sphere, else cylinder).

    Returns:
        A Box, Sphere or Cylinder of its size (m).
    """
    if obstacle.shape == "box":
        return Box(*obstacle.size)
    if obstacle.shape == "sphere":
        return Sphere(obstacle.size[0])
    return Cylinder(*obstacle.size)


def add_obstacles(plant: MultibodyPlant, obstacles: list[ObstacleConfig],
                  proximity: ProximityProperties | None = None) -> None:
    """Registers each obstacle as anchored collision and visual geometry of `plant`'s world body.

    Each is named `obstacle_<name>`.

    Args:
        plant: The plant, not yet finalized, its SceneGraph registered.
        obstacles: The obstacles.
        proximity: The contact properties of their collision geometry (default: empty ones).
    """
    world = plant.world_body()
    for obstacle in obstacles:
        name = OBSTACLE_PREFIX + obstacle.name
        plant.RegisterCollisionGeometry(world, obstacle_pose(obstacle), obstacle_shape(obstacle), name,
                                        ProximityProperties(proximity) if proximity else ProximityProperties())
        plant.RegisterVisualGeometry(world, obstacle_pose(obstacle), obstacle_shape(obstacle), name, OBSTACLE_COLOUR)


def footprint(obstacle: ObstacleConfig, samples: int = 48) -> np.ndarray:
    """The outline of the obstacle's shadow on the ground, for drawing.

    Args:
        obstacle: The obstacle.
        samples: Points on each circle of a sphere or cylinder.

    Returns:
        (k, 2) outline (m, world x y), closed (its last point is its first).
    """
    X = obstacle_pose(obstacle)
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
    hull = clockwise_hull(points)
    return np.vstack([hull, hull[:1]])

