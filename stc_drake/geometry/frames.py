"""The trunk frame's rotation about the vertical."""

import math

import numpy as np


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
