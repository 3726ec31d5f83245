"""The benchmark: every planner on the same draws, rows that agree with the physics, a summary
that counts them, a report that opens offline, a rerun that resumes, and bad specs named before
any run; a planner of one's own runs as ours do."""

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from stc_drake.config.loading import load_scenario
from stc_drake.errors import SweepError
from stc_drake.simulation.run import simulate
from stc_drake.tools.benchmark import COLUMNS, SUMMARY_COLUMNS, benchmark_figures, check_own_planners
from stc_drake.tools.benchmark_spec import expand_benchmark, load_benchmark_spec, parse_benchmark_spec
from stc_drake.tools.cli import main
from stc_drake.tools.sweep_spec import scenario_digest, scenario_text
from stc_drake.tools.sweep_variants import WILSON_Z

HERE = Path(__file__).parent
OWN = "own_planner:add_resolved_rate_planner"
NAMED = ("viable", "one_step", "static")  # the named planners with stability rows


def _table(path):
    with path.open(newline="", encoding="utf-8") as stream:
        return list(csv.DictReader(stream))


@pytest.mark.slow
def test_the_smoke_benchmark_runs_every_planner_on_the_same_draws(tmp_path, capsys):
    pytest.importorskip("dask.distributed")
    out = tmp_path / "smoke"
    assert main(["benchmark", "benchmark_smoke", "--out", str(out), "--workers", "2"]) == 0
    rows = _table(out / "runs.csv")
    assert list(rows[0]) == COLUMNS and len(rows) == 8 and not any(row["error"] for row in rows)
    for row in rows:  # simulation 2's start, with no fault of the masses: the planner's own margin at rest
        assert float(row["true_start_margin_m"]) == pytest.approx(0.0183, abs=3e-4)
    for fault in ("none", "push"):
        group = [row for row in rows if row["fault"] == fault]
        assert [row["planner"] for row in group] == ["viable", "one_step", "static", "none"]
        assert len({(row["values"], row["seed"]) for row in group}) == 1  # the same draw for every planner
        assert len({row["scenario_hash"] for row in group}) == 4
    for row in rows:
        tipped, done = row["tipped"] == "true", row["done"] == "true"
        # Simulation 2 without the STC tips on contact physics (as in the paper); with any of the
        # stability planners the robot stands and ends its path.
        assert tipped == (row["planner"] == "none") and done == (row["planner"] != "none"), row["planner"]
        if done:
            assert float(row["final_tracking_error_m"]) <= 0.010
        if tipped:
            assert float(row["max_tilt_deg"]) > 5.0 and float(row["min_margin_m"]) < 0.0
        assert (row["first_lift_off_s"] == "") == (float(row["lifted_time_s"]) == 0.0)
        assert 0.0 <= float(row["relaxed_fraction"]) + float(row["stopped_fraction"]) <= 1.0
        assert float(row["update_p50_ms"]) <= float(row["update_p99_ms"]) <= float(row["update_max_ms"])
        period = 0.02
        assert float(row["update_p99_over_period"]) == pytest.approx(1e-3 * float(row["update_p99_ms"]) / period)
        assert len(json.loads(row["acceleration_rms"])) == 5  # one per wheel and arm joint

    summary = _table(out / "summary.csv")
    assert list(summary[0]) == SUMMARY_COLUMNS and len(summary) == 8
    for entry in summary:
        runs = [row for row in rows if row["planner"] == entry["planner"] and row["fault"] == entry["fault"]]
        assert int(entry["runs"]) == len(runs) == 1
        assert int(entry["tipped"]) == sum(row["tipped"] == "true" for row in runs)
        # One of one: the Wilson interval of 1/1 is [1/(1 + z²), 1], of 0/1 [0, z²/(1 + z²)].
        edge = 1.0 / (1.0 + WILSON_Z ** 2)
        expected = (edge, 1.0) if entry["planner"] == "none" else (0.0, 1.0 - edge)
        assert (float(entry["tip_low"]), float(entry["tip_high"])) == pytest.approx(expected)

    page = (out / "report.html").read_text(encoding="utf-8")
    assert page.count("data:image/png;base64,") == 3
    assert "src='http" not in page and 'src="http' not in page and "<link" not in page  # it opens offline
    markdown = (out / "report.md").read_text(encoding="utf-8")
    for name in ("tip_rates", "price_of_safety", "margins"):
        assert f"({name}.png)" in markdown and (out / f"{name}.png").stat().st_size > 10_000
    worst = [row for row in rows if row["planner"] == "none"]
    for row in worst:  # each worst run's scenario is the run's own, to the digit
        path = out / "worst" / f"{row['scenario_hash']}.yaml"
        assert f"stc-drake simulate {path} --out {out / 'worst' / row['scenario_hash']}" in markdown
        assert scenario_digest(load_scenario(path)) == row["scenario_hash"]

    capsys.readouterr()
    assert main(["benchmark", "benchmark_smoke", "--out", str(out), "--workers", "1"]) == 0
    assert "8 already in" in capsys.readouterr().out and len(_table(out / "runs.csv")) == 8


