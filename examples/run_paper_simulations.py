"""Run the paper's two simulations with and without STC and print their headline numbers.

Run: python examples/run_paper_simulations.py [OUT_DIR]
With OUT_DIR, each run's arrays go to OUT_DIR/NAME.npz.
"""

import sys
from pathlib import Path

from stc_drake import load_robot, simulate
from stc_drake.config.loading import bundled_scenarios_directory, load_scenario
from stc_drake.tools.report import comparison_table

NAMES = ["paper_sim1", "paper_sim1_no_stc", "paper_sim2", "paper_sim2_no_stc"]


def main(out_dir=None):
    scenarios = {name: load_scenario(bundled_scenarios_directory() / f"{name}.yaml") for name in NAMES}
    results = {name: simulate(scenario) for name, scenario in scenarios.items()}
    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        for name, result in results.items():
            result.save(Path(out_dir) / f"{name}.npz")
    print(comparison_table(results, load_robot(scenarios["paper_sim1"])))
    return results


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
