"""Plans a real robot can carry out: on contact physics the wheels keep their grip, the motors
stay within their torques and every support keeps its load; where the new rows are not needed,
the paper's runs are what they were without them."""

import warnings

import numpy as np
import pytest

from stc_drake.config.loading import load_scenario
from stc_drake.errors import UnstableStartWarning
from stc_drake.planning.ground_forces import GroundContacts
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.robots.model_files import load_robot
from stc_drake.simulation.run import SLIP_SPEED, simulate

pytestmark = pytest.mark.slow

NEW_ROWS = ("support_floor", "traction", "wheel_torque", "joint_torque")
WITHOUT_NEW_ROWS = ["controller.traction.enabled=false", "controller.min_support_force=0",
                    "controller.enforce_torque_limits=false"]


def _binding(result, family):
    return result.periods_by_binding[result.binding_families.index(family)]


@pytest.mark.parametrize("name", ["paper_sim1", "paper_sim2"])
def test_the_new_rows_leave_the_paper_runs_alone(paper_run, name):
    """No traction, floor or torque row binds in the paper's runs, so they change by less
    than 2 % (max u, min margin) against the same runs without those rows."""
    result = paper_run(name)
    assert all(_binding(result, family) == 0 for family in NEW_ROWS)
    without = simulate(load_scenario(name, overrides=WITHOUT_NEW_ROWS))
    for key in ("max_u", "min_margin"):
        assert result.summary()[key] == pytest.approx(without.summary()[key], rel=0.02)


def test_the_planner_raises_a_load_below_the_floor_before_it_tracks():
    """Simulation 1 with a 40 N floor: two supports start at 37.4 and 35.8 N. The controller
    relaxes the task and moves until both carry 40 N at rest, never unloading either on the way."""
    scenario = load_scenario("paper_sim1", overrides=["controller.min_support_force=40"])
    with pytest.warns(UserWarning, match="min_support_force"):
        result = simulate(scenario)
    robot = load_robot(scenario)
    contacts = GroundContacts.of(robot.polygon, robot.geometry)
    context = robot.plant.CreateDefaultContext()
    zero = np.zeros(robot.reduced_velocity_count)
    least = []
    for q in result.configuration:
        f, tau = robot.support_wrench(context, q, zero, zero)
        least.append(np.min(contacts.loads(np.concatenate([f, tau]))[:3]))
    least = np.array(least)
    assert least[0] == pytest.approx(35.8, abs=0.05)
    assert np.all(np.diff(least) >= -0.01)  # the least load at rest never falls (N)
    assert least[result.t >= 6.0].min() >= 40.0 - 0.05
    assert result.periods_by_status[ControllerStatus.TASK_RELAXED] > 0


def _contact(name, overrides=()):
    return simulate(load_scenario(name, overrides=["simulation.mode=contact", *overrides]))


def test_a_push_on_contact_physics_does_not_slide():
    """20 N at the hand: the wheels keep their grip (μ = 0.9 on the plant, 0.6 planned), no
    support lifts, and the task gives way where the push cannot be resisted."""
    with pytest.warns(UserWarning, match="wheels cannot hold"):
        result = _contact("push_force")
    assert np.max(result.wheel_slip) <= SLIP_SPEED
    assert result.lift_off_time() is None and not result.tipped
    assert result.periods_by_status[ControllerStatus.TASK_RELAXED] > 0
    assert _binding(result, "traction") > 0


def test_a_fast_simulation_2_keeps_grip_and_load():
    """Simulation 2's path in 2 s instead of 10: no wheel slips, every support keeps 1 N, and the
    task gives way (TASK_RELAXED) where the wheels or the floor would not follow."""
    result = _contact("paper_sim2", ["path.duration=2.0"])
    assert np.max(result.wheel_slip) <= SLIP_SPEED
    assert np.min(result.normal_forces) >= 1.0
    assert result.periods_by_status[ControllerStatus.TASK_RELAXED] > 0
    assert not result.tipped


def test_tiagos_fast_reach_stays_within_its_motors():
    """TIAGo's wheels give 6 N·m: the plan keeps within 80 % of it, and no actuator saturates on
    the plant; tracking is what the torques allow, and the periods it gives way are reported."""
    with pytest.warns(UserWarning):
        result = _contact("tiago_fast_reach_payload")
    assert not np.any(result.saturated())
    assert np.max(result.tracking_error()) <= 0.003 or result.periods_by_status[ControllerStatus.TASK_RELAXED] > 0
    assert _binding(result, "wheel_torque") > 0
    assert not result.tipped


@pytest.mark.parametrize("true_payload", [1.0, 3.0])
def test_a_declared_payload_error_keeps_a_robot_carrying_more_or_less_up(true_payload):
    """carry_payload plans for 2 ± 1 kg; the plant carries 1 or 3 kg. It stays up, and every
    support keeps more than half the 2 N floor."""
    result = _contact("carry_payload", ["controller.uncertainty.payload_mass=1.0",
                                        f"simulation.faults.payload_mass={true_payload}"])
    assert not result.tipped and result.lift_off_time() is None
    assert np.min(result.normal_forces) >= 0.5 * 2.0
    assert np.max(result.wheel_slip) <= SLIP_SPEED


# Fault soak run 154 (`diagrams/sweep_faults.yaml`): 3 kg in the hand, masses +7 %, the state
# noisy and a period late, and an unannounced push of 15 N for 0.2 s near the end of the path.
PUSHED_RUN = [
    "initial_heading_deg=63.19", "initial_arm_deg=[-72.618, 0.0, -100.0]", "path.displacement=[-0.6997, 0.3065, 0.0]",
    "path.duration=4.658", "controller.uncertainty.payload_mass=1.0", "controller.uncertainty.mass_scale=0.1",
    "simulation.seed=154", "simulation.faults.mass_scale=1.068", "simulation.faults.payload_mass=2.998",
    "simulation.faults.state_noise.position=0.001", "simulation.faults.state_noise.heading_deg=0.5",
    "simulation.faults.state_noise.joint_angle_deg=0.5",
    "simulation.faults.delay_periods=1", "simulation.faults.push.time=3.884", "simulation.faults.push.duration=0.2",
    "simulation.faults.push.force=[-13.399, 7.263, 0.0]"]


def test_a_declared_push_keeps_up_a_robot_an_unannounced_one_tips():
    """Planned for the nominal robot and its declared masses alone, the run tips over under the
    push; planned for a push of up to 8 N as well, it keeps every support loaded through it."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableStartWarning)  # the start is short of the set's room
        unprepared = _contact("carry_payload", PUSHED_RUN)
        prepared = _contact("carry_payload", [*PUSHED_RUN, "controller.uncertainty.push_force=8"])
    assert unprepared.tipped
    assert not prepared.tipped and np.degrees(np.max(prepared.tilt)) < 1.0
    assert np.min(prepared.normal_forces) > 0.0
