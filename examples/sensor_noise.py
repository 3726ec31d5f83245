"""The planner under the noise a real robot's sensors give, against the goals it is held to.

Each run goes on contact physics with the state measured noisily (and, for TIAGo, a period late
off a robot 10 % heavier), the planner estimating its state (`controller.estimator`, told the
noise): the paper's simulation 2 with a localiser's 1 cm and 1° on the base and 0.05° on the
encoders, and with 1 mm and 0.5° on all; its seeds in a sweep; TIAGo reaching, slowly and fast;
and the reference robot from a start 1.7 mm inside an edge, below the support-force floor,
without and with faults.

    python examples/sensor_noise.py [--seeds N] [--tiago-seeds N] [--no-estimator] [--smoothness-weight W]

(`--no-estimator --smoothness-weight 0` is the planner before the estimate and the smoothness
term: it plans from the measurement as it is, on the paper's cost.)

prints one line per goal: what it asks, what the runs measured (the worst over the seeds), and
whether that meets it. The smoothness figures are over the path, [0, T]: the RMS of the
command's acceleration and how often it turns round (`SimulationResult.acceleration_rms`,
`acceleration_sign_changes_per_second`); "beyond noise-free" is the RMS of the acceleration's
difference from the same run without noise.
"""

import argparse
import warnings

import numpy as np

from stc_drake import UnstableStartWarning, load_scenario, simulate

LOCALISER = "simulation.faults.state_noise={position: 0.01, heading_deg: 1.0, joint_angle_deg: 0.05}"
EVERY_JOINT = ("simulation.faults.state_noise={position: 0.001, heading_deg: 0.5, joint_angle_deg: 0.5, "
               "joint_position: 0.001}")
TIAGO_FAULTS = ("simulation.faults={mass_scale: 1.1, delay_periods: 1, state_noise: {position: 0.001, "
                "heading_deg: 0.2, joint_angle_deg: 0.2, joint_position: 0.001}}")
EDGE_START = "initial_arm_deg=[180.0, -70.0, -100.0]"  # paper_sim2's path; the centre of mass 1.7 mm inside
EDGE_FAULTS = ("simulation.faults={mass_scale: 1.1, delay_periods: 1, friction: 0.7, state_noise: "
               "{position: 0.001, heading_deg: 0.5, joint_angle_deg: 0.5}}")
FLOOR = 2.0  # N: controller.min_support_force, the reference robot's default


def run(name, *overrides, planner=()):
    """The SimulationResult of `name` on contact physics with `overrides`, then the `planner`'s."""
    extra = list(planner)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableStartWarning)
        return simulate(load_scenario(name, overrides=["simulation.mode=contact", *overrides, *extra]))


def hold_travel(result) -> float:
    """The most any arm joint of the true robot moves (degrees) once the path has ended and the
    robot is braked to rest: from T + 0.2 s to the end of the hold."""
    held = result.configuration[result.t >= result.path_duration + 0.2][:, 3:]
    return float(np.degrees(np.max(held.max(axis=0) - held.min(axis=0))))


def floor_time(result) -> float:
    """When the least support first carries the floor, after the first period (s; inf for never)."""
    reached = result.t[(result.t > 0.05) & (result.normal_forces.min(axis=1) >= FLOOR)]
    return float(reached[0]) if reached.size else np.inf


def paper_figures(results, clean):
    """The worst over `results` (paper_sim2 runs) of each goal's figure."""
    beyond = [np.sqrt(np.mean((r.acceleration[:clean.t.size][:, :2] - clean.acceleration[:r.t.size][:, :2]) ** 2,
                              axis=0)).max() for r in results]
    summaries = [r.summary() for r in results]
    return {
        "wheel acceleration RMS (rad/s²)": max(s["wheel_acceleration_rms"] for s in summaries),
        "  beyond noise-free (rad/s²)": max(beyond),
        "wheel sign changes (1/s)": max(s["wheel_sign_changes_per_s"] for s in summaries),
        "relaxed periods (%)": max(100 * s["task_relaxed_periods"] / s["control_periods"] for s in summaries),
        "least support (N)": min(min(s["min_normal_forces"]) for s in summaries),
        "true tracking (mm)": max(1e3 * s["max_tracking_error"] for s in summaries),
        "tipped runs": sum(s["tipped"] for s in summaries),
        "least true-state margin (mm)": min(1e3 * s["min_true_state_margin"] for s in summaries),
        "joint travel in the hold (deg)": max(hold_travel(r) for r in results),
    }


PAPER_GOALS = {
    "wheel acceleration RMS (rad/s²)": ("≤", 1.0),
    "  beyond noise-free (rad/s²)": ("≤", 1.0),
    "wheel sign changes (1/s)": ("≤", 3.0),
    "relaxed periods (%)": ("≤", 5.0),
    "least support (N)": ("≥", 12.0),
    "true tracking (mm)": ("≤", 10.0),
    "tipped runs": ("≤", 0),
    "least true-state margin (mm)": ("≥", 0.0),
}


