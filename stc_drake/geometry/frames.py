"""The trunk frame's rotation about the vertical, and the cross product as a matrix."""

import math

import numpy as np
from numpy.typing import ArrayLike


def world_to_trunk(heading: float) -> np.ndarray:
    """R_TW (3 × 3): world-frame vectors expressed in the trunk frame of a level trunk.

    The trunk's x axis points at `heading` (rad) about the world z axis: R_TW is a
    yaw by −heading.

    Args:
        heading: The trunk's heading θ_t (rad).

    Returns:
        R_TW, 3 × 3.
    """
    c, s = math.cos(heading), math.sin(heading)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def cross_matrix(vector: ArrayLike) -> np.ndarray:
    """[a]× (3 × 3), with [a]× b = a × b for the 3-vector a = `vector`.

    Args:
        vector: a (3).

    Returns:
        [a]×, 3 × 3.
    """
    x, y, z = (float(value) for value in vector)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
