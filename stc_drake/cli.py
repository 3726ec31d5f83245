"""The `stc-drake` command line."""

import argparse
import sys
from pathlib import Path


from stc_drake.scenario import bundled_scenarios_directory, load_scenario
from stc_drake.simulation import simulate


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="stc-drake", description="Tip-over-safe planning for mobile manipulators.")
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("simulate", help="run a scenario and save its result")
    run.add_argument("scenario", help="a scenario YAML file, or the name of a bundled one "
                                      "(paper_sim1, paper_sim2, paper_sim1_no_stc, paper_sim2_no_stc)")
    run.add_argument("--out", type=Path, required=True, help="folder for result.npz")
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(resolve_scenario(args.scenario))
        result = simulate(scenario)
    except (ValueError, RuntimeError, OSError) as error:
        print(f"stc-drake: error: {error}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    result.save(args.out / "result.npz")
    print(format_summary(result.summary()))
    print(f"wrote {args.out / 'result.npz'}")
    return 0


def resolve_scenario(name):
    """A scenario file path: `name` itself if it exists, else a bundled scenario."""
    path = Path(name)
    if path.exists():
        return path
    bundled = bundled_scenarios_directory() / f"{path.stem}.yaml"
    if path.suffix in ("", ".yaml") and path.parent == Path(".") and bundled.exists():
        return bundled
    known = sorted(p.stem for p in bundled_scenarios_directory().glob("*.yaml"))
    raise ValueError(f"no scenario file '{name}' (bundled scenarios: {', '.join(known)})")


def format_summary(summary):
    return "\n".join([
        f"max u             {summary['max_u']:9.3f} N·m   (≤ 0: ZMP inside the support polygon)",
        f"min margin        {summary['min_margin'] * 1e3:9.2f} mm",
        f"max tracking err  {summary['max_tracking_error'] * 1e3:9.3f} mm",
        f"final heading     {summary['final_heading_deg']:9.2f} deg",
        f"failed periods    {summary['failed_periods']:9d}",
    ])


if __name__ == "__main__":
    sys.exit(main())
