"""The `stc-drake` command line: simulate, compare, diagram."""

import argparse
import os
import shutil
import subprocess
import sys
import warnings
from importlib.metadata import version
from pathlib import Path

import matplotlib
import numpy as np

from stc_drake.config.loading import (
    bundled_scenario_names,
    bundled_scenarios_directory,
    load_scenario,
    scenario_label,
)
from stc_drake.errors import ScenarioNotice, UnstableStartWarning
from stc_drake.robots.model_files import load_robot
from stc_drake.simulation.diagram import build_diagram
from stc_drake.simulation.run import InterruptedRun, ProgressReport, simulate
from stc_drake.simulation.visualization import (
    ACTUAL_PATH_COLOUR,
    draw_path,
    recording_camera,
    start_meshcat,
    write_recording,
)
from stc_drake.tools import plotting
from stc_drake.tools.relaxation import outcome_warning, relaxation_warning
from stc_drake.tools.report import comparison_csv, comparison_table, format_summary, tipping_warnings
from stc_drake.tools.report import tipped as run_tipped

TIPPED_EXIT_CODE = 3  # with --fail-on-tip, a run whose robot tipped
RELAXED_EXIT_CODE = 4  # with --fail-on-relaxed, a run whose task gave way (relaxed or stopped)
INTERRUPTED_EXIT_CODE = 130  # Ctrl-C, as a shell reports SIGINT
CONTACT_HELP = ("run on contact physics: the robot as a dynamic plant standing on the ground, "
                "its actuators tracking the plan (the scenario's simulation section, mode contact)")
GRAPHVIZ_HINT = ("Graphviz's `dot` is not installed; install it (Debian/Ubuntu: "
                 "`sudo apt-get install graphviz`, macOS: `brew install graphviz`, conda: "
                 "`conda install graphviz`) and run this again, or draw the .dot file yourself")


def main(argv: list[str] | None = None) -> int:
    """Runs the `stc-drake` command line; warnings and errors go to stderr.

    Args:
        argv: The arguments (default: the process's own).

    Returns:
        The exit status: 0 on success, 1 when `diagram` found no Graphviz, 2 for an error,
        TIPPED_EXIT_CODE when asked with --fail-on-tip and a robot tipped, RELAXED_EXIT_CODE
        when asked with --fail-on-relaxed and the task gave way (and it did not tip), and
        INTERRUPTED_EXIT_CODE when interrupted.
    """
    args = _parser().parse_args(argv)
    matplotlib.use("Agg")  # the command line only writes figures to files
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UnstableStartWarning)
        warnings.simplefilter("always", ScenarioNotice)
        args.caught_warnings = CaughtWarnings(caught)
        try:
            return args.run(args)
        except (KeyboardInterrupt, InterruptedRun):
            print("stc-drake: interrupted", file=sys.stderr)
            return INTERRUPTED_EXIT_CODE
        except (ValueError, RuntimeError, OSError) as error:
            print(f"stc-drake: error: {error}", file=sys.stderr)
            return 2
        finally:
            args.caught_warnings.flush()


class CaughtWarnings:
    """The warnings a command caught, printed on stderr as `stc-drake: notice: ...` (a ScenarioNotice)
    or `stc-drake: warning: ...`, each distinct line once: a sweep's runs give the same notice each.

    Args:
        caught: The list `warnings.catch_warnings(record=True)` fills.
    """

    def __init__(self, caught: list):
        self.caught, self.printed = caught, set()

    def flush(self) -> None:
        """Prints the lines of the warnings caught since the last flush that are not printed yet."""
        for warning in self.caught:
            kind = "notice" if issubclass(warning.category, ScenarioNotice) else "warning"
            line = f"stc-drake: {kind}: {warning.message}"
            if line not in self.printed:
                self.printed.add(line)
                print(line, file=sys.stderr)
        self.caught.clear()


class _DefaultsHelp(argparse.ArgumentDefaultsHelpFormatter):
    """Adds an option's default to its help where there is one to show: not for a required option,
    a flag, a repeatable one that starts empty, or one that is None without it (its help says
    what happens then)."""

    def _get_help_string(self, action):
        default = action.default
        if action.required or default is None or default is False or (isinstance(default, list) and not default):
            return action.help
        return super()._get_help_string(action)


