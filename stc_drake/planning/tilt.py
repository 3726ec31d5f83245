"""What the trunk's measured tilt says of the robot's stance: the supports it has lifted, and
the edge of the support polygon it pivots about.

Pure numpy. The tilt is (φ, ϑ, ω_x, ω_y): the trunk's roll and pitch from the vertical (rad),
R = R_y(ϑ) R_x(φ) once the heading is taken out, and its angular velocity about its own x and
y axes (rad/s), as an IMU gives them (`stc_drake.simulation.imu`). The polygon runs clockwise
seen from above, so that the robot tips over edge i (from p_i to p_i+1, unit ê_i) by turning
about −ê_i: the tilt's rate about the pivot is −ê_i · ω.
"""

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

TILT_SIZE = 4  # (φ, ϑ, ω_x, ω_y)
LIFTED_HEIGHT = 1e-3  # m: a support this far above the lowest is off the ground


@dataclass(frozen=True)
class Stance:
    """How the robot stands, by its measured tilt.

    Attributes:
        tilt: The angle between the trunk's z axis and the vertical (rad).
        heights: Each support's height above the lowest (m), in the polygon's order.
        pivot: The edge the robot pivots about: the one whose ends are lowest (0-based).
        rate: The tilt's rate about that edge (rad/s; > 0 tipping further).
    """

    tilt: float
    heights: np.ndarray
    pivot: int
    rate: float

    @property
    def lifted(self) -> np.ndarray:
        """Which supports are off the ground (LIFTED_HEIGHT above the lowest)."""
        return self.heights > LIFTED_HEIGHT


def tilt_rotation(roll: float, pitch: float) -> np.ndarray:
    """R_y(ϑ) R_x(φ): the trunk's orientation with its heading taken out (3 × 3)."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    return np.array([[cp, sp * sr, sp * cr], [0.0, cr, -sr], [-sp, cp * sr, cp * cr]])


def stance(polygon, tilt: ArrayLike) -> Stance:
    """The Stance of the measured `tilt` (φ, ϑ, ω_x, ω_y) on `polygon` (a SupportPolygon).

    Args:
        polygon: The SupportPolygon (trunk frame).
        tilt: (φ, ϑ) (rad) and (ω_x, ω_y) (rad/s).

    Returns:
        The Stance.
    """
    roll, pitch, rate_x, rate_y = (float(value) for value in tilt)
    heights = (polygon.vertices @ tilt_rotation(roll, pitch).T)[:, 2]
    heights = heights - heights.min()
    pivot = int(np.argmin(heights + np.roll(heights, -1)))
    rate = -float(polygon.unit_edges[pivot, :2] @ [rate_x, rate_y])
    return Stance(tilt=math.acos(min(1.0, math.cos(roll) * math.cos(pitch))), heights=heights, pivot=pivot,
                  rate=rate)
