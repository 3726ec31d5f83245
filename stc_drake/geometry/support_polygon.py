"""The stability twist of a support wrench about the edges of a support polygon.

Everything here is expressed in the trunk frame (the paper's O_t). A support
wrench is a force f (N) and a moment τ (N·m) about the trunk origin: what the
ground must supply to the robot (paper eq. 5). The polygon's vertices run
clockwise seen from above, so that u_i = ê_i · (τ − p_i × f) ≤ 0 for every edge
exactly when the zero-moment point (ZMP) lies inside the polygon.
"""

import numpy as np
from numpy.typing import ArrayLike

from stc_drake.geometry.arrays import checked_number, checked_vector

PLANE_TOLERANCE = 1e-9  # m, how far the vertices may stray from one horizontal plane


class SupportPolygon:
    """A convex support polygon in the trunk frame, vertices clockwise from above.

    Args:
        vertices: An (n, 3) array-like in metres, n ≥ 3, all at one height.

    Raises:
        ValueError: If there are fewer than 3 vertices or they are not 3 coordinates each, a
            coordinate is not finite, the vertices are not at one height (within PLANE_TOLERANCE),
            they run counter-clockwise seen from above, or the polygon is not strictly convex
            and non-degenerate (no three vertices in a line).
    """

    def __init__(self, vertices: ArrayLike):
        points = np.array(vertices, dtype=float)
        if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] < 3:
            raise ValueError(
                f"support polygon needs at least 3 vertices of 3 coordinates, got shape {points.shape}")
        if not np.all(np.isfinite(points)):
            raise ValueError("support polygon vertices must be finite")
        if np.ptp(points[:, 2]) > PLANE_TOLERANCE:
            raise ValueError(
                f"support polygon vertices must share one height, got z = {points[:, 2].tolist()}")
        edges = np.roll(points, -1, axis=0) - points
        turns = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
        scale = np.max(np.linalg.norm(edges, axis=1)) ** 2
        if np.all(turns > 1e-12 * scale):
            raise ValueError("support polygon vertices run counter-clockwise seen from above; "
                             "list them clockwise")
        if not np.all(turns < -1e-12 * scale):
            raise ValueError("support polygon must be strictly convex and non-degenerate "
                             "(vertices clockwise seen from above, no three in a line)")
        self._vertices = points
        self._vertices.setflags(write=False)
        self._unit_edges = edges / np.linalg.norm(edges, axis=1, keepdims=True)
        self._unit_edges.setflags(write=False)
        # Row i of the twist matrix is ξ_iᵀ acting on [f; τ] (paper: [−(ê_i × p_i)ᵀ, ê_iᵀ]).
        self._twist_matrix = np.hstack([-np.cross(self._unit_edges, points), self._unit_edges])
        self._twist_matrix.setflags(write=False)
        # Each edge's inward normal (the interior lies to the right of a clockwise edge) and
        # its line's offset along it: a point's distance from edge i is n_i·p − c_i.
        self._inward_normals = np.column_stack([self._unit_edges[:, 1], -self._unit_edges[:, 0]])
        self._edge_offsets = np.sum(self._inward_normals * points[:, :2], axis=1)

    @property
    def vertices(self):
        """(n, 3) vertices in the trunk frame (m)."""
        return self._vertices

    @property
    def vertex_count(self):
        """The number n of vertices (and of edges)."""
        return self._vertices.shape[0]

    @property
    def height(self):
        """z of the polygon's plane in the trunk frame (m); the ground lies there."""
        return float(self._vertices[0, 2])

    @property
    def unit_edges(self):
        """(n, 3) unit vectors ê_i along e_i = p_{i+1} − p_i."""
        return self._unit_edges

    @property
    def twist_matrix(self):
        """(n, 6) matrix Ξ with u = Ξ [f; τ]."""
        return self._twist_matrix

    def edge_distances(self, point_xy: ArrayLike) -> np.ndarray:
        """Signed distance (m) of a ground point from each edge's line, positive inside.

        Args:
            point_xy: (x, y) of the point in the trunk frame (m); further entries are ignored.

        Returns:
            (n,) distances, one per edge.

        Raises:
            ValueError: If `point_xy` has fewer than 2 entries, or an entry that is NaN or ±inf.
        """
        point = checked_vector(point_xy, 2, "SupportPolygon.edge_distances: point_xy",
                               "(x, y) of a ground point in m, trunk frame", at_least=True)
        return self._distances(point)

    def _distances(self, point_xy):
        """`edge_distances` of a float array of at least 2 entries, unchecked."""
        return self._inward_normals @ point_xy[:2] - self._edge_offsets

    def margin(self, point_xy: ArrayLike) -> float:
        """Signed distance (m) from a ground point to the nearest edge line, positive inside.

        Args:
            point_xy: (x, y) of the point in the trunk frame (m); further entries are ignored.

        Returns:
            The least of `edge_distances` (m).

        Raises:
            ValueError: As `edge_distances`.
        """
        return float(self.edge_distances(point_xy).min())

    def chebyshev_centre(self) -> np.ndarray:
        """The ground point farthest from all edges (the incentre for a triangle).

        Returns:
            (x, y) in the trunk frame (m).

        Raises:
            RuntimeError: If the linear program that finds it (more than three vertices) fails.
        """
        if self.vertex_count == 3:
            a = self._vertices[:, :2]
            opposite = np.linalg.norm(np.roll(a, -1, axis=0) - np.roll(a, 1, axis=0), axis=1)
            return opposite @ a / opposite.sum()
        return _largest_inscribed_circle_centre(self)