def _spec(**changes):
    spec = {"planners": [{"name": "viable"}],
            "scenarios": [{"name": "sim2", "scenario": "paper_sim2",
                           "parameters": [{"key": "path.duration", "values": [2.0]}]}],
            "faults": [{"name": "none"}]}
    spec.update(changes)
    return spec


@pytest.mark.parametrize("spec, message", [
    ({}, "empty"),
    (_spec(planners=[{"name": "bogus"}]), "unknown planner 'bogus'"),
    (_spec(planners=[{"name": "v", "planner": "viable", "colour": 1}]), "unknown key 'colour'"),
    (_spec(faults=[{"name": "mass", "parameters": [{"key": "payload.mass", "uniform": [0, 1]}]}]),
     "payload.mass is no fault"),
    (_spec(faults=[{"name": "floor", "parameters": [{"key": "simulation.faults.friction", "values": [0.3, 0.5]}]}]),
     "draws its values"),
    (_spec(scenarios=[]), "'scenarios' must be a non-empty list"),
    (_spec(planners=[{"name": "none"}, {"name": "none", "planner": "viable"}]), "share a name"),
])
def test_a_malformed_spec_is_named(spec, message):
    with pytest.raises(SweepError, match=message):
        parse_benchmark_spec(spec)


def test_a_planner_set_to_kinematic_mode_is_named_before_any_run(tmp_path):
    spec = parse_benchmark_spec(_spec(planners=[{"name": "k", "planner": "viable",
                                                 "overrides": {"simulation.mode": "kinematic"}}]))
    with pytest.raises(SweepError, match="k on sim2 under none: simulation.mode is 'kinematic'"):
        expand_benchmark(spec, tmp_path)


def test_a_fault_range_outside_its_field_is_named_before_any_run(tmp_path):
    spec = parse_benchmark_spec(_spec(faults=[{"name": "floor", "parameters": [
        {"key": "simulation.faults.friction", "uniform": [-0.5, 0.5]}]}]))
    with pytest.raises(SweepError, match=r"fault class floor: simulation.faults.friction = -0.5 lies outside"):
        expand_benchmark(spec, tmp_path)


@pytest.mark.parametrize("planner, message", [
    ("no_such_module:add_planner", "cannot import no_such_module"),
    ("own_planner:no_such_function", "has no function no_such_function"),
    ("own_planner:add_portless_planner", "lacks input velocity"),
])
def test_a_planner_of_ones_own_that_is_no_planner_is_named_before_any_run(planner, message, tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(HERE))
    spec = parse_benchmark_spec(_spec(planners=[{"name": "mine", "planner": planner}]))
    with pytest.raises(SweepError, match=f"planner mine: .*{message}"):
        check_own_planners(expand_benchmark(spec, tmp_path))


@pytest.mark.slow
def test_a_planner_of_ones_own_runs_as_the_named_ones_do(monkeypatch):
    """The resolved-rate planner of tests/tools/own_planner.py in an StcPlanner: it tracks
    simulation 2's path, its statuses are counted once a period, its predicted twists are the
    monitor's, and the benchmark's task runs it on contact physics, its updates not timed."""
    monkeypatch.syspath_prepend(str(HERE))
    scenario = load_scenario("paper_sim2", overrides=[f"controller.planner={OWN}"])
    result = simulate(scenario)
    assert np.max(result.tracking_error()) < 0.010  # resolved rate within the limits, kinematic
    counts = result.periods_by_status
    periods = round(scenario.path.duration / scenario.controller.period)
    assert counts[0] == np.sum(counts) and periods - 1 <= np.sum(counts) <= periods
    np.testing.assert_array_equal(result.predicted_stability_twists, result.stability_twists)
    assert result.binding_families == ()
    contact = load_scenario("paper_sim2", overrides=[f"controller.planner={OWN}", "simulation.mode=contact",
                                                     "path.duration=4.0"])
    figures = benchmark_figures(scenario_text(contact))
    assert figures["error"] == "" and figures["update_p99_ms"] is None and figures["solver_fallbacks"] is None
    assert math.isfinite(figures["min_margin_m"]) and figures["relaxed_fraction"] == 0.0