SWEEP_DESCRIPTION = (
    "A sweep spec is YAML: scenario (a file, a bundled name or FILE:NAME); parameters, a list of {key: "
    "DOTTED.KEY, and one of values: [...], linspace: [start, stop, count], uniform: [low, high] or choice: "
    "[...]}; samples (draws of the uniform and choice ones per grid point) with seed; and, optionally, "
    "variants: {NAME: {KEY: VALUE, ...}, ...}, every run once per variant. See docs/sweeps.md.")


def _parser():
    defaults = _DefaultsHelp
    parser = argparse.ArgumentParser(
        prog="stc-drake", description="Tip-over-safe planning for mobile manipulators.", formatter_class=defaults)
    parser.add_argument("--version", action="version", version=f"%(prog)s {version('stc-drake')}")
    commands = parser.add_subparsers(dest="command", required=True)
    scenario_help = ("a scenario YAML file, FILE:NAME for one of a file's named scenarios, or the name of a "
                     f"bundled one: {', '.join(bundled_scenario_names())}")
    set_help = ("override a scenario key, typed and checked as in the file, e.g. --set controller.period=0.005 "
                "(repeatable)")

    run = commands.add_parser("simulate", help="run a scenario; write result.npz, figure.png, recording.html",
                              formatter_class=defaults)
    run.add_argument("scenario", help=scenario_help)
    run.add_argument("--out", type=Path, required=True, help="folder for the outputs")
    run.add_argument("--meshcat", action="store_true",
                     help="watch the run live in Meshcat (paced at real time) instead of recording it")
    run.add_argument("--fail-on-tip", action="store_true",
                     help=f"exit with {TIPPED_EXIT_CODE} if the ZMP left the support polygon, the run "
                          "ends statically unstable, or (with --contact) the robot fell over")
    run.add_argument("--fail-on-relaxed", action="store_true",
                     help=f"exit with {RELAXED_EXIT_CODE} if the task gave way (TASK_RELAXED or stopped periods): "
                          "the path asked more than the robot's limits allow")
    run.add_argument("--contact", action="store_true", help=CONTACT_HELP)
    run.add_argument("--over-lcm", action="store_true",
                     help="with --contact: the planner and the robot talk over LCM in this process (one memq:// "
                          "bus), and the wire's counts and timing are reported and saved (see docs/hardware.md)")
    run.add_argument("--realtime", action="store_true", help="pace the run at real time (with --over-lcm, for "
                                                             "timing figures of wall-clock periods)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=set_help)
    run.set_defaults(run=_simulate)

    lcm_help = ("the LCM bus, e.g. 'udpm://239.255.76.67:7667?ttl=0'; without it, the scenario's lcm_buses entry "
                "that wire.bus names")
    robot = commands.add_parser(
        "robot", help="the robot's side of the wire: the contact robot publishes its status and applies the "
                      "commands it gets over LCM, as a real robot's driver would", formatter_class=defaults)
    robot.add_argument("scenario", help=scenario_help)
    robot.add_argument("--lcm", metavar="URL", help=lcm_help)
    robot.add_argument("--out", type=Path, help="folder for robot.npz; without it none is written")
    robot.add_argument("--wait", type=float, default=60.0, help="seconds to wait for the planner's first command")
    robot.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=set_help)
    robot.set_defaults(run=_robot)

    plan = commands.add_parser(
        "plan", help="the planner's side of the wire, paced at real time: it reads the robot's status and sends "
                     "its commands over LCM", formatter_class=defaults)
    plan.add_argument("scenario", help=scenario_help)
    plan.add_argument("--lcm", metavar="URL", help=lcm_help)
    plan.add_argument("--out", type=Path, help="folder for result.npz, with the wire's figures; without it none "
                                               "is written")
    plan.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=set_help)
    plan.set_defaults(run=_plan)

    compare = commands.add_parser("compare", help="run two scenarios of one robot and overlay them",
                                  formatter_class=defaults)
    compare.add_argument("first", help=scenario_help)
    compare.add_argument("second", help=scenario_help)
    compare.add_argument("--out", type=Path, required=True,
                         help="folder for comparison.png, comparison.txt and comparison.csv")
    compare.add_argument("--fail-on-tip", action="store_true",
                         help=f"exit with {TIPPED_EXIT_CODE} if either robot tipped")
    compare.add_argument("--contact", action="store_true", help=CONTACT_HELP)
    compare.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                         help=set_help + "; applies to both")
    compare.set_defaults(run=_compare)

    bench = commands.add_parser("bench", help="time the control loop on the paper scenarios and TIAGo",
                                formatter_class=defaults)
    bench.add_argument("--runs", type=int, default=5, help="simulations (and constructions) per scenario")
    bench.add_argument("--scaling", action="store_true",
                       help="also time support polygons of 3-8 vertices and arms of 3-7 joints")
    bench.add_argument("--sweep", action="store_true",
                       help="also time a Dask sweep of 100 kinematic runs at 1 and 2 workers against a plain loop")
    bench.add_argument("--wire", action="store_true",
                       help="also time contact runs over LCM in one process against runs without the wire, and the "
                            "planner's latency over it at real time (20 and 5 ms periods)")
    bench.add_argument("--json", type=Path, help="write the figures to this JSON file")
    bench.set_defaults(run=_bench)

    sweep = commands.add_parser("sweep", help="run a sweep spec's runs on Dask into DIR/runs.csv and DIR/map.png "
                                              "(and, for a spec with variants, DIR/variants.txt)",
                                description=SWEEP_DESCRIPTION, formatter_class=defaults)
    bundled_sweeps = sorted(path.stem for path in bundled_scenarios_directory().glob("sweep_*.yaml"))
    sweep.add_argument("spec", type=Path, help=f"the sweep spec, a YAML file or a bundled one's name "
                                               f"({', '.join(bundled_sweeps)}; see docs/sweeps.md)")
    sweep.add_argument("--out", type=Path, required=True, help="folder for runs.csv and map.png; rerun to resume")
    sweep.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://HOST:8786; "
                                           "without it, a local cluster")
    sweep.add_argument("--workers", type=int, default=os.cpu_count(), help="worker processes of the local cluster")
    sweep.add_argument("--keep-results", action="store_true", help="also write each run's result as DIR/HASH.npz")
    sweep.set_defaults(run=_sweep)

    benchmark = commands.add_parser(
        "benchmark", help="run a benchmark spec (planners × scenarios × fault classes, on contact physics) on Dask "
                          "into DIR/runs.csv, DIR/summary.csv, DIR/report.md and DIR/report.html",
        formatter_class=defaults)
    benchmark.add_argument("spec", type=Path, help="the benchmark spec, a YAML file or a bundled one's name "
                                                   "(benchmark_smoke, benchmark_tipover; see docs/benchmark.md)")
    benchmark.add_argument("--out", type=Path, required=True, help="folder for the tables and the report; "
                                                                   "rerun to resume")
    benchmark.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://HOST:8786; "
                                               "without it, a local cluster")
    benchmark.add_argument("--workers", type=int, default=os.cpu_count(),
                           help="worker processes of the local cluster")
    benchmark.add_argument("--keep-results", action="store_true",
                           help="also write each run's result as DIR/results/PLANNER-HASH.npz")
    benchmark.set_defaults(run=_benchmark)

    draw = commands.add_parser("diagram", help="draw a scenario's Drake diagram with Graphviz",
                               formatter_class=defaults)
    draw.add_argument("scenario", help=scenario_help)
    draw.add_argument("--out", type=Path, required=True, help="the picture, e.g. diagrams/NAME.svg")
    draw.add_argument("--contact", action="store_true", help="draw the scenario's contact-mode diagram")
    draw.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=set_help)
    draw.set_defaults(run=_diagram)
    return parser


