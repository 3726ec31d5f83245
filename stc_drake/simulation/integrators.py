"""Exact integration of rate inputs that are held constant between samples: the arm's
joints (JointIntegrator) and the differential-drive base (NonholonomicBase, paper eqs. 1 and 3).

A controller that updates every Δt holds its command in between. These
systems sample their input at the same period and integrate it in closed form,
so they add no integration error and no continuous state; between samples
their outputs follow the motion exactly, for the current (held) input.
"""

import numpy as np
from numpy.typing import ArrayLike
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, InputPort, LeafSystem, OutputPort, ValueProducer

from stc_drake.geometry.differential_drive import (
    BASE_POSE_SIZE,
    WHEEL_COUNT,
    DifferentialDriveGeometry,
    advance_base_pose,
    base_velocity,
)
from stc_drake.planning.ports import eval_finite_inputs


class HeldRateIntegrator(LeafSystem):
    """Integrates an input rate that is constant between periodic samples.

    State: the integrated value at the last sample and that sample's time (s).
    The rate must change only at sample instants, after the sample (as a
    controller's state output at the same period does): the outputs apply the
    current rate to the whole time since the last sample. Subclasses say how a
    value advances at a constant rate (`advance`).

    Args:
        rate_name: The name of the rate input port.
        rate_size: The rate's size.
        initial_value: The integrated value at the start.
        period: The sample period (s).

    Raises:
        ValueError: If `period` is not positive and finite.
    """

    def __init__(self, rate_name: str, rate_size: int, initial_value: ArrayLike, period: float):
        super().__init__()
        if not (np.isfinite(period) and period > 0):
            raise ValueError(f"the sample period must be positive and finite, got {period}")
        self._rate_input = self.DeclareVectorInputPort(rate_name, rate_size)
        self._value_state = self.DeclareDiscreteState(np.asarray(initial_value, dtype=float))
        self._sample_time_state = self.DeclareDiscreteState(1)
        self.DeclareInitializationDiscreteUpdateEvent(self._start)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._sample)
        size = len(initial_value)
        self._current_value_cache = self.DeclareCacheEntry(
            "current value", ValueProducer(
                allocate=lambda: AbstractValue.Make(np.zeros(size)),
                calc=lambda context, value: value.set_value(self._calc_current_value(context))),
            {self.input_port_ticket(self._rate_input.get_index()), self.all_state_ticket(),
             self.time_ticket()})

    def advance(self, value, rate, duration):
        """The value after `duration` seconds at the constant `rate`.

        Args:
            value: The integrated value at the start.
            rate: The constant rate.
            duration: The time (s).

        Returns:
            The integrated value after `duration`.

        Raises:
            NotImplementedError: Always; subclasses implement it.
        """
        raise NotImplementedError

    def get_rate_input_port(self) -> InputPort:
        return self._rate_input

    def set_value(self, context: Context, value: ArrayLike) -> None:
        """Sets the integrated value (at the last sample) in `context`.

        Args:
            context: A context of this system.
            value: The integrated value.
        """
        context.SetDiscreteState(self._value_state, np.asarray(value, dtype=float))

    def current_value(self, context: Context) -> np.ndarray:
        """The integrated value at the context's time.

        Args:
            context: A context of this system.

        Returns:
            The value at the last sample advanced by the current rate to the context's time.

        Raises:
            ValueError: If the rate input holds NaN or ±inf.
        """
        return self._current_value_cache.Eval(context)

    def _calc_current_value(self, context):
        value = context.get_discrete_state(self._value_state).get_value()
        elapsed = context.get_time() - context.get_discrete_state(self._sample_time_state)[0]
        (rate,) = eval_finite_inputs(self, context, (self._rate_input,))
        return self.advance(value, rate, elapsed)

    def _declare_slice_output(self, name, start, size):
        def calc(context, output):
            output.SetFromVector(self.current_value(context)[start:start + size])
        return self.DeclareVectorOutputPort(
            name, size, calc, prerequisites_of_calc={self._current_value_cache.ticket()})

    def _start(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._sample_time_state).SetAtIndex(0, context.get_time())

    def _sample(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._value_state).SetFromVector(self.current_value(context))
        discrete_state.get_mutable_vector(self._sample_time_state).SetAtIndex(0, context.get_time())


