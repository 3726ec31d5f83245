"""Records every bundled scenario's result, and a soak sample's counts, to compare two versions.

A change that must leave the numbers alone (a refactoring, a faster route) is checked by
recording with the code before it and with the code after it, on the same machine, and
comparing the two:

    python tests/regression/results.py record OUT_BEFORE          # every bundled run, both modes
    python tests/regression/results.py record OUT_BEFORE --soak   # and the soak sample
    python tests/regression/results.py compare OUT_BEFORE OUT_AFTER

`record` runs each bundled scenario (the named ones of a file each on its own) in kinematic
and in contact mode, saves its SimulationResult as `NAME[.contact].npz`, and writes
`runs.json`: each run's CPU time (s) and the controller's periods by status. `--soak` also runs
the 100-scenario sample of the soak (scenarios 0, 10, …, 990 of `test_soak.random_scenarios`)
and writes `soak.json`: each scenario's periods by status, least margin (m) and CPU time, and
each scenario's result as `soak-INDEX.npz`; `--soak-index N` (repeatable) runs those scenarios of
the soak alone. `--only NAME` (repeatable) records those runs alone. `--nudge DEG` turns every start's heading by
that many degrees (1e-9 moves the first command by about its last bit): recorded and compared
with a recording of the same code, it shows how far each run's closed loop carries a last bit
of difference, which a change of round-off alone carries as far.

Every run is logged at its control period, so that `replay` can give each of its periods'
inputs to the controller of the code at hand (as `stc-drake bench` does) and compare the
command and status it makes with the recorded ones: the same numbers, period by period, apart
from how a closed loop carries a last bit of difference forward.

    python tests/regression/results.py replay OUT_BEFORE

`compare` prints, for every array of every run, the largest absolute difference, and for the
soak whether the status counts and least margins are the same; it exits with 1 when a run
differs by more than `--tolerance` (1e-8) or a soak scenario's counts differ. `replay` exits with
1 when a period's command differs by more than the tolerance or its status differs.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

SOAK_SAMPLE = range(0, 1000, 10)  # the soak's scenarios of the sample
TOLERANCE = 1e-8  # what "the same numbers" allows, in each array's own units
# The names of the binding counts of a recording that does not name them (every family, always).
UNNAMED_BINDING = ("zmp", "rest_centre_of_mass", "support_floor", "traction", "wheel_torque", "joint_torque",
                   "obstacle", "joint_limits")
BINDING_COUNTS = ("periods_by_binding", "relaxed_periods_by_binding", "stopped_periods_by_cause")


def binding_counts(data, key) -> dict:
    """A recording's binding counts by name (a family the planner has no rows of counts 0)."""
    names = [str(name) for name in data["binding_families"]] if "binding_families" in data.files else UNNAMED_BINDING
    return dict(zip(names, data[key].tolist()))


def bundled_runs():
    """(label, scenario source) of every bundled scenario, a file's named ones each apart."""
    from stc_drake.config.loading import _read_yaml, bundled_scenario_names, bundled_scenarios_directory
    from stc_drake.config.scenario import Scenario

    runs = []
    keys = {field for field in Scenario.__dataclass_fields__}
    for name in bundled_scenario_names():
        data = _read_yaml(bundled_scenarios_directory() / f"{name}.yaml") or {}
        if data and not set(data) & keys and all(isinstance(value, dict) for value in data.values()):
            runs += [(f"{name}:{key}", f"{name}:{key}") for key in data]
        else:
            runs.append((name, name))
    return runs


def record(out: Path, soak: bool, only: list[str], nudge: float = 0.0, soak_indices=SOAK_SAMPLE) -> None:
    from stc_drake.config.loading import load_scenario
    from stc_drake.simulation.run import simulate

    out.mkdir(parents=True, exist_ok=True)
    summary = {}
    for label, source in bundled_runs():
        for mode in ("kinematic", "contact"):
            key = label if mode == "kinematic" else f"{label}.contact"
            if only and key not in only and label not in only:
                continue
            scenario = load_scenario(source)
            scenario.simulation.mode = mode
            scenario.log_period = scenario.controller.period  # a sample every period: replayable
            scenario.initial_heading_deg += nudge
            start = time.process_time()
            result = simulate(scenario)
            cpu = time.process_time() - start
            result.save(out / f"{key.replace(':', '+')}.npz")
            summary[key] = {"cpu_s": cpu, "periods_by_status": result.periods_by_status.tolist()}
            print(f"{key:45s} {cpu:7.2f} s  {result.periods_by_status.tolist()}", flush=True)
    (out / "runs.json").write_text(json.dumps(summary, indent=1))
    if soak:
        record_soak(out, nudge, soak_indices)


