"""The benchmark's machinery (its timings are reported by `stc-drake bench`, never asserted)."""

import json
import re

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from stc_drake.config.planner import PathConfig
from stc_drake.config.robot import ObstacleConfig
from stc_drake.geometry.support_polygon import SupportPolygon
from stc_drake.robots.synthetic import regular_support_polygon, synthetic_robot_urdf
from stc_drake.tools import bench, bench_replays, cli


@pytest.fixture
def short_scenario(paper_scenario):
    scenario = paper_scenario("paper_sim2")
    scenario.path = PathConfig(duration=1.0, displacement=[0.05, 0.0, 0.0], lift=0.01)
    return scenario


@pytest.mark.slow
def test_benchmark_leaves_out_the_compiled_calls_it_cannot_time(short_scenario):
    """With OSQP as the controller's solver, every figure but the compiled calls' (DAQP's)."""
    short_scenario.controller.solver = "osqp"
    assert not bench_replays.compiled_calls_timeable(short_scenario)
    figures = bench.benchmark_scenario(short_scenario, runs=1)
    assert "compiled_calls" not in figures and "least_compiled_calls_over_differential_ik" not in figures
    assert figures["controller"]["median_us"] > 0
    report = bench.format_report({"scenarios": {"pushed": figures}, "peak_memory_mb": 1.0})
    assert re.search(r"compiled calls alone, least \(µs\) +—", report)


@pytest.mark.slow
@pytest.mark.parametrize("log_ratio", [1.0, 0.5, 2.0])
def test_benchmark_of_a_scenario_reports_every_figure(short_scenario, log_ratio):
    """Whatever the scenario's log period, the replays see every control period."""
    short_scenario.log_period = log_ratio * short_scenario.controller.period
    assert bench_replays.compiled_calls_timeable(short_scenario)
    figures = bench.benchmark_scenario(short_scenario, runs=1)
    for part in ("controller", "monitor", "differential_ik", "compiled_calls"):
        assert 0 < figures[part]["median_us"] <= figures[part]["p95_us"]
        assert 0 < figures[part]["least_median_us"] <= figures[part]["least_p95_us"]
    assert figures["least_controller_over_differential_ik"] == pytest.approx(
        figures["controller"]["least_median_us"] / figures["differential_ik"]["least_median_us"])
    assert figures["least_compiled_calls_over_differential_ik"] == pytest.approx(
        figures["compiled_calls"]["least_median_us"] / figures["differential_ik"]["least_median_us"])
    assert figures["control_periods"] == 51
    assert figures["real_time_factor"] == pytest.approx(1.0 / figures["simulation_wall_s"])
    assert figures["periods_not_ok"] == 0
    contact = figures["contact"]
    assert contact["simulated_s"] == pytest.approx(1.0 + short_scenario.simulation.hold)
    assert contact["real_time_factor"] == pytest.approx(contact["simulated_s"] / contact["wall_s"])
    assert contact["tipped"] is False
    assert contact["held_wall_s"] > 0
    assert contact["planner_share"] == pytest.approx(contact["wall_s"] / contact["held_wall_s"] - 1.0)
    assert contact["replayed_wall_s"] > 0
    assert contact["planner_share_of_motion"] == pytest.approx(contact["wall_s"] / contact["replayed_wall_s"] - 1.0)
    assert set(figures["controller_by_status"]) == {"OK"}


@pytest.mark.slow
def test_replay_reproduces_the_simulation(paper_scenario):
    """The replayed controller updates must give the simulated commands, or timing them means nothing."""
    from stc_drake.simulation.diagram import build_diagram
    diagram = build_diagram(paper_scenario("paper_sim1"))
    _, result = bench_replays.simulation_times(diagram, 1)
    result.velocity_command[200] += 0.01  # a command the controller did not give
    with pytest.raises(RuntimeError, match="period 199"):
        bench_replays.controller_update_times(diagram, result)


@pytest.mark.parametrize("name, copies", [("paper_sim2", True), ("paper_sim2", False),
                                           pytest.param("tiago_reach", True, marks=pytest.mark.slow)])
