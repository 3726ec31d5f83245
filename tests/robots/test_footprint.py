"""The base's footprint, for the figures: its collision shapes seen from above."""

import numpy as np
import pytest
from pydrake.geometry import Mesh, SceneGraph

from stc_drake.config.loading import load_scenario
from stc_drake.geometry.hull import clockwise_hull
from stc_drake.robots.model_files import load_robot

# The reference robot's URDF: the trunk box (0.30 × 0.20 m, centred 35 mm behind the trunk
# origin) and the two tyres, spheres of 50 mm on the axle 0.12 m either side at x = 0.07 m.
TRUNK = [[0.115, -0.10], [-0.185, -0.10], [-0.185, 0.10], [0.115, 0.10]]
TYRES = [(0.07, 0.12), (0.07, -0.12)]
TYRE_RADIUS = 0.05


def _area(outline):
    x, y = np.asarray(outline).T
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _inside(outline, points, tolerance=1e-9):
    """Whether every point lies inside the clockwise outline (within `tolerance`, m)."""
    outline = np.asarray(outline)
    edges = np.roll(outline, -1, axis=0) - outline
    for point in np.atleast_2d(points):
        offsets = point - outline
        if np.any(edges[:, 0] * offsets[:, 1] - edges[:, 1] * offsets[:, 0] > tolerance * np.hypot(*edges.T)):
            return False
    return True


def test_the_reference_robot_s_footprint_is_its_trunk_and_tyres_seen_from_above():
    robot = load_robot(load_scenario("paper_sim1"))
    outline = robot.footprint
    for corner in TRUNK[1:3]:  # the rear corners; the front ones lie within the tyres' discs
        assert np.min(np.linalg.norm(outline - corner, axis=1)) < 1e-12
    assert np.max(outline[:, 1]) == pytest.approx(0.17, abs=1e-12)
    assert np.min(outline[:, 1]) == pytest.approx(-0.17, abs=1e-12)
    assert np.max(outline[:, 0]) == pytest.approx(0.12, abs=1e-12)  # a tyre's front, ahead of the trunk
    # Against the exact shadow, the hull of the box and the tyres' discs drawn finely: inside it,
    # and within 1 % of its area.
    angles = np.linspace(0.0, 2.0 * np.pi, 2000, endpoint=False)
    discs = [np.column_stack([x + TYRE_RADIUS * np.cos(angles), y + TYRE_RADIUS * np.sin(angles)]) for x, y in TYRES]
    exact = clockwise_hull(np.vstack([TRUNK, *discs]))
    assert _inside(exact, outline, tolerance=1e-7)  # m: the 2000-gon's chords sag 6e-8 inside the circle
    assert _area(outline) == pytest.approx(_area(exact), rel=0.01)
    assert _inside(outline, robot.polygon.vertices[:, :2])


@pytest.mark.slow
def test_tiago_s_footprint_is_its_base_mesh_seen_from_above():
    """Against the vertices of the base's collision mesh read from its file: the footprint holds
    their shadow, and is no more than the casters, wheels and antennas beyond it."""
    scene_graph = SceneGraph()
    robot = load_robot(load_scenario("tiago_reach"), scene_graph)
    inspector = scene_graph.model_inspector()
    plant = robot.plant
    ((body, mesh_id),) = [(body, g) for body in plant.GetBodiesWeldedTo(robot.base_body)
                          for g in plant.GetCollisionGeometriesForBody(body) if isinstance(inspector.GetShape(g), Mesh)]
    mesh = inspector.GetShape(mesh_id)
    with open(mesh.source().path(), encoding="utf-8") as obj:
        vertices = np.array([[float(x) for x in line.split()[1:4]] for line in obj if line.startswith("v ")])
    X_BG = plant.CalcRelativeTransform(plant.CreateDefaultContext(), robot.base_body.body_frame(),
                                       body.body_frame()) @ inspector.GetPoseInFrame(mesh_id)
    shadow = clockwise_hull((X_BG.rotation().matrix() @ (mesh.scale3() * vertices).T).T[:, :2]
                            + X_BG.translation()[:2])
    outline = robot.footprint
    assert _inside(outline, shadow)
    assert _inside(outline, robot.polygon.vertices[:, :2])
    assert _area(outline) == pytest.approx(_area(shadow), rel=0.05)
    assert _area(outline) > 2 * 0.30 * 0.20  # far larger than the reference trunk's 0.30 × 0.20 m
