"""What a benchmark counts of one contact run (`DIR/runs.csv`), each column with its unit.

- the true start's margin: how far the true robot's centre of mass (the contact plant's, with
  the faults' masses) lies inside its polygon at the start, where a robot that starts outside
  falls whatever the planner does (`true_start_margin`);
- tipped: the run ended fallen (`SimulationResult.tipped`);
- lift-off: the first time a support carried under 1 N, and how long, in all, any did;
- the margin: the least ZMP margin from the state the planner reads, and how long it lay
  within δ (`controller.zmp_margin`) of an edge (or past it);
- the largest tilt of the trunk;
- wheel slip: its largest speed, how long a wheel slid faster than 5 mm/s, and the farthest a
  wheel slid (its slip speed integrated over the run);
- the share of samples with an actuator at its effort limit;
- tracking: the hand's RMS error, its largest, the mean of its worst 10 % of samples, its final;
- done: the final error within 10 mm, at rest and standing (`SimulationResult.done`);
- the shares of control periods relaxed (TASK_RELAXED) and stopped (SAFE_STOP,
  LEAST_TIPPING_STOP), and the solver fallbacks (DAQP's answers refused, the reference path's taken);
- the command's smoothness: each joint's RMS acceleration and its sign changes per second;
- the controller's own wall time per update (`UpdateTimes`): p50, p99, largest, and p99 over Δt.

A time is a stretch of samples (`SimulationResult.time_where`), measured to the first sample
after it; every figure is finite, or left blank where it has no value (no lift-off, a
planner whose updates are not timed).
"""

import json
import time
from contextlib import contextmanager

import numpy as np

from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.simulation.run import SimulationResult

WORST_SHARE = 0.10  # the worst 10 % of samples of the tracking error
RUN_COLUMNS = [
    "true_start_margin_m", "tipped", "first_lift_off_s", "lifted_time_s", "min_margin_m", "near_edge_time_s",
    "max_tilt_deg",
    "max_slip_speed_m_s", "slipping_time_s", "slid_distance_m", "saturated_fraction",
    "tracking_rmse_m", "max_tracking_error_m", "worst_10pc_tracking_error_m", "final_tracking_error_m", "done",
    "relaxed_fraction", "stopped_fraction", "solver_fallbacks", "acceleration_rms", "sign_changes_per_s",
    "update_p50_ms", "update_p99_ms", "update_max_ms", "update_p99_over_period",
]


class UpdateTimes:
    """The wall time of each of a controller's updates, and its solver's fallbacks, while `timing`.

    Times an StcQp's `solve_unchecked` (the controller's whole update but for reading its ports) and counts
    its SolverCascade's calls of the reference path after DAQP (`solvers.SolverCascade.reference`).
    The StcQp's methods are its own again when `timing` ends.

    Attributes:
        seconds: The wall time of each update (s).
        fallbacks: How many programs went to the reference path.
    """

    def __init__(self):
        self.seconds, self.fallbacks = [], 0

    @contextmanager
    def timing(self, qp):
        """Times `qp` (an StcQp, or None for nothing to time) within the block."""
        if qp is None:
            yield self
            return
        solve, reference = qp.solve_unchecked, qp.solvers.reference  # what the controller calls

        def timed_solve(*args, **kwargs):
            start = time.perf_counter()
            try:
                return solve(*args, **kwargs)
            finally:
                self.seconds.append(time.perf_counter() - start)

        def counted_reference(*args, **kwargs):
            self.fallbacks += qp.solvers.solver == "daqp"
            return reference(*args, **kwargs)

        qp.solve_unchecked, qp.solvers.reference = timed_solve, counted_reference
        try:
            yield self
        finally:
            del qp.solve_unchecked, qp.solvers.reference  # the class's methods again


def true_start_margin(diagram) -> float:
    """How far the true robot's centre of mass lies inside its support polygon at the start (m,
    negative outside): the contact plant's, with the faults' masses (`StcDiagram.set_true_robot`)
    and payload, in its settled state, projected along the trunk's z.

    Args:
        diagram: The run's StcDiagram, in contact mode.

    Returns:
        The margin (m).
    """
    context = diagram.CreateDefaultContext()
    diagram.set_true_robot(context)
    plant = diagram.contact_plant
    plant_context = plant.GetMyContextFromRoot(context)
    base = plant.GetBodyByName(diagram.scenario.robot.base_body)
    centre = plant.CalcCenterOfMassPositionInWorld(plant_context, [base.model_instance()])
    in_trunk = plant.EvalBodyPoseInWorld(plant_context, base).inverse() @ centre
    return float(diagram.robot.polygon.margin(in_trunk[:2]))


def run_metrics(result: SimulationResult, zmp_margin: float, updates: UpdateTimes | None = None,
                start_margin: float | None = None) -> dict:
    """The RUN_COLUMNS of one contact run (module docstring).

    Args:
        result: Its SimulationResult (contact mode).
        zmp_margin: δ (m) of its planner.
        updates: Its controller's UpdateTimes, or None where its updates were not timed.
        start_margin: Its `true_start_margin` (m), or None where not known.

    Returns:
        Column → value (None for a blank cell).
    """
    t, period = result.t, result.control_period
    error = result.tracking_error()
    worst = np.sort(error)[-max(1, int(np.ceil(WORST_SHARE * error.size))):]
    counts = result.periods_by_status
    periods = max(int(np.sum(counts)), 1)
    stopped = counts[ControllerStatus.SAFE_STOP] + counts[ControllerStatus.LEAST_TIPPING_STOP]
    slid = [float(np.trapezoid(column, t)) if t.size > 1 else 0.0 for column in result.wheel_slip.T]
    seconds = np.asarray(updates.seconds if updates is not None else [])
    timed = seconds.size > 0
    return {
        "true_start_margin_m": start_margin,
        "tipped": bool(result.tipped),
        "first_lift_off_s": result.lift_off_time(),
        "lifted_time_s": result.time_where(~result.all_supports_loaded()),
        "min_margin_m": float(np.min(result.margin)),
        "near_edge_time_s": result.time_where(result.margin < zmp_margin),
        "max_tilt_deg": float(np.degrees(np.max(result.tilt))),
        "max_slip_speed_m_s": float(np.max(result.wheel_slip)),
        "slipping_time_s": result.time_where(result.slipping()),
        "slid_distance_m": max(slid),
        "saturated_fraction": float(np.mean(result.saturated())),
        "tracking_rmse_m": float(np.sqrt(np.mean(error ** 2))),
        "max_tracking_error_m": float(np.max(error)),
        "worst_10pc_tracking_error_m": float(np.mean(worst)),
        "final_tracking_error_m": float(error[-1]),
        "done": result.done(),
        "relaxed_fraction": float(counts[ControllerStatus.TASK_RELAXED] / periods),
        "stopped_fraction": float(stopped / periods),
        "solver_fallbacks": updates.fallbacks if updates is not None else None,
        "acceleration_rms": json.dumps([round(float(x), 6) for x in result.acceleration_rms()]),
        "sign_changes_per_s": json.dumps([round(float(x), 4) for x in result.acceleration_sign_changes_per_second()]),
        "update_p50_ms": 1e3 * float(np.percentile(seconds, 50)) if timed else None,
        "update_p99_ms": 1e3 * float(np.percentile(seconds, 99)) if timed else None,
        "update_max_ms": 1e3 * float(np.max(seconds)) if timed else None,
        "update_p99_over_period": float(np.percentile(seconds, 99)) / period if timed else None,
    }


