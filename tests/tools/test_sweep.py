"""Sweeps on Dask: rows equal single runs, resuming skips what is there, bad specs fail
before any task, and a run that raises leaves an error row."""

import numpy as np
import pytest

from stc_drake.errors import SweepError
from stc_drake.simulation.run import simulate
from stc_drake.tools.sweep import FIGURES, LOOPBACK_DASHBOARD, read_table, run_sweep
from stc_drake.tools.sweep_map import draw_map
from stc_drake.tools.sweep_spec import parse_spec

pytestmark = pytest.mark.slow

distributed = pytest.importorskip("dask.distributed")

SPEC = {"scenario": "paper_sim2", "parameters": [
    {"key": "initial_heading_deg", "linspace": [0, 270, 4]},
    {"key": "path.duration", "values": [1.0, 2.0, 3.0]}]}


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=LOOPBACK_DASHBOARD)
    with distributed.Client(cluster) as client:
        yield client
    cluster.close()


class CountingClient:
    """A Dask client that counts the tasks submitted to it."""

    def __init__(self, client):
        self.client, self.submitted = client, 0

    def submit(self, *args, **kwargs):
        self.submitted += 1
        return self.client.submit(*args, **kwargs)


def test_every_row_equals_the_same_scenario_run_alone(client, tmp_path):
    spec = parse_spec(SPEC)
    report = run_sweep(spec, tmp_path, client=client)
    assert (report.runs, report.submitted, report.failed) == (12, 12, 0)
    rows = read_table(tmp_path / "runs.csv")
    assert len(rows) == 12 and len({row["scenario_hash"] for row in rows}) == 12
    from stc_drake.tools.sweep_spec import expand
    by_hash = {run.digest: run for run in expand(spec)}
    for row in rows:
        run = by_hash[row["scenario_hash"]]
        assert float(row["initial_heading_deg"]) == run.values["initial_heading_deg"]
        alone = simulate(run.scenario)
        summary = alone.summary()
        for column, name in FIGURES.items():
            expected = int(alone.periods_by_status[0]) if name == "ok_periods" else summary[name]
            cell = row[column] == "true" if isinstance(expected, bool) else float(row[column])
            assert cell == expected, column  # exactly: the cells hold every digit, in SI units
        assert float(row["min_margin_m"]) == summary["min_margin"] and 0.0 < summary["min_margin"] < 0.05
        assert row["error"] == ""
    assert draw_map(spec, rows, tmp_path / "map.png").drawn and (tmp_path / "map.png").stat().st_size > 10_000


def test_a_rerun_submits_only_the_rows_the_table_lacks(client, tmp_path):
    spec = parse_spec(SPEC)
    run_sweep(spec, tmp_path, client=client)
    table = tmp_path / "runs.csv"
    lines = table.read_text().splitlines(keepends=True)
    complete = {row["scenario_hash"]: row for row in read_table(table)}
    # As if interrupted: five rows written, and a sixth cut off mid-line.
    table.write_text("".join(lines[:6]) + lines[6][:25])
    counting = CountingClient(client)
    report = run_sweep(spec, tmp_path, client=counting)
    assert (report.present, report.submitted, counting.submitted) == (5, 7, 7)
    rows = read_table(table)
    assert sorted(row["scenario_hash"] for row in rows) == sorted(complete)
    for row in rows:
        assert {k: v for k, v in row.items() if k != "wall_s"} == \
            {k: v for k, v in complete[row["scenario_hash"]].items() if k != "wall_s"}
    again = CountingClient(client)
    assert run_sweep(spec, tmp_path, client=again).submitted == 0 and again.submitted == 0
    # Interrupted before its first row: a header alone, and a rerun that writes every row once.
    table.write_text(lines[0])
    assert run_sweep(spec, tmp_path, client=client).submitted == 12
    assert len(read_table(table)) == 12 and table.read_text().count("scenario_hash") == 1


# The columns of a table written before its columns carried their units, each in the unit it has now.
UNITLESS = {"max_u_n_m": "max_u", "min_margin_m": "min_margin", "final_static_margin_m": "final_static_margin",
            "max_tracking_error_m": "max_tracking_error", "final_tracking_error_m": "final_tracking_error",
            "wheel_acceleration_rms_rad_s2": "wheel_acceleration_rms", "min_normal_force_n": "min_normal_force",
            "max_wheel_slip_m_s": "max_wheel_slip", "min_true_state_margin_m": "min_true_state_margin"}


