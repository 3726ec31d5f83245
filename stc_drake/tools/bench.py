"""`stc-drake bench`: what one control period costs, and how it compares.

Per-period costs are measured by replaying each period of a finished run (`bench_replays`):
the controller's update and the monitor's evaluation get exactly the inputs and state they had
in the simulation, and only the call itself is timed. The contact run's figures are
`bench_contact`'s, the sweep's `bench_sweep`'s; this module gathers them and reports.
"""

import resource
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from stc_drake.config.loading import load_scenario
from stc_drake.config.robot import ObstacleConfig
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.robots.synthetic import regular_support_polygon, synthetic_initial_arm_deg, synthetic_robot_urdf
from stc_drake.simulation.diagram import build_diagram
from stc_drake.tools.bench_contact import contact_figures
from stc_drake.tools.bench_replays import (
    compiled_call_times,
    compiled_calls_timeable,
    controller_update_times,
    differential_ik_times,
    monitor_update_times,
    python_calls_per_period,
    simulation_times,
    timed_solves,
)


def percentiles(runs):
    """Median and 95th percentile (µs) of each run's samples, each the median over the runs;
    and the median and 95th percentile of each sample's least over the runs.

    This machine's speed drifts from run to run, so each run is summarised on
    its own and the summaries are combined. A sample's least over runs that replay the
    same periods is its cost with the least of the machine's interruptions in it (a
    period's replays differ by 1.6 times at the median on a busy virtual machine).
    """
    least = np.min(np.vstack(runs), axis=0)
    return {"median_us": float(np.median([np.median(samples) for samples in runs])),
            "p95_us": float(np.median([np.percentile(samples, 95) for samples in runs])),
            "least_median_us": float(np.median(least)), "least_p95_us": float(np.percentile(least, 95))}


def construction_times(scenario, runs):
    walls = []
    for _ in range(runs):
        start = time.perf_counter()
        build_diagram(scenario)
        walls.append(time.perf_counter() - start)
    return np.array(walls)


