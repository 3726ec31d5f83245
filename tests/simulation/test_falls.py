"""How a contact run reports a fall, a tilt it came back from, and a support that lifted."""

import numpy as np
import pytest

from stc_drake.simulation.run import SimulationResult
from stc_drake.tools import cli
from stc_drake.tools.report import tipped, tipping_warnings

PERIOD = 0.02  # s, the control period, logged every period


def contact_result(normal_forces, tilt_deg, tipped):
    """A SimulationResult of a run logged every period with these supports' loads and tilt."""
    normal_forces = np.asarray(normal_forces, dtype=float)
    count = normal_forces.shape[0]
    zeros = np.zeros((count, 5))
    return SimulationResult(
        t=PERIOD * np.arange(count), configuration=np.zeros((count, 6)), velocity_command=zeros,
        acceleration=zeros, stability_twists=np.full((count, 3), -1.0), predicted_stability_twists=np.zeros((count, 3)),
        zmp=np.zeros((count, 2)), margin=np.full(count, 0.02), replan=np.zeros(count),
        end_effector_position=np.zeros((count, 3)), end_effector_desired_position=np.zeros((count, 3)),
        status=np.zeros(count, dtype=int), wheel_angles=np.zeros((count, 2)), static_margin=np.full(count, 0.05),
        periods_by_status=np.array([count, 0, 0, 0]), normal_forces=normal_forces,
        centre_of_pressure=np.zeros((count, 2)), tilt=np.radians(tilt_deg), wheel_slip=np.zeros((count, 2)),
        joint_torques=zeros, effort_limits=np.full(5, np.inf), tipped=tipped, path_duration=PERIOD * (count - 1),
        control_period=PERIOD)


def test_a_support_under_1_n_for_longer_than_a_period_is_reported_with_its_time():
    """p3 under 1 N for one period (a blip) is not reported; for three periods from 0.10 s, and
    again for two from 0.30 s, it is, each from its first sample to the next loaded one."""
    forces = np.full((20, 3), 20.0)
    forces[3, 2] = 0.5  # one sample: one period
    forces[5:8, 2] = 0.0  # 0.10 s to 0.16 s
    forces[15:17, 2] = 0.9  # 0.30 s to 0.34 s
    result = contact_result(forces, np.full(20, 0.1), tipped=False)
    lifts = result.support_lifts()
    assert [(support, round(start, 9), round(duration, 9)) for support, start, duration in lifts] == [
        (2, 0.10, 0.06), (2, 0.30, 0.04)]
    assert result.summary()["support_lifts"] == 2
    assert "support p3 carried under 1 N for 0.060 s from t = 0.100 s (2 times, 0.100 s in all)" \
        in tipping_warnings(result)


def test_a_lift_at_the_start_is_told_apart_from_the_runs_and_is_no_tip():
    """p3 under 1 N from 0.02 s to 0.08 s, as the actuators take over from the settling's hold,
    then p1 from 0.40 s to 0.50 s: the first is the start's, reported apart and not the run's
    lift-off; neither is a tip, so --fail-on-tip lets the run pass."""
    forces = np.full((30, 3), 20.0)
    forces[0, 2] = 4.5
    forces[1:4, 2] = 0.0  # 0.02 s to 0.08 s
    forces[20:25, 0] = 0.3  # 0.40 s to 0.50 s
    result = contact_result(forces, np.full(30, 0.1), tipped=False)
    assert [(s, round(t, 9), round(d, 9)) for s, t, d in result.start_lifts()] == [(2, 0.02, 0.06)]
    assert [(s, round(t, 9), round(d, 9)) for s, t, d in result.support_lifts()] == [(0, 0.40, 0.10)]
    assert abs(result.lift_off_time() - 0.40) < 1e-12
    lines = tipping_warnings(result)
    assert "support p1 carried under 1 N for 0.100 s from t = 0.400 s" in lines
    assert any(line.startswith("at the start, support p3 carried under 1 N for 0.060 s from t = 0.020 s")
               and "(it began the run with 4.5 N)" in line for line in lines)
    assert not tipped(result)
    summary = result.summary()
    assert (summary["support_lifts"], summary["start_lifts"], summary["tip_time"]) == (1, 1, None)