def test_a_table_without_units_in_its_columns_resumes_under_the_names_with_them(client, tmp_path):
    """The header names each column's unit, and a table written before it did (the same numbers,
    in metres) resumes: none of its runs again, its columns renamed, its cells kept."""
    spec = parse_spec({"scenario": "paper_sim2", "parameters": [{"key": "path.duration", "values": [1.0, 2.0]}]})
    run_sweep(spec, tmp_path, client=client)
    table = tmp_path / "runs.csv"
    header, rows = table.read_text().split("\n", 1)
    assert header.startswith("path.duration,scenario_hash,max_u_n_m,min_margin_m,final_static_margin_m,")
    complete = read_table(table)
    old_header = ",".join(UNITLESS.get(name, name) for name in header.split(","))
    table.write_text(old_header + "\n" + rows)
    counting = CountingClient(client)
    assert run_sweep(spec, tmp_path, client=counting).present == 2 and counting.submitted == 0
    assert table.read_text().split("\n", 1)[0] == header and read_table(table) == complete
    assert all(0.0 < float(row["min_margin_m"]) < 0.05 for row in complete)  # 18.3 mm at the start: metres


@pytest.mark.parametrize("parameter, message", [
    ({"key": "controller.stabilty_weight", "values": [0.1]}, "stabilty_weight: unknown key; did you mean"),
    ({"key": "path.duration", "values": [2.0, -1.0]}, r"path.duration = -1.0: path.duration must be positive"),
    ({"key": "initial_arm_deg[5]", "values": [10.0]}, r"initial_arm_deg\[5\]: 'initial_arm_deg' is no list"),
    ({"key": "log_period", "linspace": [0.02, 0.0, 3]}, "log_period = 0.0: log_period: must be positive"),
])
def test_a_bad_key_or_value_fails_before_any_task(client, tmp_path, parameter, message):
    spec = parse_spec({"scenario": "paper_sim2", "parameters": [SPEC["parameters"][0], parameter]})
    counting = CountingClient(client)
    with pytest.raises(SweepError, match=message):
        run_sweep(spec, tmp_path, client=counting)
    assert counting.submitted == 0 and not (tmp_path / "runs.csv").exists()


@pytest.mark.parametrize("spec, message", [
    ({"scenario": "paper_sim2", "parameters": [{"key": "a", "values": [1], "linspace": [0, 1, 2]}]}, "exactly one"),
    ({"scenario": "paper_sim2", "parameters": [{"key": "a", "uniform": [0, 1]}]}, "'samples' goes with"),
    ({"scenario": "paper_sim2", "parameters": [], "seed": 1}, "'parameters' must be"),
    ({"scenario": "paper_sim2", "paramters": []}, "unknown key 'paramters'"),
])
def test_a_malformed_spec_is_named(spec, message):
    with pytest.raises(SweepError, match=message):
        parse_spec(spec)


def test_a_run_that_raises_is_an_error_row_and_the_others_complete(client, tmp_path):
    spec = parse_spec({"scenario": "paper_sim2", "parameters": [
        {"key": "model_url", "values": ["package://stc_drake/stc_robot.urdf", str(tmp_path / "missing.urdf")]},
        {"key": "path.duration", "values": [1.0, 2.0]}]})
    report = run_sweep(spec, tmp_path, client=client)
    assert (report.submitted, report.failed) == (4, 2)
    rows = read_table(tmp_path / "runs.csv")
    failed = [row for row in rows if row["error"]]
    assert len(failed) == 2 and all("missing.urdf" in row["error"] for row in failed)
    for row in rows:
        if not row["error"]:
            assert np.isfinite(float(row["min_margin_m"])) and float(row["ok_periods"]) >= 1


def test_random_parameters_are_drawn_per_grid_point_and_repeat_with_the_seed(tmp_path):
    from stc_drake.tools.sweep_spec import expand
    data = {"scenario": "paper_sim2", "samples": 3, "seed": 7, "parameters": [
        {"key": "path.duration", "values": [1.0, 2.0]}, {"key": "payload.mass", "uniform": [0.0, 2.0]},
        {"key": "path.direction_deg", "values": [90.0]}]}
    runs = expand(parse_spec(data))
    assert len(runs) == 6 and len({run.digest for run in runs}) == 6
    assert all(0.0 <= run.scenario.payload.mass <= 2.0 for run in runs)
    np.testing.assert_allclose(runs[0].scenario.path.displacement[:2], [0.0, 6 * 10 / (25 * np.pi)], atol=1e-12)
    assert [run.digest for run in expand(parse_spec(data))] == [run.digest for run in runs]