def test_compiled_calls_solve_each_periods_own_program(short_scenario, paper_scenario, monkeypatch, name, copies):
    """The DAQP solve timed in each period is of the main program the controller solved there:
    its command is the logged one, in every period (all OK); with the robot's copies, and
    without them (the products' rate call by call)."""
    from stc_drake.planning.dense_qp import DaqpModel
    from stc_drake.robots.robot_model import RobotModel
    from stc_drake.simulation.diagram import build_diagram
    scenario = short_scenario if name == "paper_sim2" else paper_scenario(name)
    scenario.log_period = scenario.controller.period
    if not copies:  # as for a robot whose joints cannot be copied
        monkeypatch.setattr(RobotModel, "copies", property(lambda robot: None))
    diagram = build_diagram(scenario)
    assert (diagram.controller.qp.robot.copies is None) != copies
    _, result = bench_replays.simulation_times(diagram, 1)
    solutions = []
    solve = DaqpModel.daqp_solve
    monkeypatch.setattr(DaqpModel, "daqp_solve", lambda model, **kwargs: solutions.append(solve(model, **kwargs)[0]))
    times = bench_replays.compiled_call_times(diagram, result)
    periods = result.t.size - 1
    assert times.shape == (periods,) and np.all(times > 0)
    assert len(solutions) == periods and np.all(result.periods_by_status[1:] == 0)
    nv = result.velocity_command.shape[1]
    commands = np.array([x[:nv] for x in solutions])
    np.testing.assert_allclose(commands, result.velocity_command[1:], rtol=0, atol=1e-8)


@pytest.mark.parametrize("change, named", [
    ({"obstacles": [ObstacleConfig(name="post", shape="cylinder", size=[0.05, 1.0], position=[3.0, 3.0, 0.5])]},
     "1 obstacle"),
    ({"external_force": [0.0, 0.0, -5.0]}, "external force [0.0, 0.0, -5.0]"),
    ({"solver": "osqp"}, "solver 'osqp'")])
def test_compiled_calls_refuse_calls_they_do_not_time(short_scenario, change, named):
    """Obstacles and an external force add Drake calls, and OSQP another solver: refused by name."""
    from stc_drake.simulation.diagram import build_diagram
    for key, value in change.items():
        setattr(short_scenario.controller if key == "solver" else short_scenario, key, value)
    diagram = build_diagram(short_scenario)
    with pytest.raises(ValueError, match=re.escape(named)):
        bench_replays.compiled_call_times(diagram, None)


def test_percentiles_summarise_each_run_and_each_periods_least_over_the_runs():
    """Two replays of three periods: each run's median (3 and 5) and p95, their medians; and
    each period's least over the runs (1, 2, 3), its median and p95."""
    runs = [np.array([1.0, 10.0, 3.0]), np.array([5.0, 2.0, 7.0])]
    figures = bench.percentiles(runs)
    assert figures["median_us"] == 4.0
    assert figures["p95_us"] == pytest.approx(0.5 * (np.percentile(runs[0], 95) + np.percentile(runs[1], 95)))
    assert figures["least_median_us"] == 2.0
    assert figures["least_p95_us"] == pytest.approx(2.9)


def test_status_costs_are_the_median_of_each_status_over_the_runs():
    """Two runs of four periods, OK, relaxed, OK, safe stop: each status's median within a run,
    then the median of those over the runs."""
    runs = [np.array([1.0, 10.0, 3.0, 7.0]), np.array([5.0, 30.0, 7.0, 9.0])]
    statuses = [0, 1, 0, 2]
    assert bench.status_costs(runs, statuses) == {"OK": 4.0, "TASK_RELAXED": 20.0, "SAFE_STOP": 8.0}


def test_least_status_costs_take_each_periods_least_over_the_runs_first():
    """The same runs: each period's least (1, 10, 3, 7), then each status's median; the OK
    periods' median of 2 divides the others."""
    runs = [np.array([1.0, 10.0, 3.0, 7.0]), np.array([5.0, 30.0, 7.0, 9.0])]
    least = bench.least_status_costs(runs, [0, 1, 0, 2])
    assert least == {"OK": 2.0, "TASK_RELAXED": 10.0, "SAFE_STOP": 7.0}
    assert bench.over_ok(least) == {"OK": 1.0, "TASK_RELAXED": 5.0, "SAFE_STOP": 3.5}
    assert bench.over_ok({"SAFE_STOP": 7.0}) == {}


def test_holonomic_surrogate_tracks_the_same_task(short_scenario):
    plant, frame, params = bench_replays.holonomic_surrogate(short_scenario)
    assert plant.num_velocities() == 3 + 2 + 3
    base = plant.GetJointByName("planar_base").velocity_start()
    lower, upper = params.get_joint_velocity_limits()
    np.testing.assert_allclose(upper[base:base + 3], [0.4, 0.4, 0.4 / 0.12])
    np.testing.assert_allclose(lower[base:base + 3], [-0.4, -0.4, -0.4 / 0.12])
    assert frame.name() == "end_effector"


