"""The state the planner plans from: the motion it commanded, corrected by a noisy, late measurement.

    measured configuration, velocity ─▶ state_estimator ─▶ configuration, velocity ─▶ planner
    velocity_command (the planner's) ─────────▲

Over a control period Δt the base moves as its wheels' commanded rates carry it (the exact K(q),
`advance_base_pose`) and each joint by its commanded rate times Δt; the true robot departs from
that by a drift of σ_w per period (`controller.estimator.drift`). The measurement is the true
state k periods late plus Gaussian noise σ_v. Each coordinate of q is a random walk driven by the
command, and a Kalman filter per coordinate weighs the two:

    P⁻ = P + σ_w²,   L = P⁻ / (P⁻ + σ_v²),   q̂ = q̂⁻ + L (y − q̂⁻),   P = (1 − L) P⁻,

with q̂⁻ the last estimate carried over the period by its command. Where σ_v is 0 the gain is 1:
the estimate is the measurement. Its steady gain solves L² / (1 − L) = σ_w² / σ_v². With a delay
of k periods the filter estimates the state k periods back, where its measurement is, and carries
that estimate forward through the k commands since. A measured rate is the command it followed,
corrected by a fixed gain σ_d² / (σ_d² + σ_v²), σ_d the rates' drift from their command.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiagramBuilder,
    InputPort,
    LeafSystem,
    OutputPort,
    ValueProducer,
)

from stc_drake.config.planner import DriftConfig, EstimatorConfig
from stc_drake.config.sensors import StateNoiseConfig
from stc_drake.geometry.differential_drive import BASE_POSE_SIZE, WHEEL_COUNT, advance_base_pose
from stc_drake.planning.names import system_prefix
from stc_drake.planning.ports import eval_finite_inputs
from stc_drake.robots.robot_model import RobotModel


def _per_coordinate(robot: RobotModel, position: float, heading: float, joint_angle: float, joint_position: float,
                    rate: float) -> tuple[np.ndarray, np.ndarray]:
    """(one value per entry of q, one per entry of q̇_v): `position` on x_t and y_t, `heading` (rad)
    on θ_t, `joint_angle` (rad) on each revolute joint and `joint_position` on each prismatic one;
    `rate` on every rate."""
    arm = np.where(robot.arm_scenario_scale == 1.0, joint_position, joint_angle)
    return (np.concatenate([[position, position, heading], arm]),
            np.full(robot.reduced_velocity_count, float(rate)))


def noise_scales(robot: RobotModel, noise: StateNoiseConfig) -> tuple[np.ndarray, np.ndarray]:
    """(configuration, velocity) standard deviations of a state measurement's noise: one per
    entry of q (m, rad) and of q̇_v (rad/s, m/s)."""
    return _per_coordinate(robot, noise.position, np.radians(noise.heading_deg), np.radians(noise.joint_angle_deg),
                           noise.joint_position, noise.velocity)


def drift_scales(robot: RobotModel, drift: DriftConfig) -> tuple[np.ndarray, np.ndarray]:
    """(configuration, velocity) standard deviations of the drift from the command in one period:
    one per entry of q (m, rad) and of q̇_v (rad/s, m/s)."""
    angle = np.radians(drift.angle_deg)
    return _per_coordinate(robot, drift.position, angle, angle, drift.position, drift.velocity)


def steady_gain(drift: ArrayLike, noise: ArrayLike) -> np.ndarray:
    """The Kalman gain L each coordinate settles to: the root in (0, 1] of L²/(1 − L) = σ_w²/σ_v²
    (1 where σ_v is 0).

    Args:
        drift: σ_w per coordinate, per period.
        noise: σ_v per coordinate.

    Returns:
        L per coordinate.
    """
    drift, noise = np.asarray(drift, dtype=float), np.asarray(noise, dtype=float)
    ratio = np.divide(drift ** 2, noise ** 2, out=np.full(noise.shape, np.inf), where=noise > 0)
    finite = np.isfinite(ratio)
    gain = np.ones_like(ratio)
    gain[finite] = 0.5 * (np.sqrt(ratio[finite] ** 2 + 4.0 * ratio[finite]) - ratio[finite])
    return gain


@dataclass(frozen=True)
class EstimatorSettings:
    """An estimator's numbers, per coordinate (SI units).

    Attributes:
        configuration_noise: σ_v on each entry of q (m, rad).
        velocity_noise: σ_v on each entry of q̇_v (rad/s, m/s).
        configuration_drift: σ_w of each entry of q per period.
        velocity_drift: σ_d of each rate from its command.
        delay_periods: k, how many control periods late the measurement is.
    """

    configuration_noise: np.ndarray
    velocity_noise: np.ndarray
    configuration_drift: np.ndarray
    velocity_drift: np.ndarray
    delay_periods: int

    @classmethod
    def of(cls, robot: RobotModel, config: EstimatorConfig) -> "EstimatorSettings":
        """The settings of `config` (its noise None is none) for `robot`."""
        noise = noise_scales(robot, config.measurement_noise or StateNoiseConfig())
        drift = drift_scales(robot, config.drift)
        return cls(*noise, *drift, int(config.delay_periods or 0))

    @property
    def exact(self) -> bool:
        """Whether the estimate is the measurement itself: no noise and no delay."""
        return not (np.any(self.configuration_noise) or np.any(self.velocity_noise) or self.delay_periods)


class StateEstimator(LeafSystem):
    """The planner's estimate of the robot's state from its measurement and its own command.

    Inputs: `measured_configuration` q (m, rad) and `measured_velocity` q̇_v (rad/s), the robot's
    state as its sensors give it, k periods late; `velocity_command` q̇_v (rad/s), the command the
    planner holds (its state output). Outputs `configuration` and `velocity`, the estimate of the
    current state, each a direct feedthrough of the measurement.

    The filter (see the module) steps once per control period, at its multiples of Δt: an output
    asked for there uses that period's measurement; between them it is the last estimate carried
    by the held command. State: the estimate k periods back and its variance per coordinate, the
    k commands since, and the period last stepped. Without an initial configuration the filter
    starts from its first measurement, and until then the output is the measurement; with one,
    it starts as if it had run long while the robot stood there at rest (each variance the
    steady one, L σ_v²), so that its first periods plan from no rawer a state than its later ones.

    Args:
        robot: The planner's RobotModel (its base geometry carries the wheels' command).
        settings: The EstimatorSettings.
        period: The control period Δt (s).
        initial_configuration: Where the robot stands, at rest, before t = 0 (m, rad); None
            starts from the first measurement.

    .. pydrake_system::

        name: StateEstimator
        input_ports:
        - measured_configuration
        - measured_velocity
        - velocity_command
        output_ports:
        - configuration
        - velocity
    """

    def __init__(self, robot: RobotModel, settings: EstimatorSettings, period: float,
                 initial_configuration: ArrayLike | None = None):
        super().__init__()
        nq, nv = robot.configuration_size, robot.reduced_velocity_count
        self._geometry, self._period, self._settings = robot.geometry, float(period), settings
        self._variance_noise = settings.configuration_noise ** 2
        self._variance_drift = settings.configuration_drift ** 2
        drift, noise = settings.velocity_drift ** 2, settings.velocity_noise ** 2
        self._rate_gain = np.divide(drift, drift + noise, out=np.ones_like(noise), where=noise > 0)
        self._nv, self._k = nv, settings.delay_periods
        self._configuration_input = self.DeclareVectorInputPort("measured_configuration", nq)
        self._velocity_input = self.DeclareVectorInputPort("measured_velocity", nv)
        self._command_input = self.DeclareVectorInputPort("velocity_command", nv)
        if initial_configuration is None:
            clock, estimate, variance = np.zeros(3), np.zeros(nq), np.zeros(nq)
        else:  # stepped in the period before t = 0, at rest there
            clock, estimate = np.array([1.0, -1.0, -self._period]), np.asarray(initial_configuration, dtype=float)
            variance = steady_gain(settings.configuration_drift, settings.configuration_noise) * self._variance_noise
        self._clock = self.DeclareDiscreteState(clock)  # started (0, 1), the period last stepped, its time (s)
        self._estimate = self.DeclareDiscreteState(estimate)  # q̂ of k periods back
        self._variance = self.DeclareDiscreteState(variance)  # its P
        self._commands = self.DeclareDiscreteState(np.zeros(max(self._k * nv, 1)))  # the k commands since
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._step)
        self._cache = self.DeclareCacheEntry(
            "estimate", ValueProducer(allocate=lambda: AbstractValue.Make(()), calc=self._calc_estimate),
            {self.all_input_ports_ticket(), self.all_state_ticket(), self.time_ticket()})
        self.DeclareVectorOutputPort("configuration", nq, self._calc_configuration,
                                     prerequisites_of_calc={self._cache.ticket()})
        self.DeclareVectorOutputPort("velocity", nv, self._calc_velocity,
                                     prerequisites_of_calc={self._cache.ticket()})

    def get_measured_configuration_input_port(self) -> InputPort:
        return self._configuration_input

    def get_measured_velocity_input_port(self) -> InputPort:
        return self._velocity_input

    def get_velocity_command_input_port(self) -> InputPort:
        return self._command_input

    def get_configuration_output_port(self) -> OutputPort:
        return self.GetOutputPort("configuration")

    def get_velocity_output_port(self) -> OutputPort:
        return self.GetOutputPort("velocity")

    def variance(self, context: Context) -> np.ndarray:
        """P, the variance the filter holds of each coordinate of its estimate (m², rad²)."""
        return context.get_discrete_state(self._variance).get_value().copy()

    def _gain(self, prior):
        return np.divide(prior, prior + self._variance_noise, out=np.ones_like(prior),
                         where=self._variance_noise > 0)

    def _advance(self, q, command, duration):
        arm = q[BASE_POSE_SIZE:] + duration * command[WHEEL_COUNT:]
        return np.concatenate([advance_base_pose(q[:BASE_POSE_SIZE], command[:WHEEL_COUNT], duration,
                                                 self._geometry), arm])

    def _calc_estimate(self, context, value):
        """(configuration, velocity, the state after this period's step) at the context's time."""
        y, y_rate, command = eval_finite_inputs(
            self, context, (self._configuration_input, self._velocity_input, self._command_input))
        clock = context.get_discrete_state(self._clock).get_value()
        t = context.get_time()
        period = int(round(t / self._period))
        if clock[0] == 0.0:  # not stepped yet: the measurement, and a state that starts from it
            ring = np.tile(command, self._k)
            value.set_value((y.copy(), y_rate.copy(), (period, t, y.copy(), self._variance_noise.copy(), ring)))
            return
        estimate = context.get_discrete_state(self._estimate).get_value()
        variance = context.get_discrete_state(self._variance).get_value()
        ring = context.get_discrete_state(self._commands).get_value()[:self._k * self._nv]
        commands = list(ring.reshape(self._k, self._nv)) + [command]
        elapsed = t - clock[2]
        durations = [self._period] * self._k + [elapsed]
        if period > clock[1]:  # a new period's measurement: carry the estimate to it and correct
            prior = variance + self._variance_drift
            gain = self._gain(prior)
            predicted = self._advance(estimate, commands[0], durations[0])
            estimate = predicted + gain * (y - predicted)
            variance = (1.0 - gain) * prior
            rate_then, commands, durations = commands[0], commands[1:], durations[1:]
            step = (period, t, estimate.copy(), variance.copy(), np.concatenate([np.zeros(0), *commands]))
        else:
            rate_then, step = commands[0], None
        current = estimate
        for held, duration in zip(commands, durations):
            current = self._advance(current, held, duration)
        rate = command + self._rate_gain * (y_rate - rate_then)
        value.set_value((current, rate, step))

    def _step(self, context, discrete_state):
        *_, step = self._cache.Eval(context)
        if step is None:
            return
        period, t, estimate, variance, ring = step
        discrete_state.get_mutable_vector(self._clock).SetFromVector([1.0, period, t])
        discrete_state.get_mutable_vector(self._estimate).SetFromVector(estimate)
        discrete_state.get_mutable_vector(self._variance).SetFromVector(variance)
        if self._k:
            discrete_state.get_mutable_vector(self._commands).SetFromVector(ring)

    def _calc_configuration(self, context, output: BasicVector):
        output.SetFromVector(self._cache.Eval(context)[0])

    def _calc_velocity(self, context, output: BasicVector):
        output.SetFromVector(self._cache.Eval(context)[1])


def add_state_estimator(builder: DiagramBuilder, robot: RobotModel, config: EstimatorConfig, period: float,
                        measured_configuration: OutputPort, measured_velocity: OutputPort, command: OutputPort, *,
                        initial_configuration: ArrayLike | None = None,
                        name: str | None = None) -> tuple[OutputPort, OutputPort]:
    """Puts a StateEstimator between a measured state and the planner, where it has work to do.

    Args:
        builder: The DiagramBuilder.
        robot: The planner's RobotModel.
        config: The EstimatorConfig; its measurement noise None is none.
        period: The control period Δt (s).
        measured_configuration: The output port of the measured q.
        measured_velocity: The output port of the measured q̇_v.
        command: The planner's velocity_command output port.
        initial_configuration: Where the robot stands at rest before t = 0 (m, rad), or None
            (see StateEstimator).
        name: The robot's name, prefixed as "NAME." to the estimator's system name; None for none.

    Returns:
        The configuration and velocity ports to give the planner, the estimator's; or the
        measurement's own where it is exact (no noise, no delay) or the estimator is disabled.
    """
    prefix = system_prefix(name)
    settings = EstimatorSettings.of(robot, config)
    if not config.enabled or settings.exact:
        return measured_configuration, measured_velocity
    estimator = builder.AddNamedSystem(prefix + "state_estimator",
                                       StateEstimator(robot, settings, period, initial_configuration))
    builder.Connect(measured_configuration, estimator.get_measured_configuration_input_port())
    builder.Connect(measured_velocity, estimator.get_measured_velocity_input_port())
    builder.Connect(command, estimator.get_velocity_command_input_port())
    return estimator.get_configuration_output_port(), estimator.get_velocity_output_port()
