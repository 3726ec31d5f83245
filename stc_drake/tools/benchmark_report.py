"""A benchmark's report: `DIR/report.md`, and `DIR/report.html` with its figures inside, which
opens offline.

It shows the tip rate per planner and fault class with its 95 % Wilson interval; the price of
safety, the tip rate against the done rate, one point per planner and fault class; the
distribution of each planner's least ZMP margin; and each planner's worst runs, each with the
one command that runs it again (`worst_command`: its whole scenario is written to
`DIR/worst/HASH.yaml`).
"""

import base64
import html
import io
from pathlib import Path

import numpy as np

from stc_drake.tools.benchmark_spec import BenchmarkRun, BenchmarkSpec

WORST_PER_PLANNER = 3
WORST = "worst"  # DIR's folder of the worst runs' scenarios
FIGURE_DPI = 110


def worst_runs(rows: list[dict], planner: str, count: int = WORST_PER_PLANNER) -> list[dict]:
    """A planner's worst runs: those that tipped from a start inside their polygon, then those
    that tipped from one outside (which no planner holds), then those with the least ZMP margin.

    Args:
        rows: The runs' rows (an error's row left out).
        planner: The planner's name.
        count: How many.

    Returns:
        Up to `count` rows, worst first.
    """
    good = [row for row in rows if row["planner"] == planner and not row["error"]]
    def badness(row):
        start = _float(row.get("true_start_margin_m"))
        tipped = row["tipped"] == "true"
        return (not (tipped and (start is None or start >= 0.0)), not tipped, float(row["min_margin_m"]))

    return sorted(good, key=badness)[:count]


def worst_command(out: Path, digest: str) -> str:
    """The command that runs again the run of scenario hash `digest` (its scenario, contact mode
    and all, in `out/worst/`), writing its outputs beside it."""
    return f"stc-drake simulate {out / WORST / (digest + '.yaml')} --out {out / WORST / digest}"


def write_report(out: Path, spec: BenchmarkSpec, rows: list[dict], runs: list[BenchmarkRun]) -> None:
    """Writes `out/report.md` and `out/report.html`, and the worst runs' scenarios.

    Args:
        out: The benchmark's folder, with its summary.csv written.
        spec: The BenchmarkSpec.
        rows: The runs' rows, in the spec's order.
        runs: The BenchmarkRuns.
    """
    from stc_drake.tools.benchmark import summary_rows  # the summary's own rows

    summary = summary_rows(rows, spec)
    scenarios = {run.digest: run for run in runs}
    (out / WORST).mkdir(exist_ok=True)
    worst = {}
    for planner in spec.planners:
        worst[planner.name] = worst_runs(rows, planner.name)
        for row in worst[planner.name]:
            path = out / WORST / f"{row['scenario_hash']}.yaml"
            path.write_text(scenarios[row["scenario_hash"]].scenario_text() + "\n", encoding="utf-8")
    figures = {"tip_rates": _tip_rate_figure(summary, spec), "price_of_safety": _price_figure(summary, spec),
               "margins": _margin_figure(rows, spec)}
    failed = [row for row in rows if row["error"]]
    sections = _sections(summary, rows, worst, failed, out)
    figure_files(out, figures)
    (out / "report.md").write_text(_markdown(sections, figures.keys()), encoding="utf-8")
    (out / "report.html").write_text(_html(sections, figures), encoding="utf-8")


def _percent(rate, low, high):
    return f"{100 * rate:.0f} % [{100 * low:.0f}, {100 * high:.0f}]"


