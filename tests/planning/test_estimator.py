"""The state estimator: its error against an independent derivation, its delay, and where it is off."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, LogVectorOutput, Multiplexer

from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import DriftConfig, EstimatorConfig
from stc_drake.config.sensors import StateNoiseConfig
from stc_drake.errors import ScenarioError
from stc_drake.planning.estimator import EstimatorSettings, StateEstimator, add_state_estimator, steady_gain
from stc_drake.simulation.diagram import build_diagram
from stc_drake.simulation.faults import Measurement
from stc_drake.simulation.integrators import JointIntegrator, NonholonomicBase
from stc_drake.simulation.resolve import resolve

PERIOD = 0.02
COMMAND = np.array([1.5, 2.5, 0.3, -0.2, 0.1])  # rad/s: the base turns while it drives, the arm swings
NOISE = StateNoiseConfig(position=0.002, heading_deg=1.0, joint_angle_deg=0.5)
DRIFT = DriftConfig(position=5e-4, angle_deg=0.1, velocity=0.0)


def riccati_gain(drift, noise, periods=5000):
    """The Kalman gain after `periods` steps of the variance recursion from one measurement."""
    variance = noise ** 2
    for _ in range(periods):
        prior = variance + drift ** 2
        variance = prior * noise ** 2 / (prior + noise ** 2)
    return prior / (prior + noise ** 2)


def run_filter(robot, periods, *, delay=0, declared_delay=None, noise=NOISE, drift=DRIFT, seed=0):
    """A kinematic robot driven by COMMAND, measured `delay` periods late with `noise`, and the
    estimator declaring `declared_delay`: (true q, estimate) at each period, and the estimator."""
    builder = DiagramBuilder()
    q0 = np.array([0.1, -0.2, 0.3, 0.0, 0.4, -1.0])
    base = builder.AddSystem(NonholonomicBase(robot.geometry, q0[:3], PERIOD))
    arm = builder.AddSystem(JointIntegrator(q0[3:], PERIOD))
    command = builder.AddSystem(ConstantVectorSource(COMMAND))
    split = builder.AddSystem(Demultiplexer([2, 3]))
    state = builder.AddSystem(Multiplexer([3, 3]))
    builder.Connect(command.get_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(0), base.get_wheel_velocities_input_port())
    builder.Connect(split.get_output_port(1), arm.get_velocity_input_port())
    builder.Connect(base.get_pose_output_port(), state.get_input_port(0))
    builder.Connect(arm.get_position_output_port(), state.get_input_port(1))
    config = EstimatorConfig(measurement_noise=noise, delay_periods=delay if declared_delay is None else declared_delay,
                             drift=drift)
    settings = EstimatorSettings.of(robot, config)
    measurement = builder.AddSystem(Measurement(settings.configuration_noise, settings.velocity_noise, PERIOD,
                                                delay, seed))
    builder.Connect(state.get_output_port(), measurement.get_configuration_input_port())
    builder.Connect(command.get_output_port(), measurement.get_velocity_input_port())
    estimator = builder.AddSystem(StateEstimator(robot, settings, PERIOD))
    builder.Connect(measurement.get_configuration_output_port(), estimator.get_measured_configuration_input_port())
    builder.Connect(measurement.get_velocity_output_port(), estimator.get_measured_velocity_input_port())
    builder.Connect(command.get_output_port(), estimator.get_velocity_command_input_port())
    true_log = LogVectorOutput(state.get_output_port(), builder, PERIOD)
    estimate_log = LogVectorOutput(estimator.get_configuration_output_port(), builder, PERIOD)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(periods * PERIOD)
    context = simulator.get_context()
    true = true_log.FindLog(context).data().T
    estimate = estimate_log.FindLog(context).data().T
    return true, estimate, estimator, estimator.GetMyContextFromRoot(context)


def test_the_steady_gain_solves_the_variance_recursion():
    drift, noise = np.array([1e-4, 2e-5, 3e-4, 1e-3]), np.array([1e-2, 1e-3, 1e-3, 0.0])
    expected = [riccati_gain(w, v) if v > 0 else 1.0 for w, v in zip(drift, noise)]
    np.testing.assert_allclose(steady_gain(drift, noise), expected, rtol=1e-9)
    # Without drift the n-th measurement's gain is 1/n (the estimate is their mean), which settles at 0.
    assert steady_gain([0.0], [1e-3])[0] == 0.0
    assert riccati_gain(0.0, 1e-3, periods=99) == pytest.approx(1 / 100, rel=1e-9)


def test_the_estimate_errs_by_the_derived_deviation(robot):
    """On a robot that moves exactly as commanded, the error follows e⁺ = (1 − L) e + L v: its
    variance is L σ²/(2 − L), below the measurement's σ², and its mean is 0. The filter's own
    variance settles to L σ², what it would be with the declared drift present."""
    true, estimate, estimator, context = run_filter(robot, 6000)
    settings = EstimatorSettings.of(robot, EstimatorConfig(measurement_noise=NOISE, drift=DRIFT))
    noise, drift = settings.configuration_noise, settings.configuration_drift
    measured = noise > 0
    gain = np.array([riccati_gain(w, v) for w, v in zip(drift[measured], noise[measured])])
    expected = noise[measured] * np.sqrt(gain / (2.0 - gain))
    error = (estimate - true)[1000:, measured]  # past the start's transient, 1/L periods many times over
    # The sample deviation of an AR(1) of coefficient 1 − L over N samples is off by about
    # 1/√(N L) relatively: 5 % here; 4 of those is the tolerance.
    tolerance = 4.0 / np.sqrt(error.shape[0] * gain)
    assert np.all(np.abs(np.std(error, axis=0) / expected - 1.0) < tolerance)
    assert np.all(np.abs(np.mean(error, axis=0)) < 4.0 * expected * np.sqrt(2.0 / (error.shape[0] * gain)))
    np.testing.assert_allclose(estimator.variance(context)[measured], gain * noise[measured] ** 2, rtol=1e-6)


def test_a_declared_delay_carries_the_estimate_to_now(robot):
    """Two periods late, a filter that knows it estimates the state of now: no lag. One that does
    not lags by the motion of those periods (here 2Δt times the joints' rates)."""
    true, told, _, _ = run_filter(robot, 3000, delay=2)
    _, untold, _, _ = run_filter(robot, 3000, delay=2, declared_delay=0)
    lag = 2 * PERIOD * COMMAND[2:]
    told_error, untold_error = (told - true)[500:, 3:], (untold - true)[500:, 3:]
    deviation = np.std(told_error, axis=0)
    assert np.all(np.abs(np.mean(told_error, axis=0)) < 0.3 * deviation)
    np.testing.assert_allclose(np.mean(untold_error, axis=0), -lag, rtol=0.2)


def test_without_noise_or_delay_the_planner_reads_the_measurement(robot):
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource(np.zeros(robot.configuration_size)))
    rates = builder.AddSystem(ConstantVectorSource(np.zeros(robot.reduced_velocity_count)))
    ports = add_state_estimator(builder, robot, EstimatorConfig(), PERIOD, source.get_output_port(),
                                rates.get_output_port(), rates.get_output_port())
    assert ports == (source.get_output_port(), rates.get_output_port())
    noisy = EstimatorConfig(measurement_noise=StateNoiseConfig(position=0.001))
    assert add_state_estimator(builder, robot, noisy, PERIOD, source.get_output_port(), rates.get_output_port(),
                               rates.get_output_port())[0] != source.get_output_port()