def test_the_bundled_benchmarks_expand_and_check(tmp_path):
    smoke = expand_benchmark(load_benchmark_spec("benchmark_smoke"), tmp_path)
    assert len(smoke) == 8 and {run.planner for run in smoke} == {"viable", "one_step", "static", "none"}
    spec = load_benchmark_spec("benchmark_tipover")
    draws = sum(family.samples for family in spec.scenarios)  # no family has a grid
    assert draws * len(spec.faults) * len(spec.planners) >= 600
    # Every family under every fault class, once, for three of the planners (the whole suite
    # takes a while to expand; its draws are these, more of them).
    once = tuple(dataclasses.replace(family, samples=1) for family in spec.scenarios)
    three = tuple(planner for planner in spec.planners if planner.name in ("viable", "viable_declared", "none"))
    few = dataclasses.replace(spec, scenarios=once, planners=three)
    runs = expand_benchmark(few, tmp_path)
    assert len(runs) == len(spec.scenarios) * len(spec.faults) * 3
    assert all(run.scenario_config.simulation.mode == "contact" for run in runs)
    reach = [run for run in runs if run.scenario == "reach_driving"]
    assert len({run.values["generator.vertices"] for run in reach}) >= 3
    assert all(run.values["generator.vertices"] in range(3, 9) for run in reach)
    assert all(0.005 <= run.values["controller.period"] <= 0.05 for run in reach)
    declared = [run for run in runs if run.planner == "viable_declared" and run.fault == "floor"]
    assert {run.scenario_config.controller.traction.friction for run in declared} == {0.5}
    told_nothing = [run for run in runs if run.planner == "viable" and run.fault == "floor"]
    assert {run.scenario_config.controller.traction.friction for run in told_nothing} == {0.6}
    assert {run.scenario_config.controller.planner for run in runs if run.planner == "none"} == {"none"}


@pytest.mark.parametrize("vertices", [4, 5, 8])
def test_the_caster_robot_stands_on_the_polygon_it_is_generated_for(vertices, tmp_path):
    """The generator's model: its support polygon, read from the model's ground contacts, is
    `caster_polygon`'s; it is convex and clockwise, its vertices on the circle through the wheels'
    contacts, and contact mode finds a collision shape at each."""
    from stc_drake.robots.model_files import load_robot
    from stc_drake.robots.synthetic import CASTER_CIRCLE_CENTRE, caster_polygon
    from stc_drake.simulation.contact_robot import support_keys
    from stc_drake.tools.benchmark_scenarios import caster_robot

    scenario = caster_robot(tmp_path, vertices)
    robot = load_robot(scenario)
    expected = np.array(caster_polygon(vertices))
    np.testing.assert_allclose(robot.polygon.vertices, expected, atol=1e-6)
    radii = np.linalg.norm(expected[:, :2] - CASTER_CIRCLE_CENTRE, axis=1)
    np.testing.assert_allclose(radii, radii[0])
    edges = np.diff(np.vstack([expected, expected[:1]])[:, :2], axis=0)
    turns = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    assert np.all(turns < 0)  # clockwise seen from above, strictly convex
    assert len(support_keys(robot)) == vertices


def test_a_controller_of_ones_own_without_its_ports_is_named(robot):
    from pydrake.systems.framework import LeafSystem

    from stc_drake import ControllerConfig, StcPlanner

    half = LeafSystem()
    half.set_name("half")
    half.DeclareVectorInputPort("configuration", robot.configuration_size)
    half.DeclareVectorInputPort("end_effector_desired_position", 3)
    for name in ("velocity_command", "acceleration"):
        half.DeclareVectorOutputPort(name, 5, lambda context, output: output.SetZero())
    with pytest.raises(ValueError, match="'half' lacks input end_effector_desired_velocity, output status"):
        StcPlanner(robot, ControllerConfig(), duration=1.0, controller=half)
    with pytest.raises(ValueError, match="a recipe or a controller of your own, not both"):
        StcPlanner(robot, ControllerConfig(), duration=1.0, controller=half, recipe=[])


@pytest.mark.slow
@pytest.mark.parametrize("payload", [1.0, 3.0])
def test_the_true_start_margin_is_the_heavier_robots_at_rest(payload):
    """A payload the planner is not told of, in the contact plant: the true robot's margin at its
    settled start equals the planner's own at q(0) for a robot that carries it (`resolve`),
    within the settling's sinking into the ground (0.2 mm); 3 kg at simulation 2's start puts the
    centre of mass outside."""
    from stc_drake.simulation.diagram import build_diagram
    from stc_drake.simulation.resolve import resolve
    from stc_drake.tools.benchmark_metrics import true_start_margin

    unannounced = load_scenario("paper_sim2", overrides=["simulation.mode=contact",
                                                         f"simulation.faults.payload_mass={payload}"])
    carried = resolve(load_scenario("paper_sim2", overrides=[f"payload.mass={payload}"])).initial_margin
    assert true_start_margin(build_diagram(unannounced)) == pytest.approx(carried, abs=2e-4)
    assert (carried < 0) == (payload == 3.0)


