"""Velocity dampers that keep the robot's geometry away from obstacles.

For a robot geometry and an obstacle at signed distance d < d_i (the influence
distance), the rate at which the command v = q̇_v brings their closest points
together is bounded,

    −ḋ = −n̂ᵀ J_p(q) K(q) v ≤ ξ (d − d_s)/(d_i − d_s),

with n̂ the world unit normal from the obstacle to the robot, J_p the
translational Jacobian of the robot's closest point and d_s the safety
distance. The geometric brake that certifies every command (`rows.zmp`)
moves the robot by v·T_b in all, so with ξ ≤ (d_i − d_s)/T_b the brake after
an admitted command stops short of d_s too: the default ξ is that bound.

An obstacle is any geometry with a proximity role that is not the robot's, except
half-spaces, which are taken for the ground: anchored shapes, and in a world of one's own
(a user's SceneGraph) the shapes of its other bodies too, a table's, a shelf's or another
robot's. The robot's shapes are those of the planner's plant, or, in another plant's
SceneGraph, those whose frames bear the scoped names of its bodies ("stc_robot::base_link").
The
rows have a fixed count, `max_pairs`: the nearest pairs fill them, and the rest
are 0·v ≤ 1, so the programs keep their shape.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import HalfSpace, QueryObject, Role
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from stc_drake.config.planner import ObstacleAvoidanceConfig, damper_gain


@dataclass(frozen=True)
class ClearanceRows:
    """The velocity-damper rows of one configuration: `max_pairs` rows matrix v ≤ bound.

    Attributes:
        matrix: (max_pairs × nv) of the rows matrix v ≤ bound, per unit q̇_v; zero for an unused row.
        bound: (max_pairs,) ξ (d − d_s)/(d_i − d_s) (m/s); 1 for an unused row.
        distances: (max_pairs,) the pairs' signed distances d (m; +inf for an unused row).
        pairs: The pairs' names (robot geometry, obstacle), one per used row, nearest first.
    """

    matrix: np.ndarray
    bound: np.ndarray
    distances: np.ndarray
    pairs: tuple

    def as_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """(matrix, bound): the rows matrix v ≤ bound, as a Linearisation carries them."""
        return self.matrix, self.bound


class Clearance:
    """The damper rows of one robot (a RobotModel) for a fixed number of pairs.

    Args:
        robot: The RobotModel.
        config: The dampers' settings: d_i, d_s, ξ and `max_pairs`.
        braking_time: T_b (s) of the brake, which sets ξ when the configured gain is 0
            (`damper_gain`).

    Attributes:
        gain: ξ (m/s), the approach speed allowed at d_i.
        size: `max_pairs`, the number of rows.
    """

    def __init__(self, robot, config: ObstacleAvoidanceConfig, braking_time: float):
        self.robot = robot
        self.config = config
        self.gain = damper_gain(config, braking_time)
        self.size = config.max_pairs
        self._unused = ClearanceRows(np.zeros((self.size, robot.reduced_velocity_count)), np.ones(self.size),
                                     np.full(self.size, np.inf), ())

    def rows(self, plant_context, K, query: QueryObject, shapes: dict | None = None) -> ClearanceRows:
        """The damper rows for the robot as `plant_context` holds it, its geometry placed as in `query`.

        Args:
            plant_context: The robot's plant context, at the configuration whose velocity map is K.
            K: The velocity map of that configuration (plant velocities per unit q̇_v).
            query: The QueryObject placing the robot's geometry among the obstacles.
            shapes: As in `robot_obstacle_pairs`; None memoises nothing.

        Returns:
            The ClearanceRows of the nearest `max_pairs` pairs within d_i; rows beyond them are
            0·v ≤ 1.

        Raises:
            ValueError: If the distance query has no finite normal or closest point for a pair
                (the shapes touch): the robot has met an obstacle.
        """
        if self.size == 0:
            return self._unused
        found = self.nearest_pairs(query, shapes)
        if not found:
            return self._unused
        plant, world = self.robot.plant, self.robot.plant.world_frame()
        d_i, d_s = self.config.influence_distance, self.config.safety_distance
        matrix = np.zeros((self.size, self.robot.reduced_velocity_count))
        bound = np.ones(self.size)
        distances = np.full(self.size, np.inf)
        by_body = {}
        for row, (distance, body, point_W, normal, names) in enumerate(found):
            if not (np.all(np.isfinite(normal)) and np.all(np.isfinite(point_W))):
                raise ValueError(f"the distance query has no normal between '{names[0]}' and '{names[1]}' "
                                 f"at d = {distance:.3g} m (the shapes touch): the robot has met an obstacle")
            by_body.setdefault(body, []).append((row, point_W, normal))
            distances[row] = distance
            bound[row] = self.gain * (distance - d_s) / (d_i - d_s)
        for body, entries in by_body.items():
            # The closest points where the query has them, fixed in the body where the plant
            # context has it: the two differ where the query's wheels have turned and the
            # context's have not, which the tyres' symmetry leaves the distances blind to.
            points_B = body.EvalPoseInWorld(plant_context).inverse().multiply(
                np.column_stack([point for _, point, _ in entries]))
            J = plant.CalcJacobianTranslationalVelocity(
                plant_context, JacobianWrtVariable.kV, body.body_frame(), points_B, world, world) @ K
            for k, (row, _, normal) in enumerate(entries):
                matrix[row] = -normal @ J[3 * k:3 * k + 3]
        return ClearanceRows(matrix, bound, distances, tuple(names for *_, names in found))

    def nearest_pairs(self, query: QueryObject, shapes: dict | None = None):
        """`robot_obstacle_pairs` within d_i, nearest first, at most max_pairs.

        Args:
            query: The QueryObject placing the robot's geometry among the obstacles.
            shapes: As in `robot_obstacle_pairs`; None memoises nothing.

        Returns:
            The entries of `robot_obstacle_pairs`, sorted by signed distance (m).
        """
        found = robot_obstacle_pairs(query, self.robot.plant, self.config.influence_distance, shapes)
        found.sort(key=lambda entry: entry[0])
        return found[:self.size]


def robot_obstacle_pairs(query: QueryObject, plant, max_distance: float, shapes: dict | None = None) -> list:
    """The pairs of a `plant` shape and an obstacle nearer than `max_distance` (m) in `query`.

    Args:
        query: The QueryObject of a SceneGraph holding the plant's geometry and the obstacles.
        plant: The MultibodyPlant whose bodies carry the robot's shapes.
        max_distance: The largest signed distance of a pair (m).
        shapes: A dict by GeometryId that memoises what the model says of each geometry, which
            never changes (a system keeps one per context: `Scratch`); None memoises nothing.

    Returns:
        [(d, robot body, the robot's closest point (m, world frame), unit normal from obstacle to
        robot (world frame), names)], names being (robot geometry, obstacle).
    """
    shapes = {} if shapes is None else shapes
    inspector = query.inspector()
    found = []
    for pair in signed_distance_pairs(query, plant, max_distance, shapes):
        a = shapes.get(pair.id_A) or shapes.setdefault(pair.id_A, _shape_facts(inspector, plant, pair.id_A))
        b = shapes.get(pair.id_B) or shapes.setdefault(pair.id_B, _shape_facts(inspector, plant, pair.id_B))
        if a.kind == "robot" and b.kind == "obstacle":
            robot_shape, obstacle, shape, point, normal = a, b, pair.id_A, pair.p_ACa, pair.nhat_BA_W
        elif a.kind == "obstacle" and b.kind == "robot":
            robot_shape, obstacle, shape, point, normal = b, a, pair.id_B, pair.p_BCb, -pair.nhat_BA_W
        else:
            continue  # two robot shapes, two obstacles, or the ground
        found.append((pair.distance, robot_shape.body, query.GetPoseInWorld(shape) @ point, normal,
                      (robot_shape.name, obstacle.name)))
    return found


CANDIDATE_PAIRS = "candidate pairs"  # the memo's entry: (the geometry's version, `_candidate_pairs`)


def signed_distance_pairs(query: QueryObject, plant, max_distance: float, shapes: dict) -> list:
    """The SignedDistancePairs of `query` within `max_distance` (m) that may pair a robot shape
    with an obstacle: from one broad-phase query, or, in a world with a half-space (a ground,
    whose distance to a box or a cylinder Drake does not compute), the robot–obstacle pairs one by one.

    Args:
        query: The QueryObject.
        plant: The planner's MultibodyPlant, whose bodies carry the robot's shapes.
        max_distance: The largest signed distance of a pair (m).
        shapes: The memo of `robot_obstacle_pairs`.

    Returns:
        The SignedDistancePairs.
    """
    inspector = query.inspector()
    version, candidates = shapes.get(CANDIDATE_PAIRS, (None, None))
    if version is None or not version.IsSameAs(inspector.geometry_version(), Role.kProximity):
        # Made again where the context's proximity geometry has changed.
        version, candidates = inspector.geometry_version(), _candidate_pairs(inspector, plant, shapes)
        shapes[CANDIDATE_PAIRS] = version, candidates
    if candidates is None:
        return query.ComputeSignedDistancePairwiseClosestPoints(max_distance)
    # The context's collision filters, read each time: changing them changes no geometry version.
    pairs = (query.ComputeSignedDistancePairClosestPoints(shape, obstacle) for shape, obstacle in candidates
             if not inspector.CollisionFiltered(shape, obstacle))
    return [pair for pair in pairs if pair.distance <= max_distance]


def has_ground(inspector) -> bool:
    """Whether a SceneGraph holds a half-space with a proximity role, which is taken for the ground."""
    return any(isinstance(inspector.GetShape(geometry), HalfSpace)
               for geometry in inspector.GetAllGeometryIds(Role.kProximity))


def _candidate_pairs(inspector, plant, shapes):
    """None for a world without a half-space; else every (robot shape, obstacle) of its GeometryIds."""
    if not has_ground(inspector):
        return None
    geometries = inspector.GetAllGeometryIds(Role.kProximity)
    facts = {geometry: shapes.setdefault(geometry, _shape_facts(inspector, plant, geometry)) for geometry in geometries}
    return [(robot_shape, obstacle) for robot_shape in geometries if facts[robot_shape].kind == "robot"
            for obstacle in geometries if facts[obstacle].kind == "obstacle"]


@dataclass(frozen=True)
class _ShapeFacts:
    """kind: "robot" (on a body of the plant), "obstacle" (anchored, not a half-space) or
    "other"; the body and the shape's name."""

    kind: str
    body: object
    name: str


