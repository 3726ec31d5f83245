"""Run the paper's two simulations with and without STC and print their headline numbers.

Run: python examples/run_paper_simulations.py [OUT_DIR]
With OUT_DIR, each run's arrays go to OUT_DIR/NAME.npz.
"""

import sys
from pathlib import Path

from stc_drake import load_scenario, simulate

NAMES = ["paper_sim1", "paper_sim1_no_stc", "paper_sim2", "paper_sim2_no_stc"]
ROWS = [  # (label, the summary's figure, its scale to the label's unit)
    ("max u (N·m)", "max_u", 1.0),
    ("min margin (mm)", "min_margin", 1e3),
    ("max tracking error (mm)", "max_tracking_error", 1e3),
    ("final static margin (mm)", "final_static_margin", 1e3),
    ("task relaxed periods", "task_relaxed_periods", 1),
]


def headline_table(results):
    """The runs' headline numbers side by side: a column per run, a row per figure."""
    summaries = {name: result.summary() for name, result in results.items()}
    width = max(len(name) for name in summaries) + 2
    lines = [f"{'':<26}" + "".join(f"{name:>{width}}" for name in summaries)]
    for label, figure, scale in ROWS:
        cells = (scale * summary[figure] for summary in summaries.values())
        lines.append(f"{label:<26}" + "".join(f"{cell:>{width}.3f}" if isinstance(cell, float) else f"{cell:>{width}d}"
                                             for cell in cells))
    return "\n".join(lines)


def main(out_dir=None):
    results = {name: simulate(load_scenario(name)) for name in NAMES}
    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        for name, result in results.items():
            result.save(Path(out_dir) / f"{name}.npz")
    print(headline_table(results))
    return results


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