def test_a_choice_draws_one_of_its_values_and_turns_an_offset_to_its_heading():
    from stc_drake.tools.sweep_spec import expand
    data = {"scenario": "paper_sim2", "samples": 40, "seed": 3, "parameters": [
        {"key": "simulation.mode", "values": ["contact"]},
        {"key": "simulation.faults.delay_periods", "choice": [1, 2]},
        {"key": "simulation.faults.centre_of_mass_offset[0]", "values": [0.01]},
        {"key": "simulation.faults.centre_of_mass_offset.direction_deg", "uniform": [0.0, 360.0]}]}
    runs = expand(parse_spec(data))
    assert {run.scenario.simulation.faults.delay_periods for run in runs} == {1, 2}
    for run in runs:
        offset = np.array(run.scenario.simulation.faults.centre_of_mass_offset)
        heading = np.radians(run.values["simulation.faults.centre_of_mass_offset.direction_deg"])
        np.testing.assert_allclose(offset, [0.01 * np.cos(heading), 0.01 * np.sin(heading), 0.0], atol=1e-12)
    with pytest.raises(SweepError, match="'choice' must be a non-empty list"):
        parse_spec({**data, "parameters": [{"key": "simulation.faults.delay_periods", "choice": []}]})


def test_the_command_line_sweeps_shows_progress_and_draws_the_map(tmp_path, capsys):
    from stc_drake.tools import cli
    spec = tmp_path / "spec.yaml"
    spec.write_text("scenario: paper_sim2\nparameters:\n  - {key: path.duration, values: [1.0, 1.5, 2.0]}\n")
    assert cli.main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "1", "--keep-results"]) == 0
    captured = capsys.readouterr()
    assert "3/3 runs, 0 failed" in captured.err
    assert "3 runs: 0 already" in captured.out and (tmp_path / "out" / "map.png").is_file()
    rows = read_table(tmp_path / "out" / "runs.csv")
    assert sorted(p.stem for p in (tmp_path / "out").glob("*.npz")) == sorted(row["scenario_hash"] for row in rows)
    # A spec with a typo fails with one line, before any cluster starts.
    spec.write_text("scenario: paper_sim2\nparameters:\n  - {key: path.durration, values: [1.0]}\n")
    assert cli.main(["sweep", str(spec), "--out", str(tmp_path / "bad")]) == 2
    assert "path.durration: unknown key" in capsys.readouterr().err and not (tmp_path / "bad" / "runs.csv").exists()


def test_a_sweep_gives_each_distinct_notice_once_as_the_command_line_does_and_says_what_its_map_leaves_out(
        tmp_path, capfd):
    """Every run starts at 3° (under 2π, as radians would be: a ScenarioNotice, given on the
    worker); the sweep's two variants are no numbers, which the map leaves out."""
    from stc_drake.tools import cli
    spec = tmp_path / "spec.yaml"
    spec.write_text("scenario: paper_sim2\nparameters:\n  - {key: initial_heading_deg, values: [3.0]}\n"
                    "  - {key: path.duration, values: [1.0, 1.5]}\n"
                    "variants:\n  stc: {}\n  light: {controller.stability_weight: 0.01}\n")
    assert cli.main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    err = capfd.readouterr().err
    notice = "stc-drake: notice: initial_heading_deg: 3 is under 2π, as radians would be; it is read as degrees\n"
    assert err.count(notice) == 1 and "ScenarioNotice" not in err
    assert err.count("stc-drake: notice: map.png leaves out variant, whose values are no numbers") == 1
    assert (tmp_path / "out" / "map.png").is_file()


def test_the_bundled_sweeps_expand_and_check():
    from stc_drake.tools.sweep_spec import expand, load_spec
    for name, count in (("sweep_heading_direction", 144), ("sweep_heading_direction_no_stc", 144),
                        ("sweep_payload", 35), ("sweep_faults", 200), ("sweep_pushes", 400),
                        ("sweep_pushes_tiago", 400)):
        assert len(expand(load_spec(name))) == count


def test_two_entries_of_one_list_both_hold_in_a_run():
    """The fault soak draws both horizontal components of its push: each run has both."""
    from stc_drake.tools.sweep_spec import expand, load_spec
    for run in expand(load_spec("sweep_faults"))[:5]:
        force = run.scenario.simulation.faults.push.force
        assert force[0] == run.values["simulation.faults.push.force[0]"]
        assert force[1] == run.values["simulation.faults.push.force[1]"]
        assert np.hypot(force[0], force[1]) <= 20.0 and force[2] == 0.0


