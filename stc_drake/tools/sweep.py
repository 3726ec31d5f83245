"""`stc-drake sweep`: many runs of one scenario on Dask, into one resumable table.

Each run is a Dask task that builds its own diagram from the full scenario
text; results stream back as they finish and each becomes a row of
`DIR/runs.csv` at once, every figure in its SI unit (degrees for angles), which
ends its column's name (`min_margin_m`). A row is keyed by the hash of its
scenario, so a rerun of the same spec into the same folder submits only the runs
it lacks. A run that raises becomes a row with its error. Dask is the optional
extra `stc-drake[sweep]`.
"""

import csv
import math
import os
import sys
import time
import warnings
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

import numpy as np

from stc_drake.errors import ScenarioNotice, SweepError
from stc_drake.tools.sweep_spec import Run, SweepSpec, expand, scenario_from_text

if TYPE_CHECKING:  # Dask is an optional extra
    from dask.distributed import Client

# The table's column of each figure of a run's summary (`SimulationResult.summary`), in its SI
# unit (degrees for angles), which ends the name of every column that has one.
FIGURES = {"max_u_n_m": "max_u", "min_margin_m": "min_margin", "final_static_margin_m": "final_static_margin",
           "max_tracking_error_m": "max_tracking_error", "final_tracking_error_m": "final_tracking_error",
           "done": "done", "ok_periods": "ok_periods", "task_relaxed_periods": "task_relaxed_periods",
           "safe_stop_periods": "safe_stop_periods", "least_tipping_stop_periods": "least_tipping_stop_periods",
           "tilted_periods": "tilted_periods", "recovering_periods": "recovering_periods",
           "wheel_acceleration_rms_rad_s2": "wheel_acceleration_rms",
           "wheel_sign_changes_per_s": "wheel_sign_changes_per_s"}
CONTACT_FIGURES = {"tipped": "tipped", "max_tilt_deg": "max_tilt_deg", "min_normal_force_n": "min_normal_force",
                   "max_wheel_slip_m_s": "max_wheel_slip", "slipping_samples": "slipping_samples",
                   "saturated_samples": "saturated_samples", "min_true_state_margin_m": "min_true_state_margin"}
# The columns' names before they carried their units, and the names they have now: a table written
# then holds the same numbers, and resumes under the new names.
UNITLESS_COLUMNS = {summary: column for column, summary in {**FIGURES, **CONTACT_FIGURES}.items()
                    if summary != column}
TABLE = "runs.csv"
LOOPBACK_DASHBOARD = "127.0.0.1:0"  # a local cluster's dashboard listens on this machine alone, any free port


@dataclass
class SweepReport:
    """What a sweep did.

    Attributes:
        runs: Runs in the spec.
        present: Rows already there.
        submitted: Tasks submitted.
        failed: Failures.
        table: The sweep table's path.
    """

    runs: int
    present: int
    submitted: int
    failed: int
    table: Path


def run_figures(scenario_text: str, keep: str | None = None) -> dict:
    """The table's figures of one run (a Dask task): its summary and wall time, or its error.

    A run that raises gives its error in the figures instead of raising.

    Args:
        scenario_text: The whole scenario as `scenario_text` writes it.
        keep: A file to save the run's result to, if any.

    Returns:
        Figure name → value, with "error" ('' for none) and "wall_s" (s).
    """
    def figures():
        from stc_drake.simulation.run import simulate
        result = simulate(scenario_from_text(scenario_text))
        summary = {**result.summary(), "ok_periods": int(result.periods_by_status[0])}
        if result.contact:
            summary.update(tipped=bool(result.tipped), min_normal_force=float(np.min(result.normal_forces)))
        named = {**FIGURES, **(CONTACT_FIGURES if result.contact else {})}
        figures = {column: summary[name] for column, name in named.items() if name in summary}
        if keep:
            result.save(keep)
        return figures

    return guarded_figures(figures)


