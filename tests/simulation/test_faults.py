"""Faults on contact physics: the true robot, the late and noisy measurement, the push."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from stc_drake.config.loading import load_scenario
from stc_drake.config.sensors import StateNoiseConfig
from stc_drake.config.simulation import PushConfig
from stc_drake.errors import ScenarioError
from stc_drake.planning.estimator import noise_scales
from stc_drake.simulation.contact_robot import contact_plant
from stc_drake.simulation.faults import EndEffectorPushes, Measurement, perturb_plant, true_scenario
from stc_drake.simulation.resolve import resolve

CONTACT = ["simulation.mode=contact"]


@pytest.mark.parametrize("override, words", [
    ("simulation.faults.state_noise.position=-0.001", "simulation.faults.state_noise.position"),
    ("simulation.faults.state_noise.velocity=-1", "simulation.faults.state_noise.velocity"),
    ("simulation.faults.delay_periods=-1", "simulation.faults.delay_periods"),
    ("simulation.faults.mass_scale=0", "simulation.faults.mass_scale"),
    ("simulation.faults.payload_mass=-1", "simulation.faults.payload_mass"),
    ("simulation.faults.friction=-0.5", "simulation.faults.friction"),
    ("simulation.faults.push={force: [20, 0, 0]}", "simulation.faults.push.duration"),
    ("simulation.faults.push.duration=-0.1", "simulation.faults.push.duration"),
])
def test_a_bad_fault_is_one_error_naming_its_key(override, words):
    with pytest.raises(ScenarioError, match=words.replace(".", r"\.")):
        resolve(load_scenario("paper_sim1", overrides=CONTACT + [override]))


def test_a_non_integer_delay_is_refused_when_read():
    with pytest.raises(ScenarioError, match=r"simulation\.faults\.delay_periods.*whole number"):
        load_scenario("paper_sim1", overrides=CONTACT + ["simulation.faults.delay_periods=1.5"])


def test_faults_need_contact_mode():
    with pytest.raises(ScenarioError, match=r"simulation\.faults.*contact"):
        resolve(load_scenario("paper_sim1", overrides=["simulation.faults.mass_scale=1.1"]))


def _measurement(delay, noise=(0.0, 0.0, 0.0), seed=3):
    return Measurement(np.full(2, noise[0]), np.full(1, noise[1]), 0.02, delay, seed)


@pytest.mark.parametrize("delay", [1, 3])
def test_the_measurement_is_whole_periods_late(delay):
    """With the updates of a controller at kΔt: the value read at kΔt is the state at (k − delay)Δt."""
    system = _measurement(delay)
    context = system.CreateDefaultContext()
    state = lambda k: np.array([k, -k, 2.0 * k])  # noqa: E731
    system.get_configuration_input_port().FixValue(context, state(0)[:2])
    system.get_velocity_input_port().FixValue(context, state(0)[2:])
    context.SetDiscreteState(0, np.tile(state(0), delay))  # the initialization fills it with the first state
    read = []
    for k in range(1, 8):
        # The update at (k − 1)Δt took the state then; read at kΔt, before the update at kΔt.
        context.SetTime((k - 1) * 0.02)
        system.get_configuration_input_port().FixValue(context, state(k - 1)[:2])
        system.get_velocity_input_port().FixValue(context, state(k - 1)[2:])
        update = system.EvalUniquePeriodicDiscreteUpdate(context)
        context.SetDiscreteState(0, update.get_vector(0).get_value())
        context.SetTime(k * 0.02)
        read.append(system.get_configuration_output_port().Eval(context)[0])
    expected = [max(k - delay, 0) for k in range(1, 8)]
    np.testing.assert_array_equal(read, expected)


def test_the_noise_is_seeded_and_of_the_asked_size():
    system = _measurement(0, noise=(0.001, 0.5))
    draws = np.array([system.noise(k) for k in range(4000)])
    np.testing.assert_allclose(np.std(draws, axis=0), [0.001, 0.001, 0.5], rtol=0.05)
    np.testing.assert_array_equal(system.noise(17), _measurement(0, noise=(0.001, 0.5)).noise(17))
    assert not np.array_equal(system.noise(17), _measurement(0, noise=(0.001, 0.5), seed=4).noise(17))


def test_noise_scales_follow_the_joint_kinds(robot):
    noise = StateNoiseConfig(position=0.001, heading_deg=0.5, joint_angle_deg=0.2, joint_position=0.003,
                             velocity=0.01)
    configuration, velocity = noise_scales(robot, noise)
    np.testing.assert_allclose(configuration, [0.001, 0.001, np.radians(0.5)] + [np.radians(0.2)] * 3)
    np.testing.assert_allclose(velocity, np.full(5, 0.01))


def test_the_true_robot_is_heavier_and_its_centre_of_mass_moved():
    """mass_scale scales every body; the trunk's centre of mass moves by the offset, so the
    robot's moves by offset · m_trunk / m (both by hand from the plant's bodies)."""
    scenario = load_scenario("paper_sim1", overrides=CONTACT + [
        "simulation.faults.mass_scale=1.1", "simulation.faults.centre_of_mass_offset=[0.02, -0.01, 0.0]"])
    plant, _, instance, robot, _ = contact_plant(DiagramBuilder(), scenario)
    context = plant.CreateDefaultContext()
    nominal_mass = plant.CalcTotalMass(context)
    nominal_centre = plant.CalcCenterOfMassPositionInWorld(context)
    trunk_mass = robot.base_body.default_mass()
    perturb_plant(plant, context, instance, "base_link", scenario.simulation.faults)
    assert plant.CalcTotalMass(context) == pytest.approx(1.1 * nominal_mass, rel=1e-12)
    shift = plant.CalcCenterOfMassPositionInWorld(context) - nominal_centre
    np.testing.assert_allclose(shift, np.array([0.02, -0.01, 0.0]) * trunk_mass / nominal_mass, atol=1e-12)


def test_the_true_payload_and_friction_are_the_faults():
    scenario = load_scenario("carry_payload", overrides=CONTACT + ["simulation.faults.payload_mass=3.0",
                                                                    "simulation.faults.friction=0.4"])
    true = true_scenario(scenario)
    assert true.payload.mass == 3.0 and true.simulation.friction == 0.4
    assert scenario.payload.mass == 2.0  # the planner's is untouched


def test_the_push_acts_for_its_duration(robot):
    pushes = EndEffectorPushes(robot.end_effector_frame, [1.0, 0.0, 0.0],
                               PushConfig(time=1.0, duration=0.2, force=[0.0, 20.0, 0.0]))
    np.testing.assert_array_equal(pushes.force_at(0.99), [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(pushes.force_at(1.0), [1.0, 20.0, 0.0])
    np.testing.assert_array_equal(pushes.force_at(1.19), [1.0, 20.0, 0.0])
    np.testing.assert_array_equal(pushes.force_at(1.2), [1.0, 0.0, 0.0])