def meets(sign, goal, value):
    return value <= goal if sign == "≤" else value >= goal


def report(title, figures, goals, rows):
    print(title)
    for name, value in figures.items():
        sign, goal = goals.get(name, (None, None))
        verdict = "" if sign is None else ("met" if meets(sign, goal, value) else "NOT MET")
        print(f"  {name:<34}{value:10.2f}   {'' if sign is None else f'{sign} {goal:g}':<8}{verdict}")
        rows.append((title, name, value, verdict))


def main(seeds: int = 20, tiago_seeds: int = 5, planner=()) -> list:
    """Runs every case, with the `planner` overrides, and prints each goal's line; returns
    (case, figure, value, verdict) rows. The paper's cases take `seeds` seeds (3 first), the
    TIAGo reach `tiago_seeds` (5 first), each line the worst of them."""
    rows = []
    clean = run("paper_sim2")
    for title, noise, joint_noise in (("paper_sim2, localiser 1 cm / 1°, encoders 0.05°", LOCALISER, 0.05),
                                      ("paper_sim2, 1 mm / 0.5° on every coordinate", EVERY_JOINT, 0.5)):
        results = [run("paper_sim2", noise, f"simulation.seed={seed}", planner=planner)
                   for seed in [3, *[s for s in range(seeds) if s != 3]][:max(seeds, 1)]]
        goals = {**PAPER_GOALS, "joint travel in the hold (deg)": ("≤", joint_noise)}
        report(f"{title}: {len(results)} seeds", paper_figures(results, clean), goals, rows)
    for name, case_seeds in (("tiago_reach", [5, 1, 2, 3, 4][:max(tiago_seeds, 1)]), ("tiago_fast_reach_payload", [5])):
        summaries = [run(name, TIAGO_FAULTS, f"simulation.seed={seed}", planner=planner).summary()
                     for seed in case_seeds]
        goals = {"samples with an actuator saturated": ("≤", 0), "tipped runs": ("≤", 0)}
        if name == "tiago_reach":  # the fast reach asks more than the robot has: it gives way faultless too
            goals.update({"true tracking (mm)": ("≤", 10.0), "wheel sign changes (1/s)": ("≤", 3.0)})
        report(f"{name}, 1 mm / 0.2°, a period late, 10 % heavier: {len(summaries)} seeds", {
            "true tracking (mm)": max(1e3 * s["max_tracking_error"] for s in summaries),
            "wheel sign changes (1/s)": max(s["wheel_sign_changes_per_s"] for s in summaries),
            "relaxed periods (%)": max(100 * s["task_relaxed_periods"] / s["control_periods"] for s in summaries),
            "  of them within the noise (%)": max(100 * s["task_relaxed_within_noise_periods"]
                                                  / s["control_periods"] for s in summaries),
            "samples with an actuator saturated": max(s["saturated_samples"] for s in summaries),
            "tipped runs": sum(s["tipped"] for s in summaries),
        }, goals, rows)
    for title, overrides in (("edge start, no faults", ()), ("edge start, faults", (EDGE_FAULTS, "simulation.seed=3"))):
        result = run("paper_sim2", EDGE_START, *overrides, planner=planner)
        summary = result.summary()
        report(title, {
            "floor reached at (s)": floor_time(result),
            "stop periods": summary["safe_stop_periods"] + summary["least_tipping_stop_periods"],
            "relaxed periods (%)": 100 * summary["task_relaxed_periods"] / summary["control_periods"],
            "true tracking (mm)": 1e3 * summary["max_tracking_error"],
            "joint travel in the hold (deg)": hold_travel(result),
            "tipped runs": int(summary["tipped"]),
            "least true-state margin (mm)": 1e3 * summary["min_true_state_margin"],
        }, {"floor reached at (s)": ("≤", 2.0), "tipped runs": ("≤", 0), "least true-state margin (mm)": ("≥", 0.0),
            "joint travel in the hold (deg)": ("≤", 0.5)}, rows)
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20, help="seeds of each paper_sim2 noise, seed 3 first")
    parser.add_argument("--tiago-seeds", type=int, default=5, help="seeds of the TIAGo reach, seed 5 first")
    parser.add_argument("--no-estimator", action="store_true", help="plan from the measurement as it is")
    parser.add_argument("--smoothness-weight", type=float, help="controller.smoothness_weight (default: the planner's)")
    arguments = parser.parse_args()
    overrides = (["controller.estimator.enabled=false"] if arguments.no_estimator else []) + (
        [] if arguments.smoothness_weight is None else [f"controller.smoothness_weight={arguments.smoothness_weight}"])
    main(arguments.seeds, arguments.tiago_seeds, overrides)
