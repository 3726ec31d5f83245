"""Text summaries of runs: one run's headline numbers, and runs side by side."""

import numpy as np

from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.planning.decision import ControllerStatus
from stc_drake.simulation.contact import LOADED_FORCE, TIPPED_TILT
from stc_drake.simulation.run import SLIP_SPEED


def run_metrics(result, robot):
    """The headline numbers of one run.

    Args:
        result: The run's SimulationResult.
        robot: Its RobotModel.

    Returns:
        (label, unit, value) rows describing the run.
    """
    summary = result.summary()
    rows = [
        ("max u", "N·m", summary["max_u"]),
        ("min margin", "mm", 1e3 * summary["min_margin"]),
        ("max tracking error", "mm", 1e3 * summary["max_tracking_error"]),
        ("peak wheel speed", "rad/s", summary["peak_wheel_speed"]),
    ]
    for name, speed, scale in zip(robot.description.arm_joints, summary["peak_arm_speeds"], robot.arm_scenario_scale):
        rows.append((f"peak {name} speed", "m/s" if scale == 1.0 else "rad/s", speed))
    rows += [
        ("final heading", "deg", summary["final_heading_deg"]),
    ]
    names = robot.description.wheel_joints + robot.description.arm_joints
    prismatic = [False] * WHEEL_COUNT + list(robot.arm_scenario_scale == 1.0)
    rows += [(f"{name} acceleration RMS", "m/s²" if linear else "rad/s²", value)
             for name, linear, value in zip(names, prismatic, summary["acceleration_rms"])]
    rows += [(f"{name} acceleration sign changes", "1/s", value)
             for name, value in zip(names, summary["acceleration_sign_changes_per_s"])]
    rows += [
        ("final static margin", "mm", 1e3 * summary["final_static_margin"]),
        ("control periods", "", summary["control_periods"]),
        ("task relaxed periods", "", summary["task_relaxed_periods"]),
        ("  of them within the state's noise", "", summary["task_relaxed_within_noise_periods"]),
        ("safe stop periods", "", summary["safe_stop_periods"]),
        ("least-tipping stop periods", "", summary["least_tipping_stop_periods"]),
        ("tilted periods", "", summary["tilted_periods"]),
        ("recovering periods", "", summary["recovering_periods"]),
    ]
    rows += [(f"periods with {family.replace('_', ' ')} rows binding", "", count)
             for family, count in summary["binding_periods"].items()]
    if result.contact:
        rows += [(f"min normal force p{i + 1}", "N", force) for i, force in enumerate(summary["min_normal_forces"])]
        lift_off = summary["lift_off_time"]
        tip = summary["tip_time"]
        rows += [
            ("lift-off time", "s", "never" if lift_off is None else lift_off),
            ("max tilt", "deg", summary["max_tilt_deg"]),
            ("time the trunk passed 5°", "s", "never" if tip is None else tip),
            ("tipped", "", "yes" if summary["tipped"] else "no"),
            ("times a support carried under 1 N", "", summary["support_lifts"]),
            ("  of them at the start", "", summary["start_lifts"]),
            ("recoveries from a tilt", "", summary["recoveries"]),
            ("centre of pressure to ZMP", "mm RMS", 1e3 * summary["centre_of_pressure_rms"]),
            ("max wheel slip", "mm/s", 1e3 * summary["max_wheel_slip"]),
            ("samples with a wheel slipping", "", summary["slipping_samples"]),
            ("samples with an actuator saturated", "", summary["saturated_samples"]),
            ("min margin at the true state", "mm", 1e3 * summary["min_true_state_margin"]),
        ]
    if "min_clearance" in summary:
        rows.append(("least obstacle clearance", "mm", 1e3 * summary["min_clearance"]))
    return rows