def _sections(summary, rows, worst, failed, out):
    """(title, header, rows) of each table of the report."""
    rates = [[entry["planner"], entry["fault"], str(entry["runs"]), str(entry["started_outside"]),
              _percent(entry["tip_rate"], entry["tip_low"], entry["tip_high"]),
              str(entry["tipped_from_inside"]),
              _percent(entry["lift_off_rate"], entry["lift_off_low"], entry["lift_off_high"]),
              _percent(entry["done_rate"], entry["done_low"], entry["done_high"]),
              _mm(entry["tracking_rmse_median_m"]), _mm(entry["tracking_rmse_p95_m"]),
              f"{100 * entry['relaxed_fraction_mean']:.0f} %", f"{100 * entry['stopped_fraction_mean']:.0f} %",
              _ratio(entry["update_p99_over_period_median"]), _ratio(entry["update_p99_over_period_p95"])]
             for entry in summary if entry["runs"]]
    families = []
    for planner in dict.fromkeys(entry["planner"] for entry in summary):
        for family in dict.fromkeys(row["scenario"] for row in rows):
            runs = [row for row in rows if row["planner"] == planner and row["scenario"] == family and not row["error"]]
            if runs:
                tipped, done = (sum(row[key] == "true" for row in runs) for key in ("tipped", "done"))
                families.append([planner, family, str(len(runs)), str(tipped), str(done),
                                 f"{100 * np.mean([float(row['relaxed_fraction']) for row in runs]):.0f} %",
                                 f"{100 * np.mean([float(row['stopped_fraction']) for row in runs]):.0f} %",
                                 _mm(float(np.median([float(row["tracking_rmse_m"]) for row in runs])))])
    worst_rows = []
    for planner, rows in worst.items():
        for row in rows:
            command = worst_command(out, row["scenario_hash"])
            worst_rows.append([planner, row["scenario"], row["fault"], row["seed"],
                               "tipped" if row["tipped"] == "true" else "standing",
                               _mm(_float(row["true_start_margin_m"])),
                               _mm(float(row["min_margin_m"])), f"{float(row['max_tilt_deg']):.1f}°",
                               f"`{command}`"])
    sections = [
        ("Per planner and fault class",
         ["planner", "faults", "runs", "started outside", "tipped (95 % CI)", "tipped from inside",
          "lifted off (95 % CI)", "done (95 % CI)",
          "tracking RMSE median", "p95", "relaxed", "stopped", "update p99/Δt median", "p95"], rates),
        ("Per planner and scenario family, every fault class",
         ["planner", "scenario", "runs", "tipped", "done", "relaxed", "stopped", "tracking RMSE median"], families),
        ("The worst runs of each planner",
         ["planner", "scenario", "faults", "seed", "end", "true start margin", "least margin", "largest tilt",
          "run it again"],
         worst_rows),
    ]
    if failed:
        sections.append(("Runs that raised", ["planner", "scenario", "faults", "seed", "error"],
                         [[row["planner"], row["scenario"], row["fault"], row["seed"], row["error"]]
                          for row in failed]))
    return sections


def _float(text):
    return float(text) if text not in ("", None) else None


def _mm(metres):
    return "" if metres is None else f"{1e3 * metres:.1f} mm"


def _ratio(value):
    return "" if value is None else f"{value:.3f}"