def test_a_scenario_tells_its_estimator_the_measurement_faults():
    noisy = load_scenario("paper_sim2", overrides=[
        "simulation.mode=contact", "simulation.faults.state_noise.joint_angle_deg=0.2",
        "simulation.faults.delay_periods=1"])
    estimator = resolve(noisy).scenario.controller.estimator
    assert estimator.measurement_noise == StateNoiseConfig(joint_angle_deg=0.2) and estimator.delay_periods == 1
    names = [system.get_name() for system in build_diagram(noisy).GetSystems()]
    assert "state_estimator" in names
    clean = build_diagram(load_scenario("paper_sim2", overrides=["simulation.mode=contact"]))
    assert "state_estimator" not in [system.get_name() for system in clean.GetSystems()]


@pytest.mark.parametrize("override, words", [
    ("simulation.faults.state_noise.angle_deg=0.5", "heading_deg .*joint_angle_deg"),
    ("controller.estimator.measurement_noise.heading_deg=-1", r"controller\.estimator\.measurement_noise\.heading_deg"),
    ("controller.estimator.delay_periods=-1", r"controller\.estimator\.delay_periods"),
    ("controller.estimator.drift.position=-1e-3", r"controller\.estimator\.drift\.position"),
])
def test_a_bad_or_retired_noise_key_is_one_error_naming_it(override, words):
    with pytest.raises(ScenarioError, match=words):
        resolve(load_scenario("paper_sim2", overrides=["simulation.mode=contact", override]))