class JointIntegrator(HeldRateIntegrator):
    """Joint positions (rad) from held joint velocities (rad/s).

    Input `velocity`, output `position`.

    Args:
        initial_positions: The joint positions at the start (rad).
        period: The sample period (s), that of the controller.

    Raises:
        ValueError: If `period` is not positive and finite.

    .. pydrake_system::

        name: JointIntegrator
        input_ports:
        - velocity
        output_ports:
        - position
    """

    def __init__(self, initial_positions: ArrayLike, period: float):
        initial_positions = np.asarray(initial_positions, dtype=float)
        super().__init__("velocity", initial_positions.size, initial_positions, period)
        self._position_output = self._declare_slice_output("position", 0, initial_positions.size)

    def advance(self, value, rate, duration):
        """The positions after `duration` seconds at the constant joint velocities `rate`.

        Args:
            value: The joint positions at the start (rad).
            rate: The joint velocities (rad/s).
            duration: The time (s).

        Returns:
            value + duration · rate (rad).
        """
        return value + duration * rate

    def get_velocity_input_port(self) -> InputPort:
        return self.get_rate_input_port()

    def get_position_output_port(self) -> OutputPort:
        return self._position_output


class NonholonomicBase(HeldRateIntegrator):
    """The differential-drive base, driven by its wheel rates.

    Input `wheel_velocities` (ω_L, ω_R) in rad/s, positive driving forward.
    Outputs `pose` (x_t, y_t, θ_t): the trunk origin in the world ground plane (m)
    and the heading (rad); `wheel_angles` (rad); `velocity` (ẋ_t, ẏ_t, θ̇_t) in
    the world frame (m/s, rad/s). The axle centre never moves sideways (paper
    eq. 1); the pose follows the exact arc for wheel rates held between samples.

    Args:
        geometry: The base's wheels and axle; None for the default DifferentialDriveGeometry.
        initial_pose: (x_t, y_t, θ_t) at the start (m, rad); the wheel angles start at 0.
        period: The sample period (s), that of the controller.

    Raises:
        ValueError: If `period` is not positive and finite.

    .. pydrake_system::

        name: NonholonomicBase
        input_ports:
        - wheel_velocities
        output_ports:
        - pose
        - wheel_angles
        - velocity
    """

    def __init__(self, geometry: DifferentialDriveGeometry | None = None, initial_pose: ArrayLike = (0.0, 0.0, 0.0),
                 period: float = 0.02):
        self.geometry = geometry or DifferentialDriveGeometry()
        initial = np.concatenate([np.asarray(initial_pose, dtype=float), np.zeros(WHEEL_COUNT)])
        super().__init__("wheel_velocities", WHEEL_COUNT, initial, period)
        self._pose_output = self._declare_slice_output("pose", 0, BASE_POSE_SIZE)
        self._wheel_angle_output = self._declare_slice_output(
            "wheel_angles", BASE_POSE_SIZE, WHEEL_COUNT)
        self._velocity_output = self.DeclareVectorOutputPort(
            "velocity", BASE_POSE_SIZE, self._calc_velocity,
            prerequisites_of_calc={self._current_value_cache.ticket(), self._rate_input.ticket()})

    def advance(self, value, rate, duration):
        """The pose and wheel angles after `duration` seconds at the constant wheel rates `rate`.

        Args:
            value: (x_t, y_t, θ_t, wheel angles) at the start (m, rad).
            rate: (ω_L, ω_R) (rad/s).
            duration: The time (s).

        Returns:
            (x_t, y_t, θ_t, wheel angles) after `duration`, along the exact arc (m, rad).
        """
        pose = advance_base_pose(value[:BASE_POSE_SIZE], rate, duration, self.geometry)
        return np.concatenate([pose, value[BASE_POSE_SIZE:] + duration * rate])

    def set_pose(self, context: Context, pose: ArrayLike, wheel_angles: ArrayLike = (0.0, 0.0)) -> None:
        """Sets the base pose (x_t, y_t, θ_t) and wheel angles at the last sample.

        Args:
            context: A context of this system.
            pose: (x_t, y_t, θ_t) (m, rad).
            wheel_angles: (left, right) (rad).
        """
        self.set_value(context, np.concatenate([pose, wheel_angles]))

    def get_wheel_velocities_input_port(self) -> InputPort:
        return self.get_rate_input_port()

    def get_pose_output_port(self) -> OutputPort:
        return self._pose_output

    def get_wheel_angles_output_port(self) -> OutputPort:
        return self._wheel_angle_output

    def get_velocity_output_port(self) -> OutputPort:
        return self._velocity_output

    def _calc_velocity(self, context, output):
        theta = self.current_value(context)[2]
        output.SetFromVector(base_velocity(theta, self._rate_input.Eval(context), self.geometry))