def peak_memory_mb():
    """Peak resident memory of this process so far (MB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def benchmark_scenario(scenario, runs):
    """The figures of one scenario, as a dict. The replays need a sample at every control
    period, so the timed runs log at the control period whatever `scenario.log_period` says.
    The compiled calls alone are timed where `compiled_calls_timeable` (else left out)."""
    construction = construction_times(scenario, runs)
    scenario = replace(scenario, log_period=scenario.controller.period)
    diagram = build_diagram(scenario)
    walls, result = simulation_times(diagram, runs)
    controller, monitor, diff_ik, compiled, statuses = [], [], [], [], []
    timeable = compiled_calls_timeable(scenario)
    for run in range(runs):  # interleaved, so that a slow spell of the machine hits all four
        controller.append(controller_update_times(diagram, result, statuses if run == 0 else None))
        monitor.append(monitor_update_times(diagram, result))
        diff_ik.append(differential_ik_times(scenario, result))
        if timeable:
            compiled.append(compiled_call_times(diagram, result))
    duration = scenario.path.duration
    calls = python_calls_per_period(diagram, result)
    ratios = [np.median(c) / np.median(d) for c, d in zip(controller, diff_ik)]
    costs = {"controller": percentiles(controller), "monitor": percentiles(monitor),
             "differential_ik": percentiles(diff_ik)}
    least_ik = costs["differential_ik"]["least_median_us"]
    compiled_figures = {}
    if compiled:
        compiled_costs = percentiles(compiled)
        compiled_figures = {"compiled_calls": compiled_costs,
                            "least_compiled_calls_over_differential_ik": compiled_costs["least_median_us"] / least_ik}
    return {
        **costs,
        **compiled_figures,
        "controller_over_differential_ik": float(np.median(ratios)),
        "least_controller_over_differential_ik": costs["controller"]["least_median_us"] / least_ik,
        "least_monitor_over_differential_ik": costs["monitor"]["least_median_us"] / least_ik,
        "controller_by_status": status_costs(controller, statuses),
        "python_calls_per_period": calls,
        "simulation_wall_s": float(np.median(walls)),
        "real_time_factor": float(duration / np.median(walls)),
        "construction_s": float(np.median(construction)),
        "control_periods": int(result.t.size),
        "periods_not_ok": int(np.sum(result.periods_by_status[1:])),
        "contact": contact_figures(scenario, runs),
    }


def status_costs(runs, statuses):
    """The median controller update (µs) of each ControllerStatus the periods ended in, over
    the runs (each run's samples in the order of `statuses`), by status name."""
    statuses = np.array([int(status) for status in statuses])
    return {ControllerStatus(code).name: float(np.median([np.median(samples[statuses == code]) for samples in runs]))
            for code in np.unique(statuses)}


def least_status_costs(runs, statuses):
    """The median over each ControllerStatus's periods of each period's least over the runs
    (µs), by status name: a slow spell of the machine in one run then lands on no status."""
    return status_costs([np.min(np.vstack(runs), axis=0)], statuses)


def over_ok(costs):
    """Each status's cost over the OK periods' (none without OK periods)."""
    return {status: cost / costs["OK"] for status, cost in costs.items()} if "OK" in costs else {}


def scaling_rows(base_scenario, vertex_counts, arm_joint_counts, runs=3, duration=2.0):
    """Per-period controller and monitor cost for other polygons and arms."""
    short = replace(base_scenario, log_period=base_scenario.controller.period, path=replace(
        base_scenario.path, duration=duration,
        displacement=list(np.asarray(base_scenario.path.displacement) * duration / base_scenario.path.duration),
        lift=base_scenario.path.lift * duration / base_scenario.path.duration))
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        cases = [(n, 3) for n in vertex_counts] + [(3, n) for n in arm_joint_counts if n != 3]
        for vertices, joints in cases:
            model = Path(folder) / f"arm_{joints}.urdf"
            model.write_text(synthetic_robot_urdf(joints))
            robot = replace(short.robot, arm_joints=[f"arm_joint_{i + 1}" for i in range(joints)],
                            support_polygon=regular_support_polygon(vertices))
            scenario = replace(
                short, model_url=str(model), robot=robot, initial_arm_deg=synthetic_initial_arm_deg(joints))
            diagram = build_diagram(scenario)
            _, result = simulation_times(diagram, 1)
            rows.append({
                "polygon_vertices": vertices, "arm_joints": joints,
                "controller": percentiles([controller_update_times(diagram, result) for _ in range(runs)]),
                "monitor": percentiles([monitor_update_times(diagram, result) for _ in range(runs)]),
                "periods_not_ok": int(np.sum(result.periods_by_status[1:])),
            })
    return rows


OBSTACLE_COUNTS = (0, 1, 10)


POST_RING_RADIUS = 0.85  # m, from the middle of the base's way: within the influence distance, clear of the path


def obstacle_course(count):
    """obstacle_course:around with `count` obstacles: none, its crate, or the crate and posts
    in a ring round the base's way, all within reach of the dampers."""
    scenario = load_scenario("obstacle_course:around")
    crate = scenario.obstacles[0]
    middle = np.array([0.25, -0.12])
    posts = [ObstacleConfig(name=f"post{i}", shape="cylinder", size=[0.04, 0.6],
                            position=[*(middle + POST_RING_RADIUS * np.array([np.cos(a), np.sin(a)])), 0.3])
             for i, a in enumerate(np.linspace(0.0, 2.0 * np.pi, max(count - 1, 0), endpoint=False) + 0.3)]
    scenario.obstacles = [] if count == 0 else [crate] + posts
    return scenario


def obstacle_rows(runs=3):
    """The controller's cost per period on the obstacle course with 0, 1 and 10 obstacles."""
    entries = []
    for count in OBSTACLE_COUNTS:
        diagram = build_diagram(obstacle_course(count))
        samples = [timed_solves(diagram) for _ in range(runs)]
        entries.append({"obstacles": count, "controller": percentiles([times for times, _, _ in samples]),
                        "mean_pairs": samples[0][1]})
    return entries


STATUS_SCENARIOS = ("obstacle_course:into", "tiago_fast_reach_payload")  # periods of every status but the last


def status_rows(runs=3):
    """The controller's median cost per period of each ControllerStatus, on scenarios whose
    periods do not all end OK, with each status's count and its cost over an OK period's."""
    entries = []
    for name in STATUS_SCENARIOS:
        diagram = build_diagram(load_scenario(name))
        samples = [timed_solves(diagram) for _ in range(runs)]
        statuses = samples[0][2]
        costs = status_costs([times for times, _, _ in samples], statuses)
        least = least_status_costs([times for times, _, _ in samples], statuses)
        counts = {ControllerStatus(code).name: int(n) for code, n in zip(*np.unique(
            [int(status) for status in statuses], return_counts=True))}
        entries.append({"scenario": name, "median_us": costs, "periods": counts, "over_ok": over_ok(costs),
                        "least_median_us": least, "least_over_ok": over_ok(least)})
    return entries


def machine_description():
    import os
    import platform
    from importlib.metadata import version

    cpu = "unknown processor"
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, Drake {version('drake')}"


def format_report(figures):
    lines = [f"{'':34}" + "".join(f"{name:>14}" for name in figures["scenarios"])]

    def row(label, pick, fmt):
        lines.append(f"{label:34}" + "".join(f"{fmt.format(pick(v)) if pick(v) is not None else '—':>14}"
                                             for v in figures["scenarios"].values()))
    row("controller update median (µs)", lambda v: v["controller"]["median_us"], "{:.0f}")
    row("controller update p95 (µs)", lambda v: v["controller"]["p95_us"], "{:.0f}")
    row("monitor update median (µs)", lambda v: v["monitor"]["median_us"], "{:.0f}")
    row("monitor update p95 (µs)", lambda v: v["monitor"]["p95_us"], "{:.0f}")
    row("Drake diff IK median (µs)", lambda v: v["differential_ik"]["median_us"], "{:.0f}")
    row("controller / diff IK", lambda v: v["controller_over_differential_ik"], "{:.2f}")
    row("  each period's least of the runs", lambda v: v["least_controller_over_differential_ik"], "{:.2f}")
    row("monitor / diff IK, least of runs", lambda v: v["least_monitor_over_differential_ik"], "{:.2f}")
    row("Python-level calls a period", lambda v: v.get("python_calls_per_period"), "{:.0f}")
    row("compiled calls alone, least (µs)", lambda v: v.get("compiled_calls", {}).get("least_median_us"), "{:.0f}")
    row("  over diff IK, least of runs", lambda v: v.get("least_compiled_calls_over_differential_ik"), "{:.2f}")
    row("simulation wall time (s)", lambda v: v["simulation_wall_s"], "{:.3f}")
    row("real-time factor", lambda v: v["real_time_factor"], "{:.0f}")
    row("diagram construction (s)", lambda v: v["construction_s"], "{:.3f}")
    row("contact run wall time (s)", lambda v: v["contact"]["wall_s"], "{:.3f}")
    row("contact run real-time factor", lambda v: v["contact"]["real_time_factor"], "{:.1f}")
    row("held contact plant wall time (s)", lambda v: v["contact"]["held_wall_s"], "{:.3f}")
    row("planner's share of contact wall", lambda v: v["contact"]["planner_share"], "{:.0%}")
    row("replayed-motion robot wall (s)", lambda v: v["contact"]["replayed_wall_s"], "{:.3f}")
    row("planner over the replayed motion", lambda v: v["contact"]["planner_share_of_motion"], "{:.0%}")
    lines.append(f"{'peak memory (MB)':34}{figures['peak_memory_mb']:>14.0f}")
    for entry in figures.get("scaling", []):
        if entry is figures["scaling"][0]:
            lines += ["", f"{'vertices':>8} {'arm joints':>10} {'controller median/p95 (µs)':>28} "
                          f"{'monitor median/p95 (µs)':>25} {'not ok':>7}"]
        c, m = entry["controller"], entry["monitor"]
        lines.append(f"{entry['polygon_vertices']:>8} {entry['arm_joints']:>10} "
                     f"{c['median_us']:>18.0f} / {c['p95_us']:<7.0f} {m['median_us']:>15.0f} / {m['p95_us']:<7.0f}"
                     f"{entry['periods_not_ok']:>7}")
    for entry in figures.get("obstacles", []):
        if entry is figures["obstacles"][0]:
            lines += ["", f"{'obstacles':>9} {'pairs constrained':>18} {'controller median/p95 (µs)':>28}"]
        c = entry["controller"]
        lines.append(f"{entry['obstacles']:>9} {entry['mean_pairs']:>18.1f} "
                     f"{c['median_us']:>18.0f} / {c['p95_us']:<7.0f}")
    for entry in figures.get("statuses", []):
        if entry is figures["statuses"][0]:
            lines += ["", f"{'scenario':>26} {'status':>20} {'periods':>8} {'median (µs)':>12} {'over OK':>8}"
                          f" {'least (µs)':>11} {'over OK':>8}"]
        for status, cost in entry["median_us"].items():
            over, least_over = entry["over_ok"].get(status), entry["least_over_ok"].get(status)
            lines.append(f"{entry['scenario']:>26} {status:>20} {entry['periods'][status]:>8} {cost:>12.0f} "
                         + ("" if over is None else f"{over:>8.2f}").rjust(8)
                         + f" {entry['least_median_us'][status]:>11.0f} "
                         + ("" if least_over is None else f"{least_over:>8.2f}"))
    sweep = figures.get("sweep")
    if sweep:
        lines += ["", f"sweep of {sweep['runs']} kinematic runs: plain loop {sweep['loop_runs_per_s']:.2f} runs/s; "
                      + ", ".join(f"{key.split('_')[1]} worker(s) {value:.2f} runs/s" for key, value in sweep.items()
                                  if key.startswith("workers_"))
                      + (f"; speed-up at 2 workers {sweep['speed_up_2_workers']:.2f}×" if "speed_up_2_workers" in sweep
                         else "")
                      + f"; engine overhead {sweep['overhead_per_run_ms']:.0f} ms a run"]
    return "\n".join(lines)