def load_run(name, contact=False, overrides=()):
    """The scenario `name` with the `--set` overrides, switched to contact mode if asked.

    Args:
        name: A file, a bundled name or FILE:NAME.
        contact: Switch it to contact mode.
        overrides: The `--set` texts, `key.path=value`.

    Returns:
        The Scenario.

    Raises:
        ScenarioError: Naming the file and the offending key.
    """
    scenario = load_scenario(name, overrides=overrides)
    if contact:
        scenario.simulation.mode = "contact"
    return scenario


def check_writable_folder(path, option="--out"):
    """Checks that the folder `path` exists, or can be made, and files can be written in it.

    Checked before any run; nothing is created.

    Args:
        path: The folder.
        option: The command-line option that named it, for the message.

    Raises:
        ValueError: Naming `option` unless the folder can be written in.
    """
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option}: '{path}' is a file, not a folder")
    existing = next(folder for folder in [path, *path.absolute().parents] if folder.exists())
    if not existing.is_dir():
        raise ValueError(f"{option}: cannot write in '{path}' ('{existing}' is a file)")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ValueError(f"{option}: cannot write in '{path}' (permission denied in '{existing}')")


def _simulate(args):
    scenario = load_run(args.scenario, args.contact, args.set)
    if args.over_lcm and not scenario.simulation.contact:
        raise ValueError("--over-lcm: the robot across the wire is the contact robot; add --contact")
    check_writable_folder(args.out)
    meshcat = start_meshcat()
    duration = scenario.end_time
    rate = 1.0 if args.meshcat or args.realtime else 0.0
    wire = None
    try:
        if args.meshcat:
            print(f"watch at {meshcat.web_url()}", flush=True)
        else:
            meshcat.StartRecording(set_visualizations_while_recording=False)
        if args.over_lcm:
            from stc_drake.hardware.over_lcm import simulate_over_lcm
            run = simulate_over_lcm(scenario, meshcat=meshcat, realtime_rate=rate, progress=ProgressReport(duration))
            result, wire = run.result, run.wire
        else:
            result = simulate(scenario, meshcat=meshcat, realtime_rate=rate, progress=ProgressReport(duration))
    except InterruptedRun as interruption:
        args.out.mkdir(parents=True, exist_ok=True)
        interruption.result.save(args.out / "result.npz")
        print(f"stc-drake: {interruption}; wrote the partial result to {args.out / 'result.npz'}",
              file=sys.stderr)
        return INTERRUPTED_EXIT_CODE
    draw_path(meshcat, "end_effector_path", result.end_effector_position, ACTUAL_PATH_COLOUR)
    robot = load_robot(scenario)
    args.out.mkdir(parents=True, exist_ok=True)
    written = [args.out / "result.npz", args.out / "figure.png"]
    result.save(written[0], extra=wire.arrays() if wire is not None else None)
    figure = plotting.run_figure(result, robot, title=run_title(args), obstacles=scenario.obstacles)
    plotting.save(figure, written[1])
    if not args.meshcat:
        written.append(args.out / "recording.html")
        write_recording(meshcat, written[-1],
                        recording_camera(result.configuration[:, :2], result.end_effector_position))
    print(format_summary(result, robot))
    if wire is not None:
        written.append(args.out / "wire.txt")
        written[-1].write_text(format_wire(wire) + "\n", encoding="utf-8")
        print(format_wire(wire))
    print("wrote " + ", ".join(str(path) for path in written))
    _flush_caught_warnings(args)  # a warning of the start, say, explains the run's own that follow
    outcome = outcome_warning(result)
    if outcome is not None:  # the run's headline: what happened
        print(f"stc-drake: warning: {scenario_label(args.scenario)}: {outcome}", file=sys.stderr)
    tipped = _warn_of_tipping({scenario_label(args.scenario): result})
    relaxation = relaxation_warning(result, robot, scenario.controller)
    if relaxation is not None:
        print(f"stc-drake: warning: {scenario_label(args.scenario)}: {relaxation}", file=sys.stderr)
    if args.meshcat and sys.stdin.isatty():
        input("press Enter to close Meshcat ")
    if tipped and args.fail_on_tip:
        return TIPPED_EXIT_CODE
    return RELAXED_EXIT_CODE if relaxation is not None and args.fail_on_relaxed else 0


