"""Text summaries of runs: one run's headline numbers, and runs side by side."""


def run_metrics(result, robot):
    """(label, unit, value) rows describing one run."""
    summary = result.summary()
    rows = [
        ("max u", "N·m", summary["max_u"]),
        ("min margin", "mm", 1e3 * summary["min_margin"]),
        ("max tracking error", "mm", 1e3 * summary["max_tracking_error"]),
        ("peak wheel speed", "rad/s", summary["peak_wheel_speed"]),
    ]
    for name, speed in zip(robot.description.arm_joints, summary["peak_arm_speeds"]):
        rows.append((f"peak {name} speed", "rad/s", speed))
    rows += [
        ("final heading", "deg", summary["final_heading_deg"]),
        ("task relaxed periods", "", summary["task_relaxed_periods"]),
        ("safe stop periods", "", summary["safe_stop_periods"]),
    ]
    return rows


def format_summary(result, robot):
    lines = []
    for label, unit, value in run_metrics(result, robot):
        number = f"{value:10d}" if isinstance(value, int) else f"{value:10.3f}"
        lines.append(f"{label:<24}{number} {unit}".rstrip())
    return "\n".join(lines)


def comparison_table(results, robot):
    """Runs side by side: `results` maps a label to a SimulationResult. Returns text."""
    labels = list(results)
    columns = [run_metrics(results[label], robot) for label in labels]
    width = max(12, *(len(label) + 2 for label in labels))
    header = f"{'':<32}" + "".join(f"{label:>{width}}" for label in labels)
    lines = [header]
    for i, (name, unit, _) in enumerate(columns[0]):
        cells = []
        for column in columns:
            value = column[i][2]
            cells.append(f"{value:>{width}d}" if isinstance(value, int) else f"{value:>{width}.3f}")
        lines.append(f"{name + (f' ({unit})' if unit else ''):<32}" + "".join(cells))
    return "\n".join(lines)


def comparison_csv(results, robot):
    labels = list(results)
    columns = [run_metrics(results[label], robot) for label in labels]
    lines = ["metric,unit," + ",".join(labels)]
    for i, (name, unit, _) in enumerate(columns[0]):
        lines.append(f"{name},{unit}," + ",".join(repr(column[i][2]) for column in columns))
    return "\n".join(lines) + "\n"
