"""An infeasible request does not look like a success: a warning names what held the task back,
--fail-on-relaxed exits 4, and values in the wrong unit get a notice."""

import warnings

import numpy as np
import pytest

from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import PathConfig
from stc_drake.config.scenario import Scenario
from stc_drake.errors import ScenarioNotice
from stc_drake.planning.qp import BINDING_TOLERANCE
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.robots.model_files import load_robot
from stc_drake.simulation.resolve import resolve
from stc_drake.simulation.run import SimulationResult, simulate
from stc_drake.tools import cli
from stc_drake.tools.relaxation import joint_limits_binding, outcome_warning, relaxation_warning


@pytest.fixture(scope="module")
def fast_run():
    """Simulation 2's path in 2 s instead of 10: far beyond the wheels' acceleration."""
    scenario = load_scenario("paper_sim2", overrides=["path.duration=2"])
    return scenario, simulate(scenario)


@pytest.mark.slow
def test_a_too_fast_path_exits_4_with_one_line_naming_the_limits(tmp_path, capsys, fast_run):
    status = cli.main(["simulate", "paper_sim2", "--set", "path.duration=2", "--out", str(tmp_path),
                       "--fail-on-relaxed"])
    assert status == cli.RELAXED_EXIT_CODE
    lines = [line for line in capsys.readouterr().err.splitlines() if "the task gave way" in line]
    assert len(lines) == 1
    _, result = fast_run
    relaxed = result.periods_by_status[ControllerStatus.TASK_RELAXED]
    assert f"gave way in {relaxed} of {np.sum(result.periods_by_status)} control periods" in lines[0]
    assert f"largest tracking error {1e3 * np.max(result.tracking_error()):.1f} mm" in lines[0]
    assert "limit of" in lines[0]  # some joint's limit held the task back
    assert cli.main(["simulate", "paper_sim2", "--set", "path.duration=2", "--out", str(tmp_path)]) == 0
    assert cli.main(["simulate", "paper_sim1", "--out", str(tmp_path), "--fail-on-relaxed"]) == 0


@pytest.mark.slow
def test_the_wheels_acceleration_limit_is_named_where_the_commands_meet_it(fast_run):
    """Counted against the logs by hand: the samples of a relaxed period whose wheel's command
    changed by its acceleration limit over the period."""
    scenario, result = fast_run
    robot = load_robot(scenario)
    counts = joint_limits_binding(result, robot, scenario.controller)
    lower, upper = robot.acceleration_limits()
    relaxed = result.status == ControllerStatus.TASK_RELAXED
    tolerance = BINDING_TOLERANCE / scenario.controller.period  # rad/s²: a command's binding tolerance, per period
    for wheel, name in enumerate(robot.description.wheel_joints):
        a = result.acceleration[relaxed, wheel]
        by_hand = np.count_nonzero((a >= upper[wheel] - tolerance) | (a <= lower[wheel] + tolerance))
        assert counts["acceleration limit", name] == by_hand > 0
    # The families the controller counts come from its TASK_RELAXED periods alone.
    assert np.all(result.relaxed_periods_by_binding <= result.periods_by_binding)
    assert np.max(result.relaxed_periods_by_binding) <= result.periods_by_status[ControllerStatus.TASK_RELAXED]


@pytest.mark.slow
def test_an_arm_joint_asked_past_its_limit_is_named_at_its_position_limit():
    scenario = Scenario(initial_arm_deg=[60.0, 80.0, 100.0],
                        path=PathConfig(duration=3.0, displacement=[0.0, 0.0, -0.3], lift=0.0))
    result = simulate(scenario)
    line = relaxation_warning(result, load_robot(scenario), scenario.controller)
    assert "position limit of arm_joint_2" in line


@pytest.mark.slow
def test_the_brake_s_rest_rows_are_named_by_the_static_margin():
    """Simulation 1 in 2 s: the brake's rest rows, which keep the static margin at rest, bind in
    some of its relaxed periods (docs/troubleshooting.md quotes the line)."""
    scenario = load_scenario("paper_sim1", overrides=["path.duration=2"])
    result = simulate(scenario)
    line = relaxation_warning(result, load_robot(scenario), scenario.controller)
    family = list(result.binding_families).index("rest_centre_of_mass")
    assert f"the brake (the static margin at rest) ({result.relaxed_periods_by_binding[family]})" in line


