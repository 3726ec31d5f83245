"""The desired end-effector path: the paper's cosine curve, generalised, or waypoints.

p(t) = p0 + d · (1 − cos(πt/T)) / 2 + ẑ · h · (1 − cos(2πt/T)) / 2 in the world
frame (m), for 0 ≤ t ≤ T: a smooth move by the displacement d with a rise and
fall of height h on the way. Before 0 the path rests at p0, after T at p0 + d.
With d = (6T/(25π), 0, 0) and h = T/(20π) this is the paper's x(t), z(t).

With `PathConfig.waypoints` the path is instead a Drake PiecewisePolynomial: the cubic
with continuous second derivatives through p0 at 0 and p0 + offset at each waypoint's time,
at rest at both ends, resting at its last point after it (`WaypointPath`);
`end_effector_path` picks the one a PathConfig asks for.
"""

import math

import numpy as np
from numpy.typing import ArrayLike
from pydrake.systems.framework import BasicVector, Context, LeafSystem, OutputPort
from pydrake.trajectories import PiecewisePolynomial

from stc_drake.config.planner import PathConfig
from stc_drake.geometry.arrays import checked_vector


class CosinePath:
    """The path of `PathConfig`, starting at `start` (world frame, m).

    Args:
        config: The path's duration T (s), displacement d (m) and lift h (m).
        start: p0 (world frame, m).

    Attributes:
        duration: T (s).
        displacement: d (world frame, m).
        lift: h (m).
        start: p0 (world frame, m).

    Raises:
        ValueError: If `start` is not 3 finite numbers.
    """

    def __init__(self, config: PathConfig, start: ArrayLike):
        self.duration = float(config.duration)
        self.displacement = np.asarray(config.displacement, dtype=float)
        self.lift = float(config.lift)
        self.start = checked_start("CosinePath", start)

    def position(self, t: float) -> np.ndarray:
        """p(t) in the world frame (m).

        Args:
            t: The time (s).

        Returns:
            p(t) (m): p0 before 0, p0 + d after T.
        """
        return self.start + self.offset(t)

    def offset(self, t: float) -> np.ndarray:
        """p(t) − p0 (m).

        Args:
            t: The time (s).

        Returns:
            p(t) − p0 (world frame, m).
        """
        phase = self._phase(t)
        return (self.displacement * (0.5 * (1.0 - math.cos(phase)))
                + np.array([0.0, 0.0, self.lift * 0.5 * (1.0 - math.cos(2.0 * phase))]))

    def velocity(self, t: float) -> np.ndarray:
        """ṗ(t) in the world frame (m/s).

        Args:
            t: The time (s).

        Returns:
            ṗ(t) (m/s); zero outside 0 < t < T.
        """
        if not 0.0 < t < self.duration:
            return np.zeros(3)
        phase = self._phase(t)
        rate = math.pi / self.duration
        return (self.displacement * (0.5 * rate * math.sin(phase))
                + np.array([0.0, 0.0, self.lift * rate * math.sin(2.0 * phase)]))

    def _phase(self, t):
        return math.pi * min(max(t, 0.0), self.duration) / self.duration