def format_wire(wire) -> str:
    """A run's WireResult as text, a line each (counts; times in ms)."""
    summary = wire.summary()
    width = 2 + max(len(label) for label in summary)
    return "\n".join(f"{label:<{width}}{value:10.3f} ms" if isinstance(value, float) else f"{label:<{width}}{value:6d}"
                     for label, value in summary.items())


def _robot(args):
    from stc_drake.hardware.processes import run_robot
    scenario = load_run(args.scenario, True, args.set)
    if args.out is not None:
        check_writable_folder(args.out)
    print(f"robot: waiting for the planner's commands on {scenario.wire.command_channel}", flush=True)
    run = run_robot(scenario, args.lcm, wait=args.wait)
    counts = ", ".join(f"{name} {count}" for name, count in run.counts.items())
    print(f"robot: commands {counts}; {'tipped' if run.tipped else 'stood'} "
          f"(largest tilt {np.degrees(np.max(run.signals['tilt'])):.2f}°)")
    print(f"robot: commands applied {1e3 * run.command_age[0]:.1f} ms after the state they answer (at most "
          f"{1e3 * run.command_age[1]:.1f} ms): the planner should declare controller.estimator.delay_periods: "
          f"{run.delay_periods}")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        run.save(args.out / "robot.npz")
        print(f"wrote {args.out / 'robot.npz'}")
    return TIPPED_EXIT_CODE if run.tipped else 0


