"""Kinematics of the differential-drive base (paper eqs. 1 and 3), in numpy.

Configuration q = (x_t, y_t, θ_t, q_m1 … q_mn): the trunk origin in the world
ground plane (m), the heading about world z (rad) and the arm joints (rad).
Reduced velocity q̇_v = (ω_L, ω_R, q̇_m1 … q̇_mn): left and right wheel rates
about their +y axes (rad/s, positive drives forward) and the arm joint rates.
"""

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from stc_drake.geometry.arrays import checked_vector

BASE_POSE_SIZE = 3
WHEEL_COUNT = 2


@dataclass(frozen=True)
class DifferentialDriveGeometry:
    """Wheel radius r, half track b and axle offset d (m).

    The wheel axle centre lies d ahead of the trunk origin along trunk x; the
    wheels sit at ±b along the axle.

    Attributes:
        wheel_radius: r (m), positive.
        half_track: b (m), positive: half the distance between the wheels.
        axle_offset: d (m): how far the axle centre lies ahead of the trunk origin.

    Raises:
        ValueError: If wheel_radius or half_track is not a positive finite length, or
            axle_offset is not finite.
    """

    wheel_radius: float = 0.05
    half_track: float = 0.12
    axle_offset: float = 0.07

    def __post_init__(self):
        for name in ("wheel_radius", "half_track"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite length, got {value}")
        if not np.isfinite(self.axle_offset):
            raise ValueError(f"axle_offset must be finite, got {self.axle_offset}")

    def axle_speed_and_yaw_rate(self, wheel_rates):
        """Forward speed of the axle centre (m/s) and yaw rate (rad/s).

        Args:
            wheel_rates: (ω_L, ω_R) (rad/s); further entries are ignored.

        Returns:
            (v, θ̇): the axle centre's forward speed (m/s) and the yaw rate (rad/s).

        Raises:
            ValueError: If `wheel_rates` has fewer than 2 entries, or an entry that is NaN or ±inf.
        """
        rates = checked_vector(wheel_rates, WHEEL_COUNT, "DifferentialDriveGeometry.axle_speed_and_yaw_rate: "
                               "wheel_rates", "the wheel rates (ω_L, ω_R) in rad/s", at_least=True)
        return self._axle_speed_and_yaw_rate(rates)

    def _axle_speed_and_yaw_rate(self, wheel_rates):
        """`axle_speed_and_yaw_rate`, unchecked: for this module's functions, which the base's
        integrator calls at every step."""
        left, right = wheel_rates[0], wheel_rates[1]
        r, b = self.wheel_radius, self.half_track
        return 0.5 * r * (left + right), 0.5 * r * (right - left) / b


def nonholonomic_constraint(q: ArrayLike, geometry: DifferentialDriveGeometry) -> np.ndarray:
    """A(q) of paper eq. 1: A(q) q̇ = 0 forbids sideways axle motion.

    Args:
        q: Configuration (x_t, y_t, θ_t, q_m1 … q_mn) (m, rad).
        geometry: The base geometry.

    Returns:
        A(q), 1 × len(q).

    Raises:
        ValueError: If q has fewer than 3 entries, or an entry that is NaN or ±inf.
    """
    q = _checked_configuration("nonholonomic_constraint", q)
    theta = q[2]
    row = np.zeros((1, q.size))
    row[0, :BASE_POSE_SIZE] = (-np.sin(theta), np.cos(theta), geometry.axle_offset)
    return row


def nonholonomic_map(q: ArrayLike, geometry: DifferentialDriveGeometry) -> np.ndarray:
    """K(q) of paper eq. 3, mapping q̇_v to q̇; A(q) K(q) = 0.

    Args:
        q: Configuration (x_t, y_t, θ_t, q_m1 … q_mn) (m, rad).
        geometry: The base geometry.

    Returns:
        K(q), shape (3 + n) × (2 + n) for an arm of n joints.

    Raises:
        ValueError: If q has fewer than 3 entries, or an entry that is NaN or ±inf.
    """
    q = _checked_configuration("nonholonomic_map", q)
    arm_count = q.size - BASE_POSE_SIZE
    K = np.zeros((q.size, WHEEL_COUNT + arm_count))
    K[:BASE_POSE_SIZE, :WHEEL_COUNT] = base_velocity_matrix(q[2], geometry)
    K[BASE_POSE_SIZE:, WHEEL_COUNT:] = np.eye(arm_count)
    return K


def _checked_configuration(what, q):
    """q as a float vector of 3 entries or more, checked (`arrays.checked_vector`)."""
    return checked_vector(q, BASE_POSE_SIZE, f"{what}: q", "the configuration (x_t, y_t, θ_t, q_m…) in m and rad",
                          at_least=True)


def base_velocity(theta: float, wheel_rates: ArrayLike, geometry: DifferentialDriveGeometry) -> np.ndarray:
    """World-frame (ẋ_t, ẏ_t, θ̇_t) of the trunk origin for the given wheel rates.

    Args:
        theta: Heading θ_t (rad).
        wheel_rates: (ω_L, ω_R) (rad/s); further entries are ignored.
        geometry: The base geometry.

    Returns:
        (ẋ_t, ẏ_t, θ̇_t) in m/s and rad/s.
    """
    v, yaw_rate = geometry._axle_speed_and_yaw_rate(wheel_rates)
    d = geometry.axle_offset
    c, s = math.cos(theta), math.sin(theta)
    # The axle centre moves forward at v; the trunk origin, d behind it, sideways at −d θ̇ too.
    return np.array([c * v + s * d * yaw_rate, s * v - c * d * yaw_rate, yaw_rate])


def base_acceleration_bias(theta: float, wheel_rates: ArrayLike, geometry: DifferentialDriveGeometry) -> np.ndarray:
    """K̇ q̇_v for the base rows: (ẍ_t, ÿ_t, θ̈_t) at zero wheel acceleration.

    The trunk origin moves with (v, −d θ̇) in the trunk frame; turning that
    frame at θ̇ adds θ̇ × velocity in the world frame.

    Args:
        theta: Heading θ_t (rad).
        wheel_rates: (ω_L, ω_R) (rad/s).
        geometry: The base geometry.

    Returns:
        (ẍ_t, ÿ_t, θ̈_t), world frame (m/s², rad/s²).
    """
    return np.array([*base_translation_bias(theta, wheel_rates, geometry), 0.0])


def base_translation_bias(theta: float, wheel_rates: ArrayLike, geometry: DifferentialDriveGeometry) -> tuple:
    """(ẍ_t, ÿ_t) of `base_acceleration_bias`, as two floats.

    Args:
        theta: Heading θ_t (rad).
        wheel_rates: (ω_L, ω_R) (rad/s); further entries (the arm's rates) are ignored.
        geometry: The base geometry.

    Returns:
        (ẍ_t, ÿ_t), world frame (m/s²).
    """
    v, yaw_rate = geometry._axle_speed_and_yaw_rate(wheel_rates)
    d = geometry.axle_offset
    c, s = math.cos(theta), math.sin(theta)
    return yaw_rate * (-s * v + c * d * yaw_rate), yaw_rate * (c * v + s * d * yaw_rate)


def advance_base_pose(pose: ArrayLike, wheel_rates: ArrayLike, duration: float,
                      geometry: DifferentialDriveGeometry) -> np.ndarray:
    """The exact pose after `duration` seconds at constant wheel rates.

    The axle centre runs along a circular arc (a straight line when the wheel
    rates are equal); the trunk origin follows rigidly, d behind it.

    Args:
        pose: (x_t, y_t, θ_t) at the start (m, rad).
        wheel_rates: (ω_L, ω_R) (rad/s), held constant.
        duration: How long they are held (s).
        geometry: The base geometry.

    Returns:
        (x_t, y_t, θ_t) at the end (m, rad).
    """
    x, y, theta = pose
    v, yaw_rate = geometry._axle_speed_and_yaw_rate(wheel_rates)
    d = geometry.axle_offset
    half_turn = 0.5 * yaw_rate * duration
    # Chord of the arc: v·τ·sin(φ)/φ along the mean heading, φ half the turn.
    sinc = math.sin(half_turn) / half_turn if abs(half_turn) > 1e-8 else 1.0 - half_turn * half_turn / 6.0
    chord = v * duration * sinc
    mean_heading = theta + half_turn
    new_theta = theta + 2.0 * half_turn
    axle_x = x + d * math.cos(theta) + chord * math.cos(mean_heading)
    axle_y = y + d * math.sin(theta) + chord * math.sin(mean_heading)
    return np.array([
        axle_x - d * math.cos(new_theta),
        axle_y - d * math.sin(new_theta),
        new_theta,
    ])


def base_velocity_matrix(theta: float, geometry: DifferentialDriveGeometry) -> np.ndarray:
    """The 3 × 2 block of K(q) from wheel rates to world (ẋ_t, ẏ_t, θ̇_t).

    Args:
        theta: Heading θ_t (rad).
        geometry: The base geometry.

    Returns:
        The 3 × 2 matrix: columns ω_L and ω_R, rows ẋ_t, ẏ_t, θ̇_t.
    """
    r, b, d = geometry.wheel_radius, geometry.half_track, geometry.axle_offset
    c, s = math.cos(theta), math.sin(theta)
    forward_x, forward_y = 0.5 * r * c, 0.5 * r * s  # per unit of (ω_L + ω_R)
    sideways_x, sideways_y = 0.5 * r * d / b * s, -0.5 * r * d / b * c  # per unit of (ω_R − ω_L)
    yaw = 0.5 * r / b
    return np.array([
        [forward_x - sideways_x, forward_x + sideways_x],
        [forward_y - sideways_y, forward_y + sideways_y],
        [-yaw, yaw],
    ])
