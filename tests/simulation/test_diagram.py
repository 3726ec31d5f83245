"""Structural promises of the diagram, the result file and the command line."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from stc_drake.simulation.diagram import build_diagram
from stc_drake.simulation.run import SimulationResult, collect_result, simulate
from stc_drake.tools.cli import main

NAMES = ["scene_graph", "stc_planner", "base", "arm"]
PLANNER_NAMES = ["end_effector_path", "stc_controller", "zmp_monitor"]


def test_diagram_has_the_named_systems(paper_scenario):
    diagram = build_diagram(paper_scenario("paper_sim1"))
    for name in NAMES:
        assert diagram.HasSubsystemNamed(name)
    for name in PLANNER_NAMES:
        assert diagram.planner.HasSubsystemNamed(name)
    assert {diagram.GetSubsystemByName(f"log_{signal}").get_name() for signal in diagram.loggers} \
        == {f"log_{signal}" for signal in diagram.loggers}


def test_default_context_holds_the_initial_state(paper_scenario):
    scenario = paper_scenario("paper_sim1")
    diagram = build_diagram(scenario)
    context = diagram.CreateDefaultContext()
    np.testing.assert_allclose(diagram.GetOutputPort("configuration").Eval(context),
                               np.radians([0, 0, 180, -120, -30, -100]), atol=1e-15)
    np.testing.assert_allclose(diagram.GetOutputPort("velocity_command").Eval(context), 0.0)
    # The path starts where the end effector is.
    np.testing.assert_allclose(diagram.GetOutputPort("end_effector_desired_position").Eval(context),
                               diagram.robot.end_effector_position_at(scenario.initial_configuration()), atol=1e-15)


@pytest.mark.slow
def test_both_initial_configurations_put_the_end_effector_at_the_same_place(paper_run):
    """docs/reference_robot.md: θ_t + q_m1 = 60° in both paper runs."""
    np.testing.assert_allclose(paper_run("paper_sim1").end_effector_desired_position[0],
                               paper_run("paper_sim2").end_effector_desired_position[0], atol=1e-12)


@pytest.mark.slow
def test_two_contexts_advanced_alternately_match_one_uninterrupted_run(paper_scenario):
    scenario = paper_scenario("paper_sim2")
    diagram = build_diagram(scenario)
    reference = simulate(scenario, diagram)
    simulators = [Simulator(diagram, diagram.CreateDefaultContext()) for _ in range(2)]
    for t in np.arange(0.37, 10.0, 0.37).tolist() + [10.0]:
        for simulator in simulators:
            simulator.AdvanceTo(t)
    for simulator in simulators:
        result = collect_result(diagram, simulator.get_context())
        np.testing.assert_array_equal(result.configuration, reference.configuration)
        np.testing.assert_array_equal(result.velocity_command, reference.velocity_command)
        np.testing.assert_array_equal(result.stability_twists, reference.stability_twists)


def test_result_round_trips_through_npz(paper_run, tmp_path):
    result = paper_run("paper_sim1")
    result.save(tmp_path / "result.npz")
    with np.load(tmp_path / "result.npz") as data:
        for name in ["t", "configuration", "velocity_command", "stability_twists", "zmp", "margin",
                     "end_effector_position", "end_effector_desired_position", "status"]:
            np.testing.assert_array_equal(data[name], getattr(result, name))
    again = SimulationResult.load(tmp_path / "result.npz")
    assert again.summary() == result.summary()


@pytest.mark.slow
def test_cli_simulate_writes_the_result_and_a_summary(tmp_path, capsys):
    assert main(["simulate", "paper_sim1", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    for label in ["max u", "min margin", "max tracking err", "final heading"]:
        assert label in printed
    result = SimulationResult.load(tmp_path / "result.npz")
    assert result.t.size == 501
    heading = next(line for line in printed.splitlines() if line.startswith("final heading"))
    turned = np.degrees(result.configuration[-1, 2])  # from 180°: the logged heading runs on past it
    assert -180 < float(heading.split()[-2]) <= 180
    assert float(heading.split()[-2]) == pytest.approx((turned + 180) % 360 - 180, abs=1e-3)


def test_cli_names_a_missing_scenario(tmp_path, capsys):
    assert main(["simulate", "no_such_scenario", "--out", str(tmp_path)]) == 2
    assert "paper_sim1" in capsys.readouterr().err
    assert not (tmp_path / "result.npz").exists()


@pytest.mark.slow
@pytest.mark.parametrize("ratio", [0.5, 2.0])
def test_a_log_period_of_half_or_twice_the_control_period_logs_the_same_run(paper_scenario, paper_run, robot, ratio):
    scenario = paper_scenario("paper_sim2")
    scenario.log_period = ratio * scenario.controller.period
    result, reference = simulate(scenario), paper_run("paper_sim2")
    assert result.t.size == round(10.0 / scenario.log_period) + 1 and result.t[-1] == 10.0
    assert np.sum(result.periods_by_status) == 500  # the controller's own count, unchanged
    ours, theirs = np.nonzero(np.isclose(result.t[:, None], reference.t[None, :], rtol=0, atol=1e-9))
    assert ours.size == min(result.t.size, reference.t.size)
    for name in ("configuration", "velocity_command", "acceleration", "zmp", "margin", "end_effector_position"):
        np.testing.assert_allclose(getattr(result, name)[ours], getattr(reference, name)[theirs], rtol=0, atol=1e-9)
    lower, upper = robot.acceleration_limits()
    assert np.all((lower - 1e-6 <= result.acceleration) & (result.acceleration <= upper + 1e-6))


@pytest.mark.parametrize("mode", ["kinematic", "contact"])
def test_the_signal_table_is_what_is_logged_exported_and_held(paper_scenario, mode):
    from dataclasses import fields
    from pathlib import Path

    from stc_drake.simulation.signals import PLANT_STATE, signals
    scenario = paper_scenario("paper_sim2")
    scenario.simulation.mode = mode
    diagram = build_diagram(scenario)
    names = [signal.name for signal in signals(mode == "contact")]
    assert list(diagram.loggers) == names + ([PLANT_STATE] if mode == "contact" else [])
    exported = {diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())}
    assert set(names) <= exported
    assert set(names) <= {field.name for field in fields(SimulationResult)}
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    assert all(f"`{name}`" in readme for name in names)



@pytest.mark.parametrize("mode", ["kinematic", "contact"])
def test_every_signal_is_named_as_the_port_it_is_logged_from(paper_scenario, mode):
    """One name per signal: each planner signal the diagram logs and exports is the planner's
    output port of that name (its value, at the start of a run, is that port's)."""
    scenario = paper_scenario("paper_sim2")
    scenario.simulation.mode = mode
    diagram = build_diagram(scenario)
    context = diagram.CreateDefaultContext()
    planner_context = diagram.planner.GetMyContextFromRoot(context)
    from_planner = [name for name in diagram.loggers if diagram.planner.HasOutputPort(name)]
    assert {"velocity_command", "acceleration", "stability_twists", "predicted_stability_twists", "zmp", "margin",
            "replan", "status", "end_effector_desired_position"} <= set(from_planner)
    for name in from_planner:
        np.testing.assert_array_equal(diagram.GetOutputPort(name).Eval(context),
                                      diagram.planner.GetOutputPort(name).Eval(planner_context), err_msg=name)
    assert not np.allclose(diagram.GetOutputPort("stability_twists").Eval(context),
                           diagram.GetOutputPort("predicted_stability_twists").Eval(context))


@pytest.mark.parametrize("angle, wrapped", [(180.0, 180.0), (-180.0, 180.0), (540.0, 180.0), (-203.513, 156.487),
                                            (195.85, -164.15), (0.0, 0.0), (-179.9, -179.9), (720.5, 0.5)])
def test_the_summary_s_heading_is_wrapped_to_the_half_open_circle(angle, wrapped):
    from stc_drake.simulation.run import wrapped_degrees
    assert wrapped_degrees(angle) == pytest.approx(wrapped, abs=1e-9)