def soak_scenarios(indices):
    """The soak's scenarios of `indices` (`test_soak.random_scenarios`), each logged at its control period."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "simulation"))
    from test_soak import random_scenarios

    scenarios = random_scenarios(max(indices) + 1)
    for index in indices:
        scenarios[index].log_period = scenarios[index].controller.period  # replayable
    return {index: scenarios[index] for index in indices}


def record_soak(out: Path, nudge: float = 0.0, indices=SOAK_SAMPLE) -> None:
    from stc_drake.simulation.run import simulate

    rows, total = {}, 0.0
    for index, scenario in soak_scenarios(indices).items():
        scenario.initial_heading_deg += nudge
        start = time.process_time()
        result = simulate(scenario)
        cpu = time.process_time() - start
        total += cpu
        result.save(out / f"soak-{index}.npz")
        rows[index] = {"periods_by_status": result.periods_by_status.tolist(),
                       "least_margin": float(np.min(result.margin)), "cpu_s": cpu}
        print(f"soak {index:4d} {cpu:8.2f} s  {rows[index]['periods_by_status']}  "
              f"{1e3 * rows[index]['least_margin']:.3f} mm", flush=True)
    (out / "soak.json").write_text(json.dumps({"cpu_s": total, "scenarios": rows}, indent=1))
    print(f"soak sample: {len(rows)} scenarios, {total:.0f} s of CPU")


def compare(before: Path, after: Path, tolerance: float) -> int:
    failed = 0
    worst_of_all = 0.0
    for path in sorted(before.glob("*.npz")):
        other = after / path.name
        if not other.exists():
            print(f"{path.stem}: missing in {after}")
            failed += 1
            continue
        with np.load(path) as a, np.load(other) as b:
            worst, where, counts = 0.0, "", []
            for key in BINDING_COUNTS:
                if key in a.files and key in b.files:
                    counts_a, counts_b = binding_counts(a, key), binding_counts(b, key)
                    counts += [f"{key}[{name}] {counts_a.get(name, 0)} → {counts_b.get(name, 0)}"
                               for name in sorted(set(counts_a) | set(counts_b))
                               if counts_a.get(name, 0) != counts_b.get(name, 0)]
            for key in a.files:
                if key in BINDING_COUNTS or key == "binding_families":
                    continue
                if key not in b.files:
                    print(f"{path.stem}: {key} missing")
                    failed += 1
                    continue
                x, y = a[key], b[key]
                if x.shape != y.shape:
                    print(f"{path.stem}: {key} has shape {x.shape} before, {y.shape} after")
                    failed += 1
                    continue
                if x.dtype.kind in "fiub":
                    x, y = x.astype(float), y.astype(float)
                    same_inf = (x == y)
                    difference = np.where(same_inf, 0.0, np.abs(x - y))
                    difference = np.nan_to_num(difference, nan=np.inf)
                    largest = float(np.max(difference, initial=0.0))
                    if largest > worst:
                        worst, where = largest, key
        worst_of_all = max(worst_of_all, worst)
        flag = "" if worst <= tolerance and not counts else "  DIFFERS"
        failed += worst > tolerance or bool(counts)
        print(f"{path.stem:45s} worst {worst:.3g}{f' ({where})' if where else ''}{flag}")
        for line in counts:
            print(f"    {line}")
    soaks = before / "soak.json", after / "soak.json"
    if all(path.exists() for path in soaks):
        a, b = (json.loads(path.read_text()) for path in soaks)
        differing = [index for index, row in a["scenarios"].items()
                     if index not in b["scenarios"]
                     or row["periods_by_status"] != b["scenarios"][index]["periods_by_status"]
                     or abs(row["least_margin"] - b["scenarios"][index]["least_margin"]) > tolerance]
        least = [min(s["least_margin"] for s in data["scenarios"].values()) for data in (a, b)]
        print(f"soak sample: {len(a['scenarios'])} scenarios, {len(differing)} differ"
              f"{' (' + ', '.join(differing) + ')' if differing else ''}; least margin "
              f"{1e3 * least[0]:.3f} → {1e3 * least[1]:.3f} mm; CPU {a['cpu_s']:.0f} → {b['cpu_s']:.0f} s "
              f"({b['cpu_s'] / a['cpu_s']:.2f}×)")
        failed += len(differing)
    print(f"worst difference over every run: {worst_of_all:.3g}")
    return 1 if failed else 0


def run_of(path: Path):
    """(label, scenario) of a recording's `NAME[.contact].npz` or `soak-INDEX.npz`, logged at its
    control period."""
    from stc_drake.config.loading import load_scenario

    if path.stem.startswith("soak-"):
        index = int(path.stem.removeprefix("soak-"))
        return path.stem, soak_scenarios([index])[index]
    label, _, mode = path.stem.partition(".")
    scenario = load_scenario(label.replace("+", ":"))
    scenario.simulation.mode = mode or "kinematic"
    scenario.log_period = scenario.controller.period
    return label, scenario


def geometry_queries(diagram, result):
    """A function of sample k giving the planner's SceneGraph query at the recorded configuration
    and wheel angles of sample k (the planner's model of the robot, level), or None without obstacles."""
    from pydrake.systems.rendering import MultibodyPositionToGeometryPose

    scene_graph = diagram.planner_scene_graph
    if not diagram.scenario.obstacles:
        return None
    robot = diagram.robot
    poses = MultibodyPositionToGeometryPose(robot.plant)
    poses_context, scene_context = poses.CreateDefaultContext(), scene_graph.CreateDefaultContext()
    pose_port = scene_graph.get_source_pose_port(robot.plant.get_source_id())

    def query(k):
        poses.get_input_port().FixValue(poses_context, robot.plant_positions(result.configuration[k],
                                                                           result.wheel_angles[k]))
        pose_port.FixValue(scene_context, poses.get_output_port().Eval(poses_context))
        return scene_graph.get_query_output_port().Eval(scene_context)
    return query


def replay(before: Path, tolerance: float, only: list[str], verbose: bool = False) -> int:
    """Each recorded period's inputs through this code's controller: its command and status
    against the recorded ones."""
    from pydrake.common.value import AbstractValue

    from stc_drake.planning.path import end_effector_path
    from stc_drake.simulation.diagram import build_diagram
    from stc_drake.simulation.run import SimulationResult

    failed, worst_of_all = 0, 0.0
    for path in sorted(before.glob("*.npz")):
        label, scenario = run_of(path)
        if only and path.stem.replace("+", ":") not in only and label.replace("+", ":") not in only:
            continue
        result = SimulationResult.load(path)
        diagram = build_diagram(scenario)
        controller = diagram.controller
        context = controller.CreateDefaultContext()
        trajectory = end_effector_path(scenario.path, result.end_effector_desired_position[0])
        if any(scenario.external_force):
            controller.get_end_effector_external_force_input_port().FixValue(
                context, np.asarray(scenario.external_force, dtype=float))
        query = geometry_queries(diagram, result)
        worst, statuses, first = 0.0, 0, None
        for k in range(result.t.size - 1):
            t = result.t[k]
            context.SetTime(t)
            controller.get_configuration_input_port().FixValue(context, result.configuration[k])
            controller.get_end_effector_desired_position_input_port().FixValue(
                context, result.end_effector_desired_position[k])
            controller.get_end_effector_desired_velocity_input_port().FixValue(context, trajectory.velocity(t))
            if query is not None:
                controller.get_geometry_query_input_port().FixValue(context, AbstractValue.Make(query(k)))
            controller.set_previous_command(context, result.velocity_command[k])
            replayed = controller.update_of(controller.EvalUniquePeriodicDiscreteUpdate(context))
            difference = float(np.max(np.abs(replayed.command - result.velocity_command[k + 1])))
            if difference > worst:
                worst = difference
            if verbose and difference > tolerance:
                print(f"  period {k}: status {int(result.status[k + 1])} → {int(replayed.status)}, "
                      f"command off by {difference:.3g}")
            if int(replayed.status) != int(result.status[k + 1]):
                statuses += 1
                first = k if first is None else first
        worst_of_all = max(worst_of_all, worst)
        bad = worst > tolerance or statuses
        failed += bad
        print(f"{path.stem:45s} {result.t.size - 1:5d} periods, command within {worst:.3g}"
              f"{f', {statuses} statuses differ (first at period {first})' if statuses else ''}"
              f"{'  DIFFERS' if bad else ''}", flush=True)
    print(f"largest command difference over every period: {worst_of_all:.3g}")
    return 1 if failed else 0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    recording = commands.add_parser("record", help="run and save every bundled scenario")
    recording.add_argument("out", type=Path)
    recording.add_argument("--soak", action="store_true", help="also run the soak sample")
    recording.add_argument("--soak-only", action="store_true", help="run the soak sample alone")
    recording.add_argument("--only", action="append", default=[], help="record this run alone (repeatable)")
    recording.add_argument("--nudge", type=float, default=0.0, help="turn every start's heading by this (degrees)")
    recording.add_argument("--soak-index", type=int, action="append", default=[],
                           help="of the soak, run this scenario alone (repeatable)")
    comparing = commands.add_parser("compare", help="compare two recordings")
    comparing.add_argument("before", type=Path)
    comparing.add_argument("after", type=Path)
    comparing.add_argument("--tolerance", type=float, default=TOLERANCE)
    replaying = commands.add_parser("replay", help="replay a recording's periods through this code's controller")
    replaying.add_argument("before", type=Path)
    replaying.add_argument("--tolerance", type=float, default=TOLERANCE)
    replaying.add_argument("--only", action="append", default=[], help="replay this run alone (repeatable)")
    replaying.add_argument("--verbose", action="store_true", help="print each period that differs")
    args = parser.parse_args(argv)
    if args.command == "record":
        if args.soak_only:
            args.out.mkdir(parents=True, exist_ok=True)
            record_soak(args.out, args.nudge, args.soak_index or SOAK_SAMPLE)
        else:
            record(args.out, args.soak, args.only, args.nudge, args.soak_index or SOAK_SAMPLE)
        return 0
    if args.command == "replay":
        return replay(args.before, args.tolerance, args.only, args.verbose)
    return compare(args.before, args.after, args.tolerance)


if __name__ == "__main__":
    sys.exit(main())