def test_a_run_that_raises_is_a_row_with_its_error():
    """A contact run whose polygon has a vertex no collision shape stands on raises when its
    diagram is built: the task gives the error, named, and its wall time, and no figures."""
    polygon = "[[0.07, -0.12, -0.1], [-0.3, 0.0, -0.1], [0.07, 0.12, -0.1]]"
    scenario = load_scenario("paper_sim2", overrides=["simulation.mode=contact", f"robot.support_polygon={polygon}"])
    figures = benchmark_figures(scenario_text(scenario))
    assert figures["error"].startswith("ScenarioError: ") and "vertex 2" in figures["error"]
    assert figures["wall_s"] > 0 and "tipped" not in figures


def _made_up_run():
    """A contact run's result of 101 samples at 10 ms, made up so that every figure is known:
    support 2 under 1 N from 0.30 s to 0.50 s, the margin within δ = 2 mm from 0.60 to 0.70 s, the
    left wheel sliding at 20 mm/s from 0.20 to 0.40 s, an actuator at its limit in 5 samples, the
    hand off by 1 mm but for 10 samples 11 mm off, and 10 of 100 periods relaxed, 5 stopped."""
    from stc_drake.simulation.run import SimulationResult

    t = np.linspace(0.0, 1.0, 101)
    n, zeros = t.size, np.zeros((t.size, 5))
    forces = np.full((n, 3), 30.0)
    forces[30:50, 1] = 0.5
    margin = np.full(n, 0.02)
    margin[60:70] = 0.001
    slip = np.zeros((n, 2))
    slip[20:40, 0] = 0.02
    torques = np.zeros((n, 5))
    torques[80:85, 2] = 10.0
    error = np.full(n, 0.001)
    error[90:100] = 0.011
    desired = np.zeros((n, 3))
    hand = np.column_stack([error, np.zeros(n), np.zeros(n)])
    return SimulationResult(
        t=t, configuration=np.zeros((n, 6)), velocity_command=zeros, acceleration=zeros,
        stability_twists=np.full((n, 3), -1.0), predicted_stability_twists=np.full((n, 3), -1.0),
        zmp=np.zeros((n, 2)), margin=margin, replan=np.zeros(n), end_effector_position=hand,
        end_effector_desired_position=desired, status=np.zeros(n), wheel_angles=np.zeros((n, 2)),
        static_margin=np.full(n, 0.02), periods_by_status=np.array([85, 10, 5, 0, 0, 0]), normal_forces=forces,
        centre_of_pressure=np.zeros((n, 2)), tilt=np.full(n, np.radians(0.5)), wheel_slip=slip,
        joint_torques=torques, effort_limits=np.full(5, 10.0), tipped=False, control_period=0.01, path_duration=1.0)


def test_the_run_figures_are_those_of_a_run_made_up_to_have_them():
    from stc_drake.tools.benchmark_metrics import UpdateTimes, run_metrics

    updates = UpdateTimes()
    updates.seconds, updates.fallbacks = list(np.linspace(0.001, 0.002, 100)), 3
    figures = run_metrics(_made_up_run(), zmp_margin=0.002, updates=updates)
    assert figures["first_lift_off_s"] == pytest.approx(0.30)
    assert figures["lifted_time_s"] == pytest.approx(0.20)  # to the first loaded sample after it
    assert figures["near_edge_time_s"] == pytest.approx(0.10) and figures["min_margin_m"] == 0.001
    assert figures["max_slip_speed_m_s"] == 0.02 and figures["slipping_time_s"] == pytest.approx(0.20)
    # 20 mm/s for 0.2 s, its trapezoids' two ramps of half a sample each adding one sample's worth.
    assert figures["slid_distance_m"] == pytest.approx(0.02 * 0.20)
    assert figures["saturated_fraction"] == pytest.approx(5 / 101)
    assert figures["tracking_rmse_m"] == pytest.approx(np.sqrt((91 * 0.001 ** 2 + 10 * 0.011 ** 2) / 101))
    worst = np.sort(np.r_[np.full(91, 0.001), np.full(10, 0.011)])[-11:]  # ⌈10 % of 101⌉ samples
    assert figures["worst_10pc_tracking_error_m"] == pytest.approx(np.mean(worst))
    assert figures["max_tracking_error_m"] == 0.011 and figures["final_tracking_error_m"] == 0.001
    assert figures["done"] and not figures["tipped"] and figures["max_tilt_deg"] == pytest.approx(0.5)
    assert (figures["relaxed_fraction"], figures["stopped_fraction"]) == (0.10, 0.05)
    assert figures["solver_fallbacks"] == 3
    assert figures["update_max_ms"] == pytest.approx(2.0)
    assert figures["update_p99_over_period"] == pytest.approx(np.percentile(updates.seconds, 99) / 0.01)
