"""The wire's price and timing: the wall time of a contact run over LCM in one process against
the same run without a wire, and the planner's latency over the wire at real time."""

import statistics
import time

from stc_drake.config.loading import load_scenario
from stc_drake.hardware.over_lcm import simulate_over_lcm
from stc_drake.simulation.run import simulate

WIRE_SCENARIO = "paper_sim2"
REAL_TIME_PERIODS = (0.02, 0.005)  # s


def contact_scenario(period: float | None = None):
    """The paper's simulation 2 on contact physics, at `period` (s) or its own."""
    overrides = ["simulation.mode=contact"] + ([f"controller.period={period}"] if period else [])
    return load_scenario(WIRE_SCENARIO, overrides=overrides)


def wire_overhead(runs: int) -> dict:
    """Median wall times (s) of `runs` contact runs of simulation 2 with and without the wire, taken
    in turn, and the wire's share of the run without it."""
    scenario = contact_scenario()
    direct, wired = [], []
    for _ in range(runs):
        start = time.perf_counter()
        simulate(scenario)
        direct.append(time.perf_counter() - start)
        start = time.perf_counter()
        simulate_over_lcm(scenario)
        wired.append(time.perf_counter() - start)
    contact, over_lcm = statistics.median(direct), statistics.median(wired)
    return {"runs": runs, "contact_wall_s": contact, "over_lcm_wall_s": over_lcm, "extra": over_lcm / contact - 1.0}


def real_time_latency(periods=REAL_TIME_PERIODS) -> list[dict]:
    """For each control period (s): simulation 2 over LCM paced at real time, with its latency
    and jitter (p50, p99, max, s) and the deadlines missed."""
    rows = []
    for period in periods:
        run = simulate_over_lcm(contact_scenario(period), realtime_rate=1.0)
        rows.append({"period_s": period, "periods": run.wire.planner_command["sent"], **run.wire.timing})
    return rows


def format_wire(figures: dict) -> list[str]:
    """The wire's figures as lines of text."""
    overhead = figures["overhead"]
    lines = ["", f"over LCM, simulation 2 on contact physics, median of {overhead['runs']}: "
                 f"{overhead['contact_wall_s']:.2f} s without the wire, {overhead['over_lcm_wall_s']:.2f} s with it "
                 f"({overhead['extra']:+.0%})",
             f"{'period (ms)':>12} {'latency p50/p99/max (ms)':>26} {'jitter p50/p99/max (ms)':>25} {'missed':>7}"]
    for row in figures["real_time"]:
        latency, jitter = row["latency"], row["jitter"]
        lines.append(f"{1e3 * row['period_s']:>12.0f} {1e3 * latency['p50']:>10.2f} / {1e3 * latency['p99']:.2f} / "
                     f"{1e3 * latency['max']:<6.2f} {1e3 * jitter['p50']:>9.2f} / {1e3 * jitter['p99']:.2f} / "
                     f"{1e3 * jitter['max']:<6.2f} {row['deadlines_missed']:>7}")
    return lines
