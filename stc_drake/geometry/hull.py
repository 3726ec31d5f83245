"""The convex hull of points in the ground plane."""

import numpy as np

COLLINEAR_TOLERANCE = 1e-12  # a hull vertex turning less than this (relative to the hull's size²) is dropped


def clockwise_hull(points: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """The vertices of the convex hull of 2-D points, clockwise seen from above (z up).

    No three are in a line; a hull of points nearly in a line keeps fewer than three.

    Args:
        points: (n × 2) points.
        start: The hull begins at the vertex nearest this point (default: no particular vertex).

    Returns:
        (k × 2) vertices.
    """
    unique = np.unique(np.asarray(points, dtype=float).reshape(-1, 2), axis=0)  # sorted by x, then y
    if len(unique) < 3:
        return unique

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def chain(sequence):
        kept = []
        for p in sequence:
            while len(kept) >= 2 and cross(kept[-2], kept[-1], p) >= 0.0:
                kept.pop()
            kept.append(p)
        return kept

    # Andrew's monotone chain, turning right at every kept vertex: clockwise.
    hull = np.array(chain(unique)[:-1] + chain(unique[::-1])[:-1])
    # Then the vertices that barely turn (a SupportPolygon must be strictly convex), one at a time:
    # a hull of points nearly in a line keeps fewer than three.
    while len(hull) >= 3:
        scale = np.max(np.sum((np.roll(hull, -1, axis=0) - hull) ** 2, axis=1))  # as SupportPolygon measures
        turns = [cross(hull[i - 1], hull[i], hull[(i + 1) % len(hull)]) for i in range(len(hull))]
        flattest = int(np.argmax(turns))
        if turns[flattest] < -COLLINEAR_TOLERANCE * scale:
            break
        hull = np.delete(hull, flattest, axis=0)
    if start is not None and len(hull):
        hull = np.roll(hull, -int(np.argmin(np.linalg.norm(hull - start, axis=1))), axis=0)
    return hull