def _shape_facts(inspector, plant, geometry):
    frame = inspector.GetFrameId(geometry)
    name = inspector.GetName(geometry)
    if frame == inspector.world_frame_id():
        kind = "other" if isinstance(inspector.GetShape(geometry), HalfSpace) else "obstacle"  # the ground
        return _ShapeFacts(kind, None, name)
    body = plant.GetBodyFromFrameId(frame) or _body_named(plant, inspector.GetName(frame))
    if body is not None:
        return _ShapeFacts("robot", body, name)
    return _ShapeFacts("other" if isinstance(inspector.GetShape(geometry), HalfSpace) else "obstacle", None, name)


def _body_named(plant, scoped_name: str):
    """The body of `plant` whose scoped name ("instance::body") a frame of another plant bears, or None."""
    instance, _, body = scoped_name.rpartition("::")
    if not instance or not plant.HasModelInstanceNamed(instance):
        return None
    model_instance = plant.GetModelInstanceByName(instance)
    return plant.GetBodyByName(body, model_instance) if plant.HasBodyNamed(body, model_instance) else None


def least_clearance(robot, scene_graph, configurations) -> np.ndarray:
    """The least signed distance (m) between the robot's shapes and any obstacle, per configuration.

    Args:
        robot: The RobotModel.
        scene_graph: The SceneGraph that holds the robot's plant and the obstacles.
        configurations: The configurations q (rows), the trunk level.

    Returns:
        One least signed distance (m) per configuration; +inf where there is no obstacle.
    """
    plant = robot.plant
    poses = MultibodyPositionToGeometryPose(plant)
    poses_context = poses.CreateDefaultContext()
    scene_context = scene_graph.CreateDefaultContext()
    pose_port = scene_graph.get_source_pose_port(plant.get_source_id())
    least = np.full(len(configurations), np.inf)
    for k, q in enumerate(configurations):
        poses.get_input_port().FixValue(poses_context, robot.plant_positions(q))
        pose_port.FixValue(scene_context, poses.get_output_port().Eval(poses_context))
        query = scene_graph.get_query_output_port().Eval(scene_context)
        least[k] = min((entry[0] for entry in robot_obstacle_pairs(query, plant, np.inf)), default=np.inf)
    return least