def tipping_warnings(result):
    """One line for each way the run tipped.

    Args:
        result: The run's SimulationResult.

    Returns:
        The lines: the ZMP outside the polygon, a fall on contact physics, a tilt come back from,
        a recovery, a support unloaded, a slip, a saturated actuator, an unstable end.
    """
    lines = []
    excursion = result.excursions()
    if excursion is not None:
        first, duration, depth = excursion
        lines.append(f"the zero-moment point left the support polygon at t = {first:.3f} s, for "
                     f"{duration:.3f} s in all, at most {1e3 * depth:.1f} mm outside: the robot tips over")
    if result.contact and result.tipped:
        lines.append(fall_warning(result))
    if result.contact and result.tilt_recovered() is not None:
        tilt, when = result.tilt_recovered()
        lines.append(f"the trunk tilted up to {np.degrees(tilt):.1f}° at t = {when:.3f} s and came back: it ends "
                     f"standing, {np.degrees(result.tilt[-1]):.2f}° from level")
    recoveries = result.recoveries()
    if recoveries:
        start, duration = recoveries[0]
        more = f" ({len(recoveries)} times in all)" if len(recoveries) > 1 else ""
        lines.append(f"the robot tilted off a support at t = {start:.3f} s and recovered (RECOVERING) for "
                     f"{duration:.3f} s{more}")
    tilted = np.flatnonzero(result.status == ControllerStatus.TILTED)
    if tilted.size:
        lines.append(f"the robot tilted off a support at t = {float(result.t[tilted[0]]):.3f} s, the recovery off "
                     f"(TILTED in {tilted.size} samples): the planner went on as if it stood")
    if result.contact:
        lines += lift_warnings(result)
    if result.contact and np.any(result.slipping()):
        first = float(result.t[result.slipping()][0])
        lines.append(f"a wheel slipped: faster than {1e3 * SLIP_SPEED:g} mm/s from t = {first:.3f} s, at most "
                     f"{1e3 * np.max(result.wheel_slip):.1f} mm/s")
    if result.contact and np.any(result.saturated()):
        saturated = result.saturated()
        lines.append(f"an actuator saturated: at its effort limit in {np.count_nonzero(saturated)} samples, "
                     f"from t = {float(result.t[saturated][0]):.3f} s")
    if result.static_margin[-1] <= 0:
        lines.append(f"the run ends statically unstable: at rest its centre of mass lies "
                     f"{-1e3 * result.static_margin[-1]:.1f} mm outside the support polygon")
    return lines


def tipped(result) -> bool:
    """Whether the run tipped, as --fail-on-tip takes it: the ZMP left the support polygon, the run
    ends statically unstable, or (on contact physics) the robot fell over."""
    return bool(result.excursions() is not None or result.static_margin[-1] <= 0
                or (result.contact and result.tipped))


def fall_warning(result) -> str:
    """The line on a contact run that fell: when the trunk passed 5°, which support it tipped off
    and since when (`SimulationResult.fall_lift_off`), the run's first lift of a support
    (`SimulationResult.support_lifts`) and the largest tilt."""
    lifts = result.support_lifts()
    tip, fall, first = result.tip_time(), result.fall_lift_off(), lifts[0][1] if lifts else None
    if tip is None:
        what = "the supports still loaded span no polygon"
    elif fall is None:
        what = f"the trunk passed {np.degrees(TIPPED_TILT):g}° at t = {tip:.3f} s"
    else:
        what = (f"the trunk passed {np.degrees(TIPPED_TILT):g}° at t = {tip:.3f} s, support p{fall[0] + 1} off the "
                f"ground since t = {fall[1]:.3f} s")
    earlier = (f" (the run's first lift of a support at t = {first:.3f} s)"
               if first is not None and (fall is None or first < fall[1]) else "")
    return (f"the robot fell over on contact physics: {what}{earlier}, and it tilted up to "
            f"{np.degrees(np.max(result.tilt)):.1f}°")


