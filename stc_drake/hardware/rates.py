"""Joint rates changed within their acceleration limits over one control period: the brake to
rest, and a step towards a target (rad/s, m/s; limits in rad/s², m/s²)."""

import numpy as np
from numpy.typing import ArrayLike

LIMIT_TOLERANCE = 1e-6  # relative: a step this far past a_max Δt is the solver's rounding, not a jump


def brake_step(rates: ArrayLike, limits: ArrayLike, period: float) -> np.ndarray:
    """The rates one period (s) on, each braked towards rest at its limit and stopping there."""
    rates = np.asarray(rates, dtype=float)
    return np.sign(rates) * np.maximum(np.abs(rates) - np.asarray(limits) * period, 0.0)


def exceeds_limits(rates: ArrayLike, target: ArrayLike, limits: ArrayLike, period: float) -> bool:
    """Whether reaching `target` from `rates` in one period (s) takes more than the limits give."""
    step = np.abs(np.asarray(target, dtype=float) - np.asarray(rates, dtype=float))
    return bool(np.any(step > np.asarray(limits) * period * (1.0 + LIMIT_TOLERANCE) + 1e-12))


def limited_step(rates: ArrayLike, target: ArrayLike, limits: ArrayLike, period: float) -> np.ndarray:
    """`target`, or as near to it from `rates` as the limits go in one period (s)."""
    rates = np.asarray(rates, dtype=float)
    reach = np.asarray(limits) * period
    return rates + np.clip(np.asarray(target, dtype=float) - rates, -reach, reach)


def acceleration_reach(robot) -> np.ndarray:
    """Each planned joint's acceleration limit as one number, the lesser of its lower and upper
    (rad/s², m/s²; order of q̇_v), of a RobotModel."""
    lower, upper = robot.acceleration_limits()
    return np.minimum(-np.asarray(lower, dtype=float), np.asarray(upper, dtype=float))
