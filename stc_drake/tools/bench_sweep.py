"""The sweep's throughput: runs per second of paper-like kinematic runs on Dask, and in a plain loop."""

import os
import tempfile
import time
from pathlib import Path

SWEEP_RUNS = 100


def sweep_throughput(count=SWEEP_RUNS, worker_counts=(1, 2)):
    """Runs per second of a sweep of `count` paper-like kinematic runs (simulation 2 at other
    start headings) on local Dask clusters of each worker count, cluster start excluded, and of
    the same runs in a plain loop; with the engine's overhead per run at one worker."""
    from dask.distributed import Client, LocalCluster

    from stc_drake.simulation.run import simulate
    from stc_drake.tools.sweep import LOOPBACK_DASHBOARD, run_sweep
    from stc_drake.tools.sweep_spec import expand, parse_spec

    spec = parse_spec({"scenario": "paper_sim2", "parameters": [
        {"key": "initial_heading_deg", "linspace": [0.0, 360.0 * (count - 1) / count, count]}]})
    start = time.perf_counter()
    for run in expand(spec):
        simulate(run.scenario)
    loop = time.perf_counter() - start
    figures = {"runs": count, "loop_runs_per_s": count / loop}
    for workers in worker_counts:
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=LOOPBACK_DASHBOARD) as cluster, \
                Client(cluster) as client, tempfile.TemporaryDirectory() as folder, open(os.devnull, "w") as quiet:
            client.submit(sum, [0]).result()  # the workers are up
            start = time.perf_counter()
            report = run_sweep(spec, Path(folder), client=client, stream=quiet)
            wall = time.perf_counter() - start
        if report.failed:
            raise RuntimeError(f"{report.failed} of the benchmark's sweep runs failed")
        figures[f"workers_{workers}_runs_per_s"] = count / wall
        if workers == 1:
            figures["overhead_per_run_ms"] = 1e3 * (wall - loop) / count
    if {1, 2} <= set(worker_counts):
        figures["speed_up_2_workers"] = figures["workers_2_runs_per_s"] / figures["workers_1_runs_per_s"]
    return figures