@pytest.mark.slow
def test_a_run_that_tracks_has_no_warning():
    scenario = load_scenario("paper_sim1")
    result = simulate(scenario)
    assert relaxation_warning(result, load_robot(scenario), scenario.controller) is None
    assert not np.any(result.relaxed_periods_by_binding)


FROZEN = "controller.uncertainty={payload_mass: 1.5, mass_scale: 0.1, push_force: 18.0}"


@pytest.mark.slow
def test_a_run_that_stopped_says_so_first_with_what_its_brake_missed(tmp_path, capsys, quoted_lines):
    """The payload carried with more declared uncertainty than its room allows: it stops. The
    headline, the run's first warning (after the start's, which says why), names the stopped
    periods, from when, where the hand ends and the moving rows the braking commands missed, with
    the controller's counts; 'gave way' counts the stops too, and --fail-on-relaxed exits 4."""
    status = cli.main(["simulate", "carry_payload", "--set", FROZEN, "--out", str(tmp_path), "--fail-on-relaxed"])
    assert status == cli.RELAXED_EXIT_CODE
    warned = [line for line in capsys.readouterr().err.splitlines() if line.startswith("stc-drake: warning: ")]
    result = SimulationResult.load(tmp_path / "result.npz")
    stops = int(result.periods_by_status[ControllerStatus.SAFE_STOP]
                + result.periods_by_status[ControllerStatus.LEAST_TIPPING_STOP])
    relaxed = int(result.periods_by_status[ControllerStatus.TASK_RELAXED])
    total = int(np.sum(result.periods_by_status))
    assert stops > total // 4 and result.tracking_error()[-1] > 0.01
    first_stop = result.t[np.isin(result.status, [ControllerStatus.SAFE_STOP,
                                                  ControllerStatus.LEAST_TIPPING_STOP])][0]
    line = outcome_warning(result)
    assert line.startswith(f"the robot stopped and did not follow its path: it braked towards rest in {stops} of "
                           f"{total} control periods, from t = {first_stop:.3f} s, and its end effector ends "
                           f"{1e3 * result.tracking_error()[-1]:.1f} mm from the path's end")
    causes = dict(zip(result.binding_families, result.stopped_periods_by_cause))
    assert 0 < max(causes.values()) <= stops
    assert f"the STC (the ZMP δ inside) ({causes['zmp']})" in line
    own = [warning for warning in warned if warning.startswith("stc-drake: warning: carry_payload: ")]
    assert own[0] == f"stc-drake: warning: carry_payload: {line}"
    assert warned[0].startswith("stc-drake: warning: controller.uncertainty leaves no room to move from the start")
    scenario = load_scenario("carry_payload", overrides=[FROZEN])
    gave_way = relaxation_warning(result, load_robot(scenario), scenario.controller)
    assert gave_way.startswith(f"the task gave way in {relaxed + stops} of {total} control periods "
                               f"({relaxed} relaxed, {stops} stopped)")
    assert f"stc-drake: warning: carry_payload: {gave_way}" in warned
    # What docs/troubleshooting.md quotes of this run is what it printed.
    (headline,) = quoted_lines("docs/troubleshooting.md", "stc-drake: warning: carry_payload: the robot stopped")
    assert own[0].startswith(headline)
    (count,) = quoted_lines("docs/troubleshooting.md", "gave way in")
    assert count in gave_way


@pytest.mark.slow
def test_a_run_that_got_to_the_paths_end_has_no_headline():
    """paper_sim1 ends with the hand within 1 cm of the path's end (still slowing: a kinematic run
    has no hold)."""
    scenario = load_scenario("paper_sim1")
    result = simulate(scenario)
    assert result.tracking_error()[-1] < 0.01 and outcome_warning(result) is None
    assert not np.any(result.stopped_periods_by_cause)


@pytest.mark.parametrize("override, key", [
    ("initial_arm_deg=[1.05, -0.5, -1.7]", "initial_arm_deg"),
    ("initial_heading_deg=1.57", "initial_heading_deg"),
    ("path.displacement=[500.0, 0.0, 0.0]", "path.displacement"),
])
def test_a_value_in_the_wrong_unit_gets_a_notice_naming_it(override, key):
    with pytest.warns(ScenarioNotice, match=key):
        resolve(load_scenario("paper_sim1", overrides=[override]))


def test_the_paper_s_values_get_no_unit_notice():
    with warnings.catch_warnings():
        warnings.simplefilter("error", ScenarioNotice)
        resolve(load_scenario("paper_sim1"))
        resolve(load_scenario("paper_sim2"))