def stability_twists(polygon: SupportPolygon, force: ArrayLike, moment: ArrayLike) -> np.ndarray:
    """u_i = ê_i · (τ − p_i × f) (N·m) for the support wrench (f, τ) about the trunk origin.

    Args:
        polygon: The support polygon.
        force: f (N), trunk frame.
        moment: τ (N·m) about the trunk origin, trunk frame.

    Returns:
        (n,) stability twists u, one per edge (N·m); all ≤ 0 when the ZMP lies inside.

    Raises:
        ValueError: If `force` or `moment` is not 3 finite numbers.
    """
    force, moment = _checked_wrench("stability_twists", force, moment)
    return _twists(polygon, force, moment)


def zero_moment_point(force: ArrayLike, moment: ArrayLike, plane_height: float) -> np.ndarray:
    """(x, y) where the support wrench has no moment about horizontal axes (m).

    The point lies in the plane z = plane_height of the trunk frame. It exists
    only while the ground pushes up (f_z > 0).

    Args:
        force: f (N), trunk frame.
        moment: τ (N·m) about the trunk origin, trunk frame.
        plane_height: z of the ground plane in the trunk frame (m).

    Returns:
        (x, y) of the ZMP in the trunk frame (m).

    Raises:
        ValueError: If f_z is not positive, `force` or `moment` is not 3 finite numbers, or
            `plane_height` is not finite.
    """
    force, moment = _checked_wrench("zero_moment_point", force, moment)
    plane_height = checked_number(plane_height, "zero_moment_point: plane_height",
                                  "z of the ground plane in m, trunk frame")
    return _zero_moment_point(force, moment, plane_height)


def wrench_stability(polygon: SupportPolygon, force: np.ndarray, moment: np.ndarray) -> tuple:
    """The stability twists, ZMP and margin of a support wrench (f, τ) that the caller computed:
    `stability_twists`, `zero_moment_point` in the polygon's plane and `SupportPolygon.margin`,
    without checking the arrays (what the ZMP monitor reads every period, from the plant).

    Args:
        polygon: The support polygon.
        force: f (N), trunk frame: 3 finite floats.
        moment: τ (N·m) about the trunk origin, trunk frame: 3 finite floats.

    Returns:
        (u (N·m, one per edge), the ZMP's (x, y) (m), its margin (m, positive inside)).

    Raises:
        ValueError: If f_z is not positive.
    """
    zmp = _zero_moment_point(force, moment, polygon.height)
    return _twists(polygon, force, moment), zmp, float(polygon._distances(zmp).min())


def _twists(polygon, force, moment):
    return polygon.twist_matrix @ np.concatenate([force, moment])


def _zero_moment_point(force, moment, plane_height):
    fz = force[2]
    if not fz > 0:
        raise ValueError(
            f"the support force f_z = {fz:.6g} N is not positive: the robot is not pressed "
            "onto the ground and has no zero-moment point")
    return np.array([
        (plane_height * force[0] - moment[1]) / fz,
        (plane_height * force[1] + moment[0]) / fz,
    ])


def _checked_wrench(what, force, moment):
    """(force, moment) of a support wrench as float vectors of 3, checked (`arrays.checked_vector`)."""
    return (checked_vector(force, 3, f"{what}: force", "the support force f in N, trunk frame"),
            checked_vector(moment, 3, f"{what}: moment", "the support moment τ in N·m about the trunk origin, "
                           "trunk frame"))


PAPER_VERTEX_COUNT = 3  # the paper's triangle, for which the normalised variance is its ūᵀAū


def variance_matrix(edge_count: int) -> np.ndarray:
    """A of paper eq. 13: ūᵀ A ū = n · Σ (u_i − mean u)² = n² · variance of u.

    Args:
        edge_count: n, the number of edges.

    Returns:
        A = n I − 1 1ᵀ, n × n.
    """
    return edge_count * np.eye(edge_count) - np.ones((edge_count, edge_count))


def normalised_variance_matrix(edge_count: int) -> np.ndarray:
    """(3/n)² A: ūᵀ(·)ū = 9 · variance of u for any n, the paper's ūᵀAū for its triangle.

    The variance itself does not grow with the number of edges, so a weight on
    it means the same for a triangle and for a 64-gon.

    Args:
        edge_count: n, the number of edges.

    Returns:
        (3/n)² A, n × n.
    """
    return (PAPER_VERTEX_COUNT / edge_count) ** 2 * variance_matrix(edge_count)


def _largest_inscribed_circle_centre(polygon):
    """Chebyshev centre of a convex polygon by a small linear program."""
    from pydrake.solvers import MathematicalProgram, Solve

    prog = MathematicalProgram()
    centre = prog.NewContinuousVariables(2, "centre")
    radius = prog.NewContinuousVariables(1, "radius")[0]
    e = polygon.unit_edges
    p = polygon.vertices
    for i in range(polygon.vertex_count):
        # distance to edge i ≥ radius
        prog.AddLinearConstraint(
            e[i, 1] * (centre[0] - p[i, 0]) - e[i, 0] * (centre[1] - p[i, 1]) >= radius)
    prog.AddLinearCost(-radius)
    result = Solve(prog)
    if not result.is_success():
        raise RuntimeError("could not find the centre of the support polygon")
    return result.GetSolution(centre)