def test_a_fall_is_timed_by_the_trunk_passing_5_degrees_and_the_support_it_tipped_off():
    """A start's lift at 0.02 s, p2 off from 0.30 s, the trunk past 5° at 0.50 s and lying at
    80°: the fall's line gives 0.500 s and p2 since 0.300 s, not the start's 0.020 s."""
    count = 40
    forces = np.full((count, 3), 20.0)
    forces[1:3, 2] = 0.0  # the start's
    forces[15:, 1] = 0.0  # 0.30 s on
    tilt = np.concatenate([np.full(15, 0.1), np.linspace(0.1, 80.0, count - 15)])
    result = contact_result(forces, tilt, tipped=True)
    assert abs(result.tip_time() - result.t[np.argmax(tilt > 5.0)]) < 1e-12
    assert result.fall_lift_off() == (1, result.t[15])
    fall = next(line for line in tipping_warnings(result) if "fell over" in line)
    assert fall == (f"the robot fell over on contact physics: the trunk passed 5° at t = {result.tip_time():.3f} s, "
                    "support p2 off the ground since t = 0.300 s, and it tilted up to 80.0°")
    assert tipped(result)


def test_a_tilt_the_robot_came_back_from_is_no_fall():
    """Tilted to 6.3° at 0.2 s and back to 0.04°: reported as a tilt it came back from; a run
    that ends lying is a fall, and says so."""
    tilt = np.concatenate([np.linspace(0.0, 6.3, 11), np.linspace(6.3, 0.04, 10)[1:]])
    back = contact_result(np.full((tilt.size, 3), 20.0), tilt, tipped=False)
    tilt_rad, when = back.tilt_recovered()
    assert abs(np.degrees(tilt_rad) - 6.3) < 1e-12
    assert abs(when - 0.2) < 1e-12
    lines = tipping_warnings(back)
    assert any(line.startswith("the trunk tilted up to 6.3° at t = 0.200 s and came back") for line in lines)
    assert not any("fell over" in line for line in lines)
    fallen = contact_result(np.full((tilt.size, 3), 20.0), np.linspace(0.0, 73.7, tilt.size), tipped=True)
    assert fallen.tilt_recovered() is None
    assert any("fell over" in line and "73.7°" in line for line in tipping_warnings(fallen))


FAULTS = ["simulation.seed=3", "simulation.faults.payload_mass=3.5", "simulation.faults.mass_scale=1.1",
          "simulation.faults.state_noise={position: 0.001, heading_deg: 0.5, joint_angle_deg: 0.5}",
          "simulation.faults.delay_periods=1", "simulation.faults.friction=0.5",
          "simulation.faults.push={force: [15, 10, 0], time: 4.0, duration: 0.2}"]


@pytest.mark.slow
def test_the_lift_and_fall_lines_the_docs_quote_are_what_the_command_warns(tmp_path, capsys, quoted_lines):
    """carry_payload_no_stc on contact physics with faults it is not told of: every warning line
    that docs/contact.md and docs/troubleshooting.md quote of it is one the command prints."""
    arguments = ["simulate", "carry_payload_no_stc", "--contact", "--out", str(tmp_path)]
    assert cli.main(arguments + [item for fault in FAULTS for item in ("--set", fault)]) == 0
    warned = capsys.readouterr().err
    quotes = (quoted_lines("docs/contact.md", "at the start, support", "support p", "the robot fell over")
              + quoted_lines("docs/troubleshooting.md", "support p3 carried"))
    assert len(quotes) == 4
    for quote in quotes:
        assert f"stc-drake: warning: carry_payload_no_stc: {quote}" in warned, quote