def lift_warnings(result) -> list[str]:
    """A line for each support that carried under 1 N for longer than a control period: in the
    run itself (when first, how long, how often, how long in all), and at its start apart
    (`SimulationResult.start_lifts`: the loads settling afresh under the actuators)."""
    lines = []
    for support in sorted({lift[0] for lift in result.support_lifts()}):
        lifts = [lift for lift in result.support_lifts() if lift[0] == support]
        _, start, duration = lifts[0]
        more = (f" ({len(lifts)} times, {sum(lift[2] for lift in lifts):.3f} s in all)" if len(lifts) > 1 else "")
        lines.append(f"support p{support + 1} carried under {LOADED_FORCE:g} N for {duration:.3f} s from "
                     f"t = {start:.3f} s{more}")
    for support, start, duration in result.start_lifts():
        lines.append(f"at the start, support p{support + 1} carried under {LOADED_FORCE:g} N for {duration:.3f} s "
                     f"from t = {start:.3f} s, as the actuators took the joints over from the settling's hold "
                     f"(it began the run with {result.normal_forces[0, support]:.1f} N)")
    return lines


def format_summary(result, robot):
    """One run's `run_metrics` as text, a line each.

    Args:
        result: The run's SimulationResult.
        robot: Its RobotModel.

    Returns:
        The text.
    """
    lines = []
    metrics = run_metrics(result, robot)
    width = max(28, 2 + max(len(label) for label, _, _ in metrics))
    for label, unit, value in metrics:
        number = _cell(value, 10)
        unit = "" if isinstance(value, str) else unit  # "never" has no unit
        lines.append(f"{label:<{width}}{number} {unit}".rstrip())
    return "\n".join(lines)


def comparison_table(results, robot):
    """Runs side by side, as a text table.

    Args:
        results: Maps a label to a SimulationResult.
        robot: Their RobotModel.

    Returns:
        The table as text.
    """
    labels = list(results)
    metrics, columns = _aligned_metrics(results, robot)
    width = max(12, *(len(label) + 2 for label in labels))
    names = [name + (f" ({unit})" if unit else "") for name, unit in metrics]
    name_width = max(32, 2 + max(len(name) for name in names))  # long joint names stay in line
    lines = [f"{'':<{name_width}}" + "".join(f"{label:>{width}}" for label in labels)]
    for (metric, _), name in zip(metrics, names):
        lines.append(f"{name:<{name_width}}" + "".join(_cell(column.get(metric, NOT_COUNTED), width)
                                                       for column in columns))
    return "\n".join(lines)


def comparison_csv(results, robot):
    """Runs side by side, as CSV: a row per metric, a column per run.

    Args:
        results: Maps a label to a SimulationResult.
        robot: Their RobotModel.

    Returns:
        The CSV text.
    """
    labels = list(results)
    metrics, columns = _aligned_metrics(results, robot)
    lines = ["metric,unit," + ",".join(labels)]
    for name, unit in metrics:
        lines.append(f"{name},{unit}," + ",".join(
            value if isinstance(value, str) else repr(value)
            for value in (column.get(name, NOT_COUNTED) for column in columns)))
    return "\n".join(lines) + "\n"


NOT_COUNTED = "—"  # a run whose planner has no rows of a family counts none of their binding


def _aligned_metrics(results, robot):
    """([(metric, unit)] in the order they first appear, and each run's {metric: value}): runs whose
    planners have different row families have different binding rows."""
    metrics, columns = {}, []
    for result in results.values():
        rows = run_metrics(result, robot)
        for name, unit, _ in rows:
            metrics.setdefault(name, unit)
        columns.append({name: value for name, _, value in rows})
    return list(metrics.items()), columns


def _cell(value, width):
    """A right-aligned table cell: text as it is, integers whole, numbers to 3 decimals."""
    if isinstance(value, str):
        return f"{value:>{width}}"
    return f"{value:>{width}d}" if isinstance(value, int) else f"{value:>{width}.3f}"