def _markdown(sections, figure_names):
    lines = ["# Tip-over benchmark", ""]
    for name in figure_names:
        lines += [f"![{name}]({name}.png)", ""]
    for title, header, rows in sections:
        lines += [f"## {title}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
        lines.append("")
    return "\n".join(lines)


def _html(sections, figures):
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>Tip-over benchmark</title>",
             "<style>body{font-family:sans-serif;max-width:1200px;margin:auto}table{border-collapse:collapse;"
             "font-size:13px}td,th{border:1px solid #bbb;padding:3px 6px}code{font-size:11px}</style></head><body>",
             "<h1>Tip-over benchmark</h1>"]
    for name, png in figures.items():
        parts.append(f"<img alt='{name}' src='data:image/png;base64,{base64.b64encode(png).decode()}'><br>")
    for title, header, rows in sections:
        parts.append(f"<h2>{html.escape(title)}</h2><table><tr>"
                     + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>")
        for row in rows:
            cells = [str(c) for c in row]
            parts.append("<tr>" + "".join(
                f"<td><code>{html.escape(c[1:-1])}</code></td>" if c.startswith("`") else f"<td>{html.escape(c)}</td>"
                for c in cells) + "</tr>")
        parts.append("</table>")
    parts.append("</body></html>")
    return "\n".join(parts)


def _png(figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=FIGURE_DPI, bbox_inches="tight")
    import matplotlib.pyplot as plt
    plt.close(figure)
    return buffer.getvalue()


def _figure(width=9.0, height=4.0):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt.subplots(figsize=(width, height))


def _bars(rates, lows, highs) -> np.ndarray:
    """Matplotlib's error bars (%) of rates and their intervals: below and above, never negative
    (an interval's end is the rate itself, to the last digit, for 0 of n and n of n)."""
    rates, lows, highs = (100 * np.asarray(values, dtype=float) for values in (rates, lows, highs))
    return np.maximum(np.array([rates - lows, highs - rates]), 0.0)


def _tip_rate_figure(summary, spec):
    figure, axes = _figure()
    planners, faults = [p.name for p in spec.planners], [f.name for f in spec.faults]
    width = 0.8 / len(planners)
    for i, planner in enumerate(planners):
        entries = {e["fault"]: e for e in summary if e["planner"] == planner and e["runs"]}
        x = np.array([j + (i - (len(planners) - 1) / 2) * width for j, fault in enumerate(faults) if fault in entries])
        chosen = [entries[fault] for fault in faults if fault in entries]
        rates = np.array([100 * e["tip_rate"] for e in chosen])
        errors = _bars([e["tip_rate"] for e in chosen], [e["tip_low"] for e in chosen],
                       [e["tip_high"] for e in chosen])
        axes.bar(x, rates, width * 0.9, color=f"C{i}", label=planner)
        axes.errorbar(x, rates, yerr=errors, fmt="o", color=f"C{i}", markersize=3, capsize=2, linewidth=0.8)
        for x_k, entry in zip(x, chosen):
            axes.annotate(f"{entry['tipped']}/{entry['runs']}", (x_k, 100 * entry["tip_high"]), ha="center",
                          va="bottom", fontsize=6, rotation=90, xytext=(0, 2), textcoords="offset points")
    axes.set_xticks(range(len(faults)), faults)
    axes.set_ylim(0, 115)
    axes.set_ylabel("runs that tipped (%)")
    axes.set_title("Tip rate per planner and fault class (bars: 95 % Wilson intervals; labels: tipped/runs)")
    axes.legend(fontsize=8, ncol=len(planners))
    return _png(figure)


def _price_figure(summary, spec):
    figure, axes = _figure(8.0, 5.5)
    markers = "osD^vP*X<>"
    faults = {fault.name: markers[i % len(markers)] for i, fault in enumerate(spec.faults)}
    count = len(spec.planners)
    for i, planner in enumerate(spec.planners):
        offset = (i - (count - 1) / 2) * 0.8  # points a little apart, so that equal ones stay visible
        for entry in (e for e in summary if e["planner"] == planner.name and e["runs"]):
            done, tipped = 100 * entry["done_rate"] + offset, 100 * entry["tip_rate"] + offset
            axes.errorbar(done, tipped,
                          xerr=_bars([entry["done_rate"]], [entry["done_low"]], [entry["done_high"]]),
                          yerr=_bars([entry["tip_rate"]], [entry["tip_low"]], [entry["tip_high"]]),
                          fmt=faults[entry["fault"]], color=f"C{i}", markersize=7, capsize=0, elinewidth=0.6,
                          alpha=0.85, ecolor=(*matplotlib_colour(f"C{i}"), 0.3))
    for i, planner in enumerate(spec.planners):
        axes.plot([], [], "s", color=f"C{i}", label=planner.name)
    for fault, marker in faults.items():
        axes.plot([], [], marker, color="grey", label=f"faults: {fault}")
    axes.set_xlim(-5, 105)
    axes.set_ylim(-5, 105)
    axes.set_xlabel("runs done: within 10 mm of the path's end, at rest, standing (%)")
    axes.set_ylabel("runs that tipped (%)")
    axes.set_title("The price of safety: tip rate against done rate (lines: 95 % Wilson intervals)")
    axes.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return _png(figure)


def matplotlib_colour(name):
    """The (r, g, b) of a Matplotlib colour name."""
    from matplotlib.colors import to_rgb
    return to_rgb(name)


def _margin_figure(rows, spec):
    figure, axes = _figure()
    rng = np.random.default_rng(0)  # the points' jitter across their box
    labels = []
    for i, planner in enumerate(spec.planners):
        good = [row for row in rows if row["planner"] == planner.name and not row["error"]]
        if not good:
            continue
        labels.append(planner.name)
        margins = np.array([1e3 * float(row["min_margin_m"]) for row in good])
        tipped = np.array([row["tipped"] == "true" for row in good])
        position = len(labels)
        axes.boxplot([margins], positions=[position], whis=(0, 100), widths=0.6, showfliers=False)
        jitter = position + rng.uniform(-0.2, 0.2, margins.size)
        axes.scatter(jitter[~tipped], margins[~tipped], s=8, color=f"C{i}", alpha=0.6)
        axes.scatter(jitter[tipped], margins[tipped], s=14, color=f"C{i}", marker="x")
    axes.set_xticks(range(1, len(labels) + 1), labels)
    axes.axhline(0.0, color="k", linewidth=0.8)
    axes.set_yscale("symlog", linthresh=10.0)  # a fall's margin is hundreds of mm out; a stand's, tens in
    axes.set_yticks([-300, -100, -30, -10, 0, 10, 30, 100])
    axes.set_yticklabels(["−300", "−100", "−30", "−10", "0", "10", "30", "100"])
    axes.set_ylabel("least ZMP margin (mm, symlog)")
    axes.set_title("The least ZMP margin of each run (× tipped; box: quartiles, whiskers: min and max)")
    return _png(figure)


def figure_files(out: Path, figures: dict) -> None:
    """Writes each figure's PNG beside the Markdown report."""
    for name, png in figures.items():
        (out / f"{name}.png").write_bytes(png)