class WaypointPath:
    """The cubic through `config.waypoints` from `start` (module docstring), as CosinePath offers it.

    Args:
        config: The path's duration T (s) and its waypoints [t, dx, dy, dz] (s, m, world frame).
        start: p0 (world frame, m).

    Attributes:
        duration: T (s).
        start: p0 (world frame, m).
        curve: The PiecewisePolynomial of the offset p(t) − p0 (m), on [0, last waypoint's time].

    Raises:
        ValueError: If `start` is not 3 finite numbers.
    """

    def __init__(self, config: PathConfig, start: ArrayLike):
        self.duration = float(config.duration)
        self.start = checked_start("WaypointPath", start)
        rows = np.asarray(config.waypoints, dtype=float)
        times = np.concatenate([[0.0], rows[:, 0]])
        offsets = np.vstack([np.zeros(3), rows[:, 1:]]).T
        self.curve = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
            times, offsets, np.zeros(3), np.zeros(3))
        self._rate = self.curve.MakeDerivative()

    def position(self, t: float) -> np.ndarray:
        """p(t) in the world frame (m): p0 before 0, the last waypoint after it."""
        return self.start + self.offset(t)

    def offset(self, t: float) -> np.ndarray:
        """p(t) − p0 (world frame, m)."""
        return self.curve.value(self._clamped(t))[:, 0]

    def velocity(self, t: float) -> np.ndarray:
        """ṗ(t) in the world frame (m/s); zero outside the waypoints' times."""
        if not self.curve.start_time() < t < self.curve.end_time():
            return np.zeros(3)
        return self._rate.value(t)[:, 0]

    def _clamped(self, t):
        return min(max(t, self.curve.start_time()), self.curve.end_time())


def checked_start(what: str, start: ArrayLike) -> np.ndarray:
    """A path's start p0 as a float vector of 3, checked (`arrays.checked_vector`).

    Raises:
        ValueError: Naming `what`'s start, if it is not 3 finite numbers.
    """
    return checked_vector(start, 3, f"{what}: start", "the path's start p0 in m, world frame")


def end_effector_path(config: PathConfig, start: ArrayLike):
    """The path `config` asks for from `start` (world frame, m): a WaypointPath if it has
    waypoints, else a CosinePath.

    Args:
        config: The PathConfig.
        start: p0 (world frame, m).

    Returns:
        The path, with `duration`, `position(t)`, `offset(t)` and `velocity(t)`.
    """
    return WaypointPath(config, start) if config.waypoints else CosinePath(config, start)


class EndEffectorPathSource(LeafSystem):
    """Outputs the desired end-effector `position` (m) and `velocity` (m/s), world frame.

    The path's start point is a numeric parameter of the context (`set_start`),
    so one diagram can serve several initial configurations.

    Args:
        config: The path's shape (its start is the parameter's).
        start: The start parameter's default p0 (world frame, m).

    .. pydrake_system::

        name: EndEffectorPathSource
        output_ports:
        - position
        - velocity
    """

    def __init__(self, config: PathConfig, start: ArrayLike = (0.0, 0.0, 0.0)):
        super().__init__()
        self._path = end_effector_path(config, np.zeros(3))  # the shape; the start lives in the context
        self._start_parameter = self.DeclareNumericParameter(BasicVector(checked_start("EndEffectorPathSource", start)))
        self._position_output = self.DeclareVectorOutputPort(
            "position", 3, self._calc_position,
            prerequisites_of_calc={self.time_ticket(), self.all_parameters_ticket()})
        self._velocity_output = self.DeclareVectorOutputPort(
            "velocity", 3, self._calc_velocity,
            prerequisites_of_calc={self.time_ticket(), self.all_parameters_ticket()})

    def start(self, context: Context) -> np.ndarray:
        """The path's start point p0 in this context (world frame, m).

        Args:
            context: A context of this system.

        Returns:
            p0 (world frame, m).
        """
        return context.get_numeric_parameter(self._start_parameter).get_value()

    def set_start(self, context: Context, start: ArrayLike) -> None:
        """Sets the path's start point p0 (world frame, m) in `context`.

        Args:
            context: A context of this system.
            start: p0 (world frame, m).

        Raises:
            ValueError: If `start` is not 3 finite numbers.
        """
        start = checked_start("EndEffectorPathSource.set_start", start)
        context.get_mutable_numeric_parameter(self._start_parameter).SetFromVector(start)

    def get_position_output_port(self) -> OutputPort:
        return self._position_output

    def get_velocity_output_port(self) -> OutputPort:
        return self._velocity_output

    def _calc_position(self, context, output):
        output.SetFromVector(self.start(context) + self._path.offset(context.get_time()))

    def _calc_velocity(self, context, output):
        output.SetFromVector(self._path.velocity(context.get_time()))