def test_the_noise_speed_is_the_feedback_on_the_end_effector_s_error(robot):
    """k_p times NOISE_DEVIATIONS times the deviation of the end effector's position that the
    state's per-coordinate error gives it, ∂p/∂q by finite differences of the plant's own."""
    from stc_drake.config.planner import ControllerConfig
    from stc_drake.planning.stc_qp import NOISE_DEVIATIONS, StcQp, state_error

    config = ControllerConfig(estimator=EstimatorConfig(measurement_noise=NOISE, drift=DRIFT))
    qp = StcQp(robot, config, 10.0)
    q = np.array([0.3, -0.1, 0.4, 0.2, -0.5, 0.8])
    lin = qp.linearisation(q, np.zeros(5))
    context = robot.plant.CreateDefaultContext()

    def end_effector(configuration):
        robot.plant.SetPositions(context, robot.plant_positions(configuration))
        return robot.end_effector_position(context)

    step = 1e-7
    columns = [(end_effector(q + step * np.eye(6)[j]) - end_effector(q)) / step for j in range(6)]
    error = state_error(robot, config.estimator)
    expected = NOISE_DEVIATIONS * config.position_gain * np.linalg.norm(np.linalg.norm(columns, axis=1) * error)
    assert qp.noise_speed(lin, q) == pytest.approx(expected, rel=1e-5)
    plain = EstimatorConfig(enabled=False, measurement_noise=NOISE, drift=DRIFT)
    np.testing.assert_allclose(state_error(robot, plain), EstimatorSettings.of(robot, plain).configuration_noise)
    assert state_error(robot, EstimatorConfig()) is None


def test_the_smoothness_term_weighs_each_change_by_its_share_of_the_joint_s_step(robot):
    """With noise declared the cost gains w M̄ Σ ((v_i − v_prev,i) s_max/s_i)² (w = 0.03 unless
    set), checked as cost differences between commands; without noise the cost is the paper's."""
    from stc_drake.config.planner import ControllerConfig
    from stc_drake.planning.stc_qp import SMOOTHNESS_WITH_NOISE, StcQp

    q, previous = np.array([0.3, -0.1, 0.4, 0.2, -0.5, 0.8]), np.array([0.4, -0.2, 0.1, 0.3, -0.1])
    noisy = ControllerConfig(estimator=EstimatorConfig(measurement_noise=NOISE))
    plain, smooth = StcQp(robot, ControllerConfig(), 10.0), StcQp(robot, noisy, 10.0)
    assert plain.smoothness_weight == 0.0 and smooth.smoothness_weight == SMOOTHNESS_WITH_NOISE
    assert StcQp(robot, ControllerConfig(smoothness_weight=0.5), 10.0).smoothness_weight == 0.5
    lin = plain.linearisation(q, previous)
    (H0, g0), (H1, g1) = plain.nominal_cost(lin, 0.02), smooth.nominal_cost(lin, 0.02)
    steps = np.maximum(-plain.limits.step_lower, plain.limits.step_upper)
    mean_mass = np.mean(np.diag(lin.mass_matrix))

    def added(v):  # the added cost at v, less its value at the previous command
        return 0.5 * v @ (H1 - H0) @ v + (g1 - g0) @ v + 0.5 * previous @ (H1 - H0) @ previous

    rng = np.random.default_rng(2)
    for v in rng.uniform(-1.0, 1.0, (5, 5)):
        expected = SMOOTHNESS_WITH_NOISE * mean_mass * np.sum(((v - previous) * steps.max() / steps) ** 2)
        assert added(v) == pytest.approx(expected, rel=1e-9)
    lin_rest = plain.linearisation(q, np.zeros(5))
    H, g = plain.nominal_cost(lin_rest, 0.0)
    np.testing.assert_array_equal(H, 2.0 * lin_rest.mass_matrix)  # the paper's kinetic energy, untouched