def _plan(args):
    from stc_drake.hardware.processes import run_planner
    scenario = load_run(args.scenario, False, args.set)
    if args.out is not None:
        check_writable_folder(args.out)
    print(f"plan: waiting for the robot's status on {scenario.wire.status_channel}", flush=True)
    run = run_planner(scenario, args.lcm)
    status, command = run.wire.planner_status, run.wire.planner_command
    print(f"plan: received {status['received']} statuses, sent {command['sent']} commands; missed "
          f"{status['missed']} periods, late {command['safe_stops']} (safe stops)")
    print(format_wire(run.wire))
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        run.result.save(args.out / "result.npz", extra=run.wire.arrays())
        print(f"wrote {args.out / 'result.npz'}")
    return 0


def run_title(args) -> str:
    """A figure's title: the scenario's label, with --contact and every --set it was run with."""
    changes = (["contact"] if args.contact else []) + (["over LCM"] if getattr(args, "over_lcm", False) else []) \
        + list(args.set)
    return scenario_label(args.scenario) + (f" ({', '.join(changes)})" if changes else "")


def _flush_caught_warnings(args):
    """Prints the warnings `main` caught so far (those of the scenario and its start), which explain
    the run's own warning lines that follow."""
    caught = getattr(args, "caught_warnings", None)
    if caught is not None:
        caught.flush()


def _warn_of_tipping(results):
    """Prints a warning line on stderr for each way each run tipped, and each support that lifted,
    wheel that slipped or actuator that saturated; returns whether any run tipped (`report.tipped`)."""
    tipped = False
    for label, result in results.items():
        for line in tipping_warnings(result):
            print(f"stc-drake: warning: {label}: {line}", file=sys.stderr)
        tipped = tipped or run_tipped(result)
    return tipped


def _compare(args):
    names = (args.first, args.second)
    labels = [scenario_label(name) for name in names]
    if labels[0] == labels[1]:
        labels = list(names)
    if labels[0] == labels[1]:
        raise ValueError("compare needs two different scenarios")
    scenarios = {label: load_run(name, args.contact, args.set) for label, name in zip(labels, names)}
    (label_a, a), (label_b, b) = scenarios.items()
    if a.simulation.mode != b.simulation.mode:
        raise ValueError(f"'{label_a}' runs in {a.simulation.mode} mode and '{label_b}' in {b.simulation.mode} "
                         "mode: compare runs of one mode (--contact runs both on contact physics)")
    if (a.model_url, a.robot) != (b.model_url, b.robot):
        raise ValueError(f"'{label_a}' and '{label_b}' describe different robots "
                         f"({_robot_difference(a, b)}): compare runs of one robot")
    check_writable_folder(args.out)
    results = {label: simulate(scenario, progress=ProgressReport(scenario.end_time))
               for label, scenario in scenarios.items()}
    robot = load_robot(a)
    args.out.mkdir(parents=True, exist_ok=True)
    table = comparison_table(results, robot)
    (args.out / "comparison.txt").write_text(table + "\n", encoding="utf-8")
    (args.out / "comparison.csv").write_text(comparison_csv(results, robot), encoding="utf-8")
    plotting.save(plotting.comparison_figure(results, robot, f"{label_a} vs {label_b}"),
                  args.out / "comparison.png")
    print(table)
    print(f"wrote {args.out / 'comparison.png'}, {args.out / 'comparison.txt'}, {args.out / 'comparison.csv'}")
    _flush_caught_warnings(args)
    tipped = _warn_of_tipping(results)
    return TIPPED_EXIT_CODE if tipped and args.fail_on_tip else 0


def _robot_difference(a, b):
    if a.model_url != b.model_url:
        return f"model_url {a.model_url} vs {b.model_url}"
    differing = [name for name in vars(a.robot) if getattr(a.robot, name) != getattr(b.robot, name)]
    return ", ".join(f"robot.{name} {getattr(a.robot, name)} vs {getattr(b.robot, name)}" for name in differing)


