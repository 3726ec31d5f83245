"""A sweep's variants side by side: how often each tipped, did its task, gave way and stopped.

The tip and done rates come with their 95 % Wilson score intervals, which hold for the few
runs and the rates near 0 or 1 that a soak gives, where the normal approximation does not.
"""

import math

from stc_drake.tools.sweep_spec import VARIANT

WILSON_Z = 1.959964  # the normal quantile of a two-sided 95 % interval
PERIOD_COLUMNS = ("ok_periods", "task_relaxed_periods", "safe_stop_periods", "least_tipping_stop_periods",
                  "tilted_periods", "recovering_periods")


def wilson_interval(successes: int, trials: int, z: float = WILSON_Z) -> tuple[float, float]:
    """The Wilson score interval (low, high) of a rate of `successes` in `trials`.

    Args:
        successes: k ≥ 0.
        trials: n ≥ k; 0 gives (0, 1).
        z: The normal quantile of the interval (1.96 for 95 %).

    Returns:
        (low, high), within [0, 1].
    """
    if trials == 0:
        return 0.0, 1.0
    rate, n = successes / trials, trials
    centre = (rate + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(rate * (1 - rate) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def variant_figures(rows: list[dict]) -> list[dict]:
    """Per variant, in the order the table first names them: its runs, the tipped and done counts
    and rates with their Wilson intervals, the fractions of all its control periods relaxed,
    stopped (SAFE_STOP and LEAST_TIPPING_STOP) and recovering, and its largest tilt (degrees).

    Args:
        rows: A sweep table's rows (`sweep.read_table`) of a spec with variants; a row with an
            error counts as a run that failed, apart. A kinematic sweep has no tilt (nan) and
            never tips.

    Returns:
        One dict per variant.
    """
    names = list(dict.fromkeys(row.get(VARIANT, "") for row in rows))
    figures = []
    for name in names:
        runs = [row for row in rows if row.get(VARIANT, "") == name]
        good = [row for row in runs if not row["error"]]
        tipped = sum(row["tipped"] == "true" for row in good)
        done = sum(row["done"] == "true" for row in good)
        periods = {column: sum(int(float(row.get(column) or 0)) for row in good) for column in PERIOD_COLUMNS}
        total = max(sum(periods.values()), 1)
        figures.append({
            "variant": name, "runs": len(good), "failed": len(runs) - len(good),
            "tipped": tipped, "tip_rate": tipped / max(len(good), 1),
            "tip_interval": wilson_interval(tipped, len(good)), "done": done,
            "done_rate": done / max(len(good), 1), "done_interval": wilson_interval(done, len(good)),
            "relaxed_fraction": periods["task_relaxed_periods"] / total,
            "stopped_fraction": (periods["safe_stop_periods"] + periods["least_tipping_stop_periods"]) / total,
            "recovering_fraction": periods["recovering_periods"] / total,
            "max_tilt_deg": max((float(row["max_tilt_deg"]) for row in good if row.get("max_tilt_deg")),
                                default=float("nan")),
        })
    return figures


def format_variants(figures: list[dict]) -> str:
    """The `variant_figures` as an aligned text table, rates in % with their 95 % intervals."""
    def rate(k, n, interval):
        return f"{k}/{n} = {100 * k / max(n, 1):.1f} % [{100 * interval[0]:.1f}, {100 * interval[1]:.1f}]"

    header = ("variant", "tipped (95 % Wilson)", "done (95 % Wilson)", "relaxed", "stopped", "recovering",
              "max tilt", "")
    lines = [[f["variant"], rate(f["tipped"], f["runs"], f["tip_interval"]),
              rate(f["done"], f["runs"], f["done_interval"]), f"{100 * f['relaxed_fraction']:.1f} %",
              f"{100 * f['stopped_fraction']:.1f} %", f"{100 * f['recovering_fraction']:.1f} %",
              f"{f['max_tilt_deg']:.1f}°", f"{f['failed']} failed" if f["failed"] else ""]
             for f in figures]
    widths = [max(len(row[i]) for row in [header, *lines]) for i in range(len(header))]
    return "\n".join("  ".join(cell.ljust(width) for cell, width in zip(row, widths)).rstrip()
                     for row in [header, *lines])
