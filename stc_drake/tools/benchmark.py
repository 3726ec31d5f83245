"""`stc-drake benchmark`: planners × scenarios × fault classes on contact physics, on Dask.

Each run (`benchmark_spec`) is a Dask task that builds its own diagram, times its controller's
updates (`benchmark_metrics.UpdateTimes`) and returns its figures; each becomes a row of
`DIR/runs.csv` as it finishes, keyed by its planner and its scenario's hash, so that a rerun of
the spec into the same folder runs only what the table lacks. A run that raises is a row with
its error.
Then `DIR/summary.csv` gives, per planner and fault class, the runs whose true robot started
outside its polygon (which fall whatever the planner does), the tip, lift-off and done rates with
their 95 % Wilson intervals, the falls from a start inside, and the medians and 95th percentiles
of the tracking error and of the update time over Δt; `benchmark_report` writes `DIR/report.md`
and `DIR/report.html`.
"""

import csv
import json
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

import numpy as np

from stc_drake.errors import SweepError
from stc_drake.tools.benchmark_metrics import RUN_COLUMNS, UpdateTimes, run_metrics, true_start_margin
from stc_drake.tools.benchmark_spec import BenchmarkRun, BenchmarkSpec, expand_benchmark
from stc_drake.tools.sweep import Job, cell, guarded_figures, read_table, resume_table, submit_jobs
from stc_drake.tools.sweep_spec import scenario_from_text
from stc_drake.tools.sweep_variants import wilson_interval

if TYPE_CHECKING:  # Dask is an optional extra
    from dask.distributed import Client

RUNS, SUMMARY = "runs.csv", "summary.csv"
GENERATED = "generated"  # DIR's folder of what the generators write
RESULTS = "results"  # DIR's folder of the kept results
KEY_COLUMNS = ["planner", "scenario", "fault", "seed", "scenario_hash"]
COLUMNS = [*KEY_COLUMNS, *RUN_COLUMNS, "values", "warnings", "wall_s", "error"]
SUMMARY_COLUMNS = [
    "planner", "fault", "runs", "failed", "started_outside",
    "tipped", "tip_rate", "tip_low", "tip_high", "tipped_from_inside",
    "lifted_off", "lift_off_rate", "lift_off_low", "lift_off_high",
    "done", "done_rate", "done_low", "done_high",
    "tracking_rmse_median_m", "tracking_rmse_p95_m", "update_p99_over_period_median",
    "update_p99_over_period_p95", "min_margin_median_m", "relaxed_fraction_mean", "stopped_fraction_mean",
]


@dataclass
class BenchmarkReport:
    """What a benchmark did.

    Attributes:
        runs: Runs in the spec.
        present: Rows already there.
        submitted: Tasks submitted.
        failed: Failures among them.
        table: `DIR/runs.csv`.
    """

    runs: int
    present: int
    submitted: int
    failed: int
    table: Path


def benchmark_figures(scenario_text: str, keep: str | None = None) -> dict:
    """The figures of one benchmark run (a Dask task): `benchmark_metrics.RUN_COLUMNS`, the
    warnings it gave and its wall time, or its error.

    Args:
        scenario_text: The whole scenario (`sweep_spec.scenario_text`).
        keep: A file to save the run's SimulationResult to, if any.

    Returns:
        Column → value, with "error" ('' for none) and "wall_s" (s).
    """
    def figures():
        from stc_drake.simulation.diagram import build_diagram
        from stc_drake.simulation.run import simulate

        scenario = scenario_from_text(scenario_text)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            diagram = build_diagram(scenario)
            start_margin = true_start_margin(diagram)
            updates = UpdateTimes()
            with updates.timing(getattr(diagram.controller, "qp", None)):
                result = simulate(scenario, diagram)
        if keep:
            result.save(keep)
        return {**run_metrics(result, scenario.controller.zmp_margin, updates if updates.seconds else None,
                              start_margin), "warnings": len(caught)}

    return guarded_figures(figures)


def run_benchmark(spec: BenchmarkSpec, out: Path, *, scheduler: str | None = None, workers: int | None = None,
                  keep_results: bool = False, stream: TextIO | None = None,
                  client: "Client | None" = None) -> BenchmarkReport:
    """Runs every run of `spec` that `out/runs.csv` lacks, then writes `out/summary.csv` and the
    report (`benchmark_report.write_report`).

    Every run is checked, and every planner of one's own built once, before any task is submitted.

    Args:
        spec: The BenchmarkSpec.
        out: The folder (made if needed).
        scheduler: The address of a running Dask scheduler (its workers must see `out`, where the
            generators' models are); else a LocalCluster of `workers` processes.
        workers: The LocalCluster's worker processes.
        keep_results: Also write each run's SimulationResult as `out/results/PLANNER-HASH.npz`.
        stream: Where the progress line goes (default: stderr).
        client: A Dask Client to use instead of either.

    Returns:
        A BenchmarkReport.

    Raises:
        SweepError: If the spec is bad, or the table in `out` is another benchmark's.
    """
    runs = expand_benchmark(spec, out / GENERATED)
    check_own_planners(runs)
    table = out / RUNS
    present = {_key(row["planner"], row["scenario_hash"]) for row in resume_table(table, COLUMNS, "benchmark")}
    todo = [run for run in runs if _key(run.planner, run.digest) not in present]
    report = BenchmarkReport(len(runs), len(runs) - len(todo), len(todo), 0, table)
    if todo:
        keep = out / RESULTS if keep_results else None
        if keep:
            keep.mkdir(exist_ok=True)
        jobs = [Job(f"stc-benchmark-{run.planner}-{run.digest}", benchmark_figures,
                    (run.scenario_text(), str(keep / f"{run.planner}-{run.digest}.npz") if keep else None),
                    lambda figures, run=run: _row(run, figures)) for run in todo]
        report.failed = submit_jobs(jobs, table, COLUMNS, scheduler=scheduler, workers=workers,
                                    stream=stream or sys.stderr, client=client, appending=bool(present))
    rows = rows_of(runs, read_table(table))
    _write_in_order(table, rows, read_table(table))
    write_summary(out / SUMMARY, summary_rows(rows, spec))
    from stc_drake.tools.benchmark_report import write_report
    write_report(out, spec, rows, runs)
    return report