def guarded_figures(compute: Callable[[], dict]) -> dict:
    """The figures `compute` returns, with "error" '' and its wall time "wall_s" (s); where it
    raises, only its error and wall time: a run that raises is a row, not a dead table. The
    ScenarioNotices it gives are not printed where it runs but kept in "notices", for
    `submit_jobs` to give where the sweep was started.

    Args:
        compute: The task's work, returning its figures.

    Returns:
        Figure name → value, and "notices": the texts of its distinct ScenarioNotices.
    """
    start = time.perf_counter()
    notices = []
    try:
        with collected_notices(notices):
            figures = {**compute(), "error": ""}
    except Exception as error:  # whatever the run raises
        figures = {"error": f"{type(error).__name__}: {error}".replace("\n", " ")}
    figures["wall_s"] = time.perf_counter() - start
    figures["notices"] = notices
    return figures


@contextmanager
def collected_notices(notices: list[str]):
    """Within the block, the text of each distinct ScenarioNotice goes to `notices` instead of
    stderr; other warnings are shown as before.

    The warnings' machinery is the process's: on a worker that runs tasks in several threads, a
    notice may land in another task's list (they are all given once, whichever list holds them).

    Args:
        notices: The list to add the texts to.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("always", ScenarioNotice)
        show = warnings.showwarning

        def keep_notices(message, category, filename, lineno, file=None, line=None):
            if not issubclass(category, ScenarioNotice):
                show(message, category, filename, lineno, file, line)
            elif str(message) not in notices:
                notices.append(str(message))

        warnings.showwarning = keep_notices
        yield notices


def columns(spec: SweepSpec) -> list[str]:
    """The sweep table's columns for `spec`.

    Args:
        spec: The sweep spec.

    Returns:
        Its keys, the scenario hash, the figures, the wall time and the error.
    """
    return [*spec.keys, "scenario_hash", *FIGURES, *CONTACT_FIGURES, "wall_s", "error"]


def read_table(path: Path) -> list[dict]:
    """The complete rows of a sweep table; a line cut short is dropped.

    Args:
        path: The table's file.

    Returns:
        Its rows, column → text; [] if there is no file.
    """
    if not path.is_file():
        return []
    with path.open(newline="", encoding="utf-8") as stream:
        rows = list(csv.DictReader(stream))
    return [row for row in rows if row.get("error") is not None]


def resume_table(table: Path, header: list[str], what: str = "sweep",
                 renamed: dict[str, str] | None = None) -> list[dict]:
    """The complete rows of `table`, written afresh (a line an interruption cut short goes).

    Args:
        table: The table's file.
        header: The columns it must have.
        what: What wrote it, for the message.
        renamed: Old column name → the name in `header`, for a table written before the rename.

    Returns:
        Its complete rows, under the names of `header`.

    Raises:
        SweepError: If the table has other columns than `header`: another `what`'s.
    """
    present_rows = [{(renamed or {}).get(name, name): text for name, text in row.items()}
                    for row in read_table(table)]
    if present_rows and list(present_rows[0]) != header:
        raise SweepError(f"{table}: its columns are another {what}'s; write this one to another folder")
    if present_rows:
        with table.open("w", newline="", encoding="utf-8") as file:
            writer = csv.DictWriter(file, fieldnames=header)
            writer.writeheader()
            writer.writerows(present_rows)
    return present_rows


def run_sweep(spec: SweepSpec, out: Path, *, scheduler: str | None = None, workers: int | None = None,
              keep_results: bool = False, stream: TextIO | None = None,
              client: "Client | None" = None) -> SweepReport:
    """Runs every run of `spec` that `out/runs.csv` lacks.

    Every run is checked before any task is submitted.

    Args:
        spec: The sweep spec.
        out: The folder of the table (made if needed).
        scheduler: The address of a running Dask scheduler; else a LocalCluster of
            `workers` processes (default: the machine's cores).
        workers: The LocalCluster's worker processes.
        keep_results: Also write each run's result as `out/HASH.npz`.
        stream: Where the progress line goes (default: stderr).
        client: A Dask Client to use instead of either.

    Returns:
        A SweepReport.

    Raises:
        SweepError: If a run of the spec is bad, or the table in `out` is another sweep's.
    """
    runs = expand(spec)  # every run checked before any task exists
    out.mkdir(parents=True, exist_ok=True)
    table = out / TABLE
    header = columns(spec)
    present_rows = resume_table(table, header, renamed=UNITLESS_COLUMNS)
    present = {row["scenario_hash"] for row in present_rows}
    todo = [run for run in runs if run.digest not in present]
    report = SweepReport(len(runs), len(runs) - len(todo), len(todo), 0, table)
    if todo:
        keep = out if keep_results else None
        jobs = [Job(f"stc-run-{run.digest}", run_figures,
                    (run.scenario_text(), str(keep / f"{run.digest}.npz") if keep else None),
                    lambda figures, run=run: _row(run, figures)) for run in todo]
        report.failed = submit_jobs(jobs, table, header, scheduler=scheduler, workers=workers,
                                    stream=stream or sys.stderr, client=client, appending=bool(present_rows))
    return report


@dataclass(frozen=True)
class Job:
    """One Dask task of a table: its key, its function and arguments, and the table row of what
    it returns (figures with an "error" entry).

    Attributes:
        key: The task's key.
        function: What it runs.
        arguments: Its positional arguments.
        row: The row of its figures.
    """

    key: str
    function: Callable
    arguments: tuple
    row: Callable


def submit_jobs(jobs: list[Job], table: Path, header: list[str], *, scheduler: str | None = None,
                workers: int | None = None, stream: TextIO, client: "Client | None" = None,
                appending: bool = False) -> int:
    """Runs `jobs` on Dask and writes each one's row to `table` as it finishes.

    The ScenarioNotices the jobs gave (`guarded_figures`) are warned of here, each distinct one once.

    Args:
        jobs: The Jobs.
        table: The CSV file.
        header: Its columns.
        scheduler: The address of a running Dask scheduler; else a LocalCluster of `workers`
            processes (default: the machine's cores).
        workers: The LocalCluster's worker processes.
        stream: Where the progress line goes.
        client: A Dask Client to use instead of either.
        appending: Add to the table's rows rather than write it afresh.

    Returns:
        How many jobs gave an error.
    """
    from dask.distributed import Client, LocalCluster, as_completed

    own = client is None
    if own:
        if scheduler:
            client = Client(scheduler)
        else:
            cluster = LocalCluster(n_workers=workers or os.cpu_count(), threads_per_worker=1,
                                   processes=True, dashboard_address=LOOPBACK_DASHBOARD)
            client = Client(cluster)
    failed, notices = 0, set()
    progress = _Progress(len(jobs), stream)
    try:
        futures = {client.submit(job.function, *job.arguments, key=job.key, pure=False): job for job in jobs}
        with table.open("a" if appending else "w", newline="", encoding="utf-8") as file:
            writer = csv.DictWriter(file, fieldnames=header, extrasaction="ignore")
            if not appending:
                writer.writeheader()
            for future in as_completed(futures):
                figures = future.result()
                for notice in figures.pop("notices", ()):
                    if notice not in notices:
                        notices.add(notice)
                        warnings.warn(ScenarioNotice(notice), stacklevel=2)
                failed += bool(figures["error"])
                writer.writerow(futures[future].row(figures))
                file.flush()
                progress.update(bool(figures["error"]))
    finally:
        if own:
            client.close()
            if not scheduler:
                cluster.close()
    return failed


def _row(run: Run, figures: dict) -> dict:
    row = {key: cell(value) for key, value in run.values.items()}
    row["scenario_hash"] = run.digest
    row.update({name: cell(value) for name, value in figures.items()})
    return row


def cell(value):
    """A table cell: floats at full precision (they read back exactly), the rest as text."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return repr(value)
    return value if isinstance(value, (int, str)) else repr(value)


class _Progress:
    """One line to `stream`, rewritten as runs finish: done, failed, and the time left."""

    def __init__(self, total, stream):
        self.total, self.done, self.failed, self.stream = total, 0, 0, stream
        self.start = time.monotonic()

    def update(self, failed):
        self.done += 1
        self.failed += failed
        elapsed = time.monotonic() - self.start
        left = elapsed * (self.total - self.done) / self.done
        width = 30
        bar = "#" * round(width * self.done / self.total)
        end = "\n" if self.done == self.total else ""
        print(f"\r  [{bar:<{width}}] {self.done}/{self.total} runs, {self.failed} failed, "
              f"about {math.ceil(left)} s left ", end=end, file=self.stream, flush=True)