def test_a_push_is_turned_to_its_heading_keeping_the_size_drawn_first():
    """push.force[0] sets the size, push.direction_deg turns it: |F| is the drawn size, at the drawn
    heading, horizontal; and the pushed soak's variants share their draws, each with its keys."""
    from stc_drake.tools.sweep_spec import VARIANT, expand, load_spec
    runs = expand(load_spec("sweep_pushes"))
    for run in runs[:8]:
        force = np.asarray(run.scenario.simulation.faults.push.force)
        size = run.values["simulation.faults.push.force[0]"]
        heading = np.radians(run.values["simulation.faults.push.direction_deg"])
        assert 10.0 <= size <= 20.0 and force[2] == 0.0
        np.testing.assert_allclose(force[:2], size * np.array([np.cos(heading), np.sin(heading)]), rtol=1e-12,
                                   atol=1e-12)
    first = runs[:4]
    assert [run.values[VARIANT] for run in first] == ["recovery_off", "recovery_on", "force_bound", "impulse_bound"]
    assert all({k: v for k, v in run.values.items() if k != VARIANT} ==
               {k: v for k, v in first[0].values.items() if k != VARIANT} for run in first)
    off, on, force, impulse = (run.scenario.controller for run in first)
    assert not off.recovery.enabled and on.recovery.enabled
    assert force.uncertainty.push_force == 20.0 and not force.uncertainty.push.declared
    assert (impulse.uncertainty.push.force, impulse.uncertainty.push.duration) == (20.0, 0.3)
    assert len({run.digest for run in first}) == 4


@pytest.mark.parametrize("variants, message", [
    ([1, 2], "'variants' must map"), ({"a": 3}, "variants.a must be a mapping")])
def test_a_malformed_variant_is_named(variants, message):
    with pytest.raises(SweepError, match=message):
        parse_spec({**SPEC, "variants": variants})


def test_the_variants_are_told_apart_with_their_wilson_intervals():
    """0 of 100 tipped: [0, 3.70 %]; 5 of 20: [11.2 %, 46.9 %] (Wilson's 95 % interval, as tables
    give it); the fractions are of all the variant's periods, a failed run kept apart."""
    from stc_drake.tools.sweep_variants import format_variants, variant_figures, wilson_interval
    assert wilson_interval(0, 100) == pytest.approx((0.0, 0.0370), abs=5e-5)
    assert wilson_interval(5, 20) == pytest.approx((0.1119, 0.4687), abs=5e-5)
    periods = {"ok_periods": "6", "task_relaxed_periods": "2", "safe_stop_periods": "1",
               "least_tipping_stop_periods": "0", "tilted_periods": "0", "recovering_periods": "1"}
    rows = [{"variant": "a", "error": "", "tipped": "true", "done": "false", "max_tilt_deg": "80.0", **periods},
            {"variant": "a", "error": "", "tipped": "false", "done": "true", "max_tilt_deg": "3.0", **periods},
            {"variant": "b", "error": "", "tipped": "false", "done": "true", "max_tilt_deg": "0.5", **periods},
            {"variant": "b", "error": "RuntimeError: x"}]
    a, b = variant_figures(rows)
    assert (a["runs"], a["tipped"], a["done"], a["max_tilt_deg"]) == (2, 1, 1, 80.0)
    assert (b["runs"], b["failed"], b["tipped"], b["done"]) == (1, 1, 0, 1)
    assert a["relaxed_fraction"] == pytest.approx(0.2) and a["stopped_fraction"] == pytest.approx(0.1)
    assert a["recovering_fraction"] == pytest.approx(0.1)
    text = format_variants([a, b])
    assert "1/2 = 50.0 %" in text and "1 failed" in text
    kinematic, = variant_figures([{"variant": "k", "error": "", "tipped": "", "done": "true", "max_tilt_deg": "",
                                   "ok_periods": "3"}])
    assert kinematic["tipped"] == 0 and kinematic["done"] == 1 and np.isnan(kinematic["max_tilt_deg"])


def test_a_handful_of_the_fault_soak_stays_up(client, tmp_path):
    """Three runs of diagrams/sweep_faults.yaml on contact physics: none tips, and each row has
    its largest slip and its saturated samples."""
    import dataclasses

    from stc_drake.tools.sweep_spec import Parameter, load_spec
    spec = load_spec("sweep_faults")
    seeds = Parameter("simulation.seed", values=(0.0, 1.0, 2.0))
    spec = dataclasses.replace(spec, parameters=(seeds, *spec.parameters[1:]))
    report = run_sweep(spec, tmp_path, client=client)
    assert report.failed == 0 and report.runs == 3
    rows = read_table(report.table)
    assert all(row["tipped"].lower() == "false" for row in rows)
    assert all(float(row["max_wheel_slip_m_s"]) >= 0.0 and int(row["saturated_samples"]) >= 0 for row in rows)


def test_the_throughput_benchmark_runs_a_small_sweep():
    from stc_drake.tools import bench_sweep
    figures = bench_sweep.sweep_throughput(count=4, worker_counts=(1,))
    assert figures["runs"] == 4 and figures["workers_1_runs_per_s"] > 0 and "overhead_per_run_ms" in figures