@pytest.mark.parametrize("joints", [1, 3, 5, 7])
def test_synthetic_arm_keeps_the_reference_reach_and_mass(joints, tmp_path):
    model = tmp_path / "arm.urdf"
    model.write_text(synthetic_robot_urdf(joints))
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(file_name=str(model))
    plant.Finalize()
    assert plant.num_velocities() == 6 + 2 + joints
    context = plant.CreateDefaultContext()
    reach = plant.GetFrameByName("end_effector").CalcPoseInWorld(context).translation()[2]
    assert reach == pytest.approx(0.05 + 0.20 + 0.60 if joints > 1 else 0.25)
    arm_mass = plant.CalcTotalMass(context) - 10.23 - 0.4
    assert arm_mass == pytest.approx(2.321 + 2.15 + 2.923)


@pytest.mark.parametrize("vertices", range(3, 9))
def test_regular_support_polygons_are_valid(vertices):
    polygon = SupportPolygon(regular_support_polygon(vertices))
    assert polygon.vertex_count == vertices
    assert polygon.margin((-0.035, 0.0)) == pytest.approx(0.13 * np.cos(np.pi / vertices))


@pytest.mark.slow
def test_bench_command_writes_json(tmp_path, capsys, monkeypatch):
    short = PathConfig(duration=0.5, displacement=[0.02, 0.0, 0.0], lift=0.0)
    original = cli.load_scenario

    def load_short(path):
        scenario = original(path)
        scenario.path = short
        return scenario
    monkeypatch.setattr(cli, "load_scenario", load_short)
    out = tmp_path / "bench.json"
    assert cli.main(["bench", "--runs", "1", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    assert set(figures["scenarios"]) == {"paper_sim1", "paper_sim2", "tiago_reach"}
    assert figures["scenarios"]["tiago_reach"]["controller"]["median_us"] > 0
    assert figures["peak_memory_mb"] > 0
    statuses = {entry["scenario"]: entry for entry in figures["statuses"]}
    assert set(statuses) == set(bench.STATUS_SCENARIOS)
    into = statuses["obstacle_course:into"]
    assert set(into["periods"]) == {"OK", "TASK_RELAXED", "SAFE_STOP"}
    assert into["over_ok"]["TASK_RELAXED"] == pytest.approx(into["median_us"]["TASK_RELAXED"] / into["median_us"]["OK"])
    assert into["least_over_ok"]["SAFE_STOP"] == pytest.approx(
        into["least_median_us"]["SAFE_STOP"] / into["least_median_us"]["OK"])
    report = capsys.readouterr().out
    assert "controller update median" in report and "planner's share of contact wall" in report
    assert "TASK_RELAXED" in report
    assert "compiled calls alone, least (µs)" in report and "least (µs)" in report


def test_the_python_calls_a_period_makes_are_the_calls_of_its_update(short_scenario):
    """`python_calls_per_period` (cProfile's count) against the calls a profile hook of Python's
    own sees in the same updates, Python functions and C functions alike: both see every call,
    so the counts agree to a call a period, where the replay's harness alone would add tens (and
    pstats' table, which merges the functions that share a file, line and name, lost a dozen)."""
    import sys

    from stc_drake.planning.path import end_effector_path
    from stc_drake.simulation.diagram import build_diagram
    short_scenario.log_period = short_scenario.controller.period
    diagram = build_diagram(short_scenario)
    _, result = bench_replays.simulation_times(diagram, 1)
    controller = diagram.controller
    path = end_effector_path(short_scenario.path, result.end_effector_desired_position[0])
    context = controller.CreateDefaultContext()
    calls = [0]

    def hook(frame, event, argument):
        calls[0] += event in ("call", "c_call")
    bench_replays.controller_update_times(diagram, result)  # once-only work (a lazy import) before either count
    for k in range(result.t.size - 1):
        context.SetTime(result.t[k])
        controller.get_configuration_input_port().FixValue(context, result.configuration[k])
        controller.get_end_effector_desired_position_input_port().FixValue(context,
                                                                           result.end_effector_desired_position[k])
        controller.get_end_effector_desired_velocity_input_port().FixValue(context, path.velocity(result.t[k]))
        controller.set_previous_command(context, result.velocity_command[k])
        sys.setprofile(hook)
        controller.EvalUniquePeriodicDiscreteUpdate(context)
        sys.setprofile(None)  # a C call the hook sees, once a period
    by_hook = calls[0] / (result.t.size - 1) - 1
    counted = bench_replays.python_calls_per_period(diagram, result)
    assert counted == pytest.approx(by_hook, abs=1.0) and 50 < counted < 2000