def check_own_planners(runs: list[BenchmarkRun]) -> None:
    """Builds the diagram of the first run of each planner of one's own (`module:function`),
    so that a factory that cannot be imported, or gives no planner's ports, is named before any
    run starts.

    Raises:
        SweepError: Naming the planner and what is wrong.
    """
    from stc_drake.planning.recipe import is_custom_planner
    from stc_drake.simulation.diagram import build_diagram

    checked = set()
    for run in runs:
        name = run.scenario_config.controller.planner
        if is_custom_planner(name) and name not in checked:
            checked.add(name)
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    build_diagram(run.scenario_config)
            except ValueError as error:
                raise SweepError(f"planner {run.planner}: {error}") from None


def rows_of(runs: list[BenchmarkRun], table_rows: list[dict]) -> list[dict]:
    """The table's rows of `runs`, in the spec's order (a table may hold rows of runs the spec
    no longer has; they are left out)."""
    by_key = {_key(row["planner"], row["scenario_hash"]): row for row in table_rows}
    return [by_key[_key(run.planner, run.digest)] for run in runs if _key(run.planner, run.digest) in by_key]


def _key(planner: str, digest: str) -> str:
    """A row's key: its planner's name and its scenario's hash (two planners of a spec may run
    the same scenario, a declaring one under a fault class that declares nothing)."""
    return f"{planner}|{digest}"


def _write_in_order(table: Path, rows: list[dict], table_rows: list[dict]) -> None:
    """Writes the table afresh: the spec's runs in its order (they finish in any), then any rows
    of runs it no longer has."""
    kept = {_key(row["planner"], row["scenario_hash"]) for row in rows}
    with table.open("w", newline="", encoding="utf-8") as file:
        writer = csv.DictWriter(file, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows + [row for row in table_rows if _key(row["planner"], row["scenario_hash"]) not in kept])


def _row(run: BenchmarkRun, figures: dict) -> dict:
    row = {"planner": run.planner, "scenario": run.scenario, "fault": run.fault, "seed": run.draw,
           "scenario_hash": run.digest, "values": json.dumps(run.values, sort_keys=True)}
    row.update({name: "" if value is None else cell(value) for name, value in figures.items()})
    return row


def _started_outside(row: dict) -> bool:
    """Whether a run's true robot started with its centre of mass outside its polygon."""
    margin = _number(row, "true_start_margin_m")
    return margin is not None and margin < 0.0


def _number(row: dict, column: str) -> float | None:
    text = row.get(column, "")
    return float(text) if text not in ("", None) else None


def summary_rows(rows: list[dict], spec: BenchmarkSpec) -> list[dict]:
    """Per planner and fault class, in the spec's order, the SUMMARY_COLUMNS of `rows` (the
    table's; a row with an error counts as failed, apart).

    Args:
        rows: The runs' rows.
        spec: The BenchmarkSpec.

    Returns:
        One dict per planner and fault class with runs.
    """
    summary = []
    for planner in spec.planners:
        for fault in spec.faults:
            group = [row for row in rows if row["planner"] == planner.name and row["fault"] == fault.name]
            good = [row for row in group if not row["error"]]
            if not group:
                continue
            n = len(good)
            inside = [row for row in good if not _started_outside(row)]
            entry = {"planner": planner.name, "fault": fault.name, "runs": n, "failed": len(group) - n,
                     "started_outside": n - len(inside),
                     "tipped_from_inside": sum(row["tipped"] == "true" for row in inside)}
            for name, key, counted in (("tipped", "tip", lambda row: row["tipped"] == "true"),
                                       ("lifted_off", "lift_off", lambda row: row["first_lift_off_s"] != ""),
                                       ("done", "done", lambda row: row["done"] == "true")):
                k = sum(counted(row) for row in good)
                low, high = wilson_interval(k, n)
                entry.update({name: k, f"{key}_rate": k / n if n else 0.0, f"{key}_low": low, f"{key}_high": high})
            for column, name in (("tracking_rmse_m", "tracking_rmse"), ("update_p99_over_period",
                                                                        "update_p99_over_period")):
                values = [v for v in (_number(row, column) for row in good) if v is not None]
                suffix = "_m" if column.endswith("_m") else ""
                entry[f"{name}_median{suffix}"] = float(np.median(values)) if values else None
                entry[f"{name}_p95{suffix}"] = float(np.percentile(values, 95)) if values else None
            margins = [_number(row, "min_margin_m") for row in good]
            entry["min_margin_median_m"] = float(np.median(margins)) if margins else None
            for column in ("relaxed_fraction", "stopped_fraction"):
                values = [_number(row, column) for row in good]
                entry[f"{column}_mean"] = float(np.mean(values)) if values else None
            summary.append(entry)
    return summary


def write_summary(path: Path, summary: list[dict]) -> None:
    """Writes `summary_rows` to `path` as CSV (blank where a figure has no value)."""
    with path.open("w", newline="", encoding="utf-8") as file:
        writer = csv.DictWriter(file, fieldnames=SUMMARY_COLUMNS)
        writer.writeheader()
        for entry in summary:
            writer.writerow({name: "" if entry.get(name) is None else cell(entry[name]) for name in SUMMARY_COLUMNS})
