"""Contact runs under sensor noise, and from a start at an edge: what the estimate and the kept
margin change (`examples/sensor_noise.py` measures the goals over many seeds)."""

import warnings

import numpy as np
import pytest

from stc_drake.config.loading import load_scenario
from stc_drake.errors import UnstableStartWarning
from stc_drake.simulation.contact import LOADED_FORCE
from stc_drake.simulation.resolve import resolve
from stc_drake.simulation.run import simulate

pytestmark = pytest.mark.slow  # whole runs on contact physics

NOISE = "simulation.faults.state_noise={position: 0.001, heading_deg: 0.5, joint_angle_deg: 0.5}"
EDGE_START = "initial_arm_deg=[180.0, -70.0, -100.0]"
EDGE_FAULTS = ("simulation.faults={mass_scale: 1.1, delay_periods: 1, friction: 0.7, state_noise: "
               "{position: 0.001, heading_deg: 0.5, joint_angle_deg: 0.5}}")


def contact(*overrides):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableStartWarning)
        return simulate(load_scenario("paper_sim2", overrides=["simulation.mode=contact", *overrides]))


def held_joint_travel(result):
    """The most an arm joint of the true robot moves (rad) in the hold, braked to rest."""
    held = result.configuration[result.t >= result.path_duration + 0.2][:, 3:]
    return np.max(held.max(axis=0) - held.min(axis=0))


@pytest.fixture(scope="module")
def noisy_runs():
    """Simulation 2 measured 1 mm / 0.5° off, planned from the estimate and from the measurement."""
    return (contact(NOISE, "simulation.seed=3"),
            contact(NOISE, "simulation.seed=3", "controller.estimator.enabled=false"))


def test_the_estimate_keeps_the_task_and_the_loads_under_noise(noisy_runs):
    """Planned from the raw measurement most periods give way at the acceleration limits and a
    support's load swings; planned from the estimate none gives way, the least load is 5 N
    higher, and the wheels' command turns round a tenth as often."""
    estimated, raw = (run.summary() for run in noisy_runs)
    assert raw["task_relaxed_periods"] > 0.5 * raw["control_periods"]
    assert estimated["task_relaxed_periods"] == 0
    assert min(estimated["min_normal_forces"]) > min(raw["min_normal_forces"]) + 5.0  # N
    assert estimated["wheel_sign_changes_per_s"] < 0.1 * raw["wheel_sign_changes_per_s"]
    assert not estimated["tipped"] and estimated["min_true_state_margin"] > 0


def test_a_held_arm_stays_within_the_estimate_s_error(noisy_runs):
    """At rest after the path the true arm moves by less than the noise's own 0.5° planned from
    the estimate, where the raw measurement's commands add up to degrees."""
    estimated, raw = noisy_runs
    assert held_joint_travel(estimated) < np.radians(0.5) / 3
    assert held_joint_travel(raw) > np.radians(0.5)


def test_a_start_at_an_edge_moves_to_raise_its_load():
    """The centre of mass 1.7 mm inside an edge (under the 2 mm ZMP margin), a support under the
    2 N floor: the controller does not stop but moves as its warning says, the ZMP kept no nearer
    the edge than it starts, and the least support rises to the floor while the task goes on."""
    scenario = load_scenario("paper_sim2", overrides=["simulation.mode=contact", EDGE_START])
    with pytest.warns(UnstableStartWarning, match="first moves to raise the loads"):
        margin = resolve(scenario).initial_margin
    assert 0.001 < margin < scenario.controller.zmp_margin
    result = contact(EDGE_START)
    summary = result.summary()
    assert summary["safe_stop_periods"] == summary["least_tipping_stop_periods"] == 0
    least = result.normal_forces.min(axis=1)
    assert np.all(least[result.t > 0.05] > LOADED_FORCE)
    reached = result.t[(result.t > 0.05) & (least >= scenario.controller.min_support_force)]
    assert reached.size and reached[0] < 0.5 * result.path_duration
    assert summary["max_tracking_error"] < 0.005
    assert np.min(result.true_state_margin) >= margin - 1e-4 and not summary["tipped"]


def test_a_start_at_an_edge_under_faults_stays_up():
    """The same start on a robot 10 % heavier, measured 1 mm / 0.5° off and a period late, on
    μ 0.7: nothing tips, the true ZMP stays inside, and the held arm stays put."""
    result = contact(EDGE_START, EDGE_FAULTS, "simulation.seed=3")
    summary = result.summary()
    assert not summary["tipped"] and summary["min_true_state_margin"] > 0
    assert np.all(result.normal_forces.min(axis=1)[result.t > 0.05] > LOADED_FORCE)
    assert held_joint_travel(result) < np.radians(0.5) / 3


def test_the_summary_tells_the_noise_s_relaxed_periods_from_the_path_s(noisy_runs):
    """Planned from the raw measurement, the periods that give way do so by no more than the
    noise's own error asks of the task; TIAGo's fast reach under the same kind of faults gives
    way because its path asks too much, and none of its relaxed periods is the noise's."""
    raw = noisy_runs[1].summary()
    assert raw["task_relaxed_within_noise_periods"] >= 0.9 * raw["task_relaxed_periods"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableStartWarning)
        fast = simulate(load_scenario("tiago_fast_reach_payload", overrides=[
            "simulation.mode=contact", "simulation.seed=5",
            "simulation.faults={mass_scale: 1.1, delay_periods: 1, state_noise: {position: 0.001, heading_deg: 0.2, "
            "joint_angle_deg: 0.2, joint_position: 0.001}}"])).summary()
    assert fast["task_relaxed_periods"] > 10 and fast["task_relaxed_within_noise_periods"] == 0
    assert fast["saturated_samples"] == 0 and not fast["tipped"]


TIAGO_FAULTS = ("simulation.faults={mass_scale: 1.1, delay_periods: 1, state_noise: {position: 0.001, "
                "heading_deg: 0.2, joint_angle_deg: 0.2, joint_position: 0.001}}")


def test_the_smoothness_term_keeps_tiago_s_light_joints_from_flipping_its_wheels():
    """TIAGo reaching, measured 1 mm / 0.2° off, a period late, 10 % heavier: with the paper's
    cost alone its nearly weightless wrist rides one acceleration limit then the other and the
    wheels turn their acceleration round with it; with the default smoothness, not half as often,
    and the reach is tracked as closely."""
    def reach(*overrides):
        return simulate(load_scenario("tiago_reach", overrides=[
            "simulation.mode=contact", "simulation.seed=5", TIAGO_FAULTS, *overrides])).summary()
    smooth, paper = reach(), reach("controller.smoothness_weight=0")
    assert smooth["wheel_sign_changes_per_s"] < 0.5 * paper["wheel_sign_changes_per_s"]
    assert smooth["task_relaxed_periods"] == 0 and smooth["max_tracking_error"] < paper["max_tracking_error"] + 5e-4
    assert smooth["saturated_samples"] == 0