def _sweep(args):
    try:
        from stc_drake.tools import sweep
    except ImportError:
        raise ValueError('sweeps need Dask: pip install "stc-drake[sweep]"') from None
    from stc_drake.tools.sweep_map import draw_map
    from stc_drake.tools.sweep_spec import load_spec
    if args.workers < 1:
        raise ValueError(f"--workers must be at least 1, got {args.workers}")
    check_writable_folder(args.out)
    spec = load_spec(args.spec)
    report = sweep.run_sweep(spec, args.out, scheduler=args.scheduler, workers=args.workers,
                             keep_results=args.keep_results)
    rows = sweep.read_table(report.table)
    drawn = draw_map(spec, rows, args.out / "map.png")
    print(f"{report.runs} runs: {report.present} already in {report.table}, {report.submitted} run now, "
          f"{report.failed} failed" + (f"; wrote {args.out / 'map.png'}" if drawn.drawn else ""))
    for note in drawn.notes:
        print(f"stc-drake: notice: {note}", file=sys.stderr)
    if spec.variants:
        from stc_drake.tools.sweep_variants import format_variants, variant_figures
        table = format_variants(variant_figures(rows))
        (args.out / "variants.txt").write_text(table + "\n", encoding="utf-8")
        print(table)
    return 0


def _benchmark(args):
    from stc_drake.tools.benchmark import SUMMARY, run_benchmark
    from stc_drake.tools.benchmark_spec import load_benchmark_spec
    if args.workers < 1:
        raise ValueError(f"--workers must be at least 1, got {args.workers}")
    check_writable_folder(args.out)
    spec = load_benchmark_spec(args.spec)
    report = run_benchmark(spec, args.out, scheduler=args.scheduler, workers=args.workers,
                           keep_results=args.keep_results)
    print(f"{report.runs} runs: {report.present} already in {report.table}, {report.submitted} run now, "
          f"{report.failed} failed; wrote {args.out / SUMMARY}, {args.out / 'report.md'} and "
          f"{args.out / 'report.html'}")
    return 0


def _bench(args):
    import json

    from stc_drake.tools import bench, bench_sweep
    if args.runs < 1:
        raise ValueError(f"--runs must be at least 1, got {args.runs}")
    if args.json:
        if args.json.is_dir():
            raise ValueError(f"--json: '{args.json}' is a folder, not a file")
        check_writable_folder(args.json.parent, "--json")
    names = ["paper_sim1", "paper_sim2", "tiago_reach"]
    scenarios = {name: load_scenario(name) for name in names}
    figures = {"machine": bench.machine_description(), "runs": args.runs,
               "scenarios": {name: bench.benchmark_scenario(s, args.runs) for name, s in scenarios.items()}}
    if args.scaling:
        figures["scaling"] = bench.scaling_rows(scenarios["paper_sim2"], range(3, 9), range(3, 8), args.runs)
    figures["obstacles"] = bench.obstacle_rows(args.runs)
    figures["statuses"] = bench.status_rows(args.runs)
    if args.sweep:
        figures["sweep"] = bench_sweep.sweep_throughput()
    if args.wire:
        from stc_drake.tools import bench_wire
        figures["wire"] = {"overhead": bench_wire.wire_overhead(args.runs), "real_time": bench_wire.real_time_latency()}
    figures["peak_memory_mb"] = bench.peak_memory_mb()
    print(figures["machine"])
    print(bench.format_report(figures))
    if args.wire:
        print("\n".join(bench_wire.format_wire(figures["wire"])))
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {args.json}")
    return 0


def _diagram(args):
    scenario = load_run(args.scenario, args.contact, args.set)
    if args.out.is_dir():
        raise ValueError(f"--out: '{args.out}' is a folder; give the picture's file name, "
                         f"e.g. {args.out / 'diagram.svg'}")
    check_writable_folder(args.out.parent)
    dot_text = build_diagram(scenario).GetGraphvizString(max_depth=2)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    dot = shutil.which("dot")
    if dot is None:
        dot_file = args.out.with_suffix(".dot")
        dot_file.write_text(dot_text, encoding="utf-8")
        print(f"stc-drake: {GRAPHVIZ_HINT}; wrote {dot_file}", file=sys.stderr)
        return 1
    picture_format = args.out.suffix.lstrip(".") or "svg"
    subprocess.run([dot, f"-T{picture_format}", "-o", str(args.out)], input=dot_text.encode(), check=True)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
