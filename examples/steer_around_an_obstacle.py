"""The obstacle course with and without the velocity dampers: the top view of both runs,
and how near each came to the crate.

Run: python examples/steer_around_an_obstacle.py [PICTURE]
PICTURE defaults to diagrams/obstacle_course_top_view.png.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from stc_drake import load_robot, load_scenario, simulate  # noqa: E402
from stc_drake.tools.plotting import footprint_in_world, save, top_view_figure  # noqa: E402

PICTURE = Path(__file__).resolve().parent.parent / "diagrams" / "obstacle_course_top_view.png"


def main(picture=PICTURE):
    scenario = load_scenario("obstacle_course:around")
    steered = simulate(scenario)
    # The same run without dampers: no pair is constrained. Its clearance is measured all the same.
    unaware = simulate(load_scenario("obstacle_course:around", overrides=["controller.obstacles.max_pairs=0"]))
    robot = load_robot(scenario)
    figure = top_view_figure(steered, robot, title="obstacle_course:around", obstacles=scenario.obstacles)
    axes = figure.axes[0]
    axes.plot(*unaware.configuration[:, :2].T, "C3--", lw=1.0, label="trunk origin without dampers")
    deepest = int(unaware.clearance.argmin())
    axes.fill(*footprint_in_world(robot, unaware.configuration[deepest]).T, fill=False,
              edgecolor="C3", ls="--",
              label=f"its trunk at t = {unaware.t[deepest]:.1f} s, {-1e3 * unaware.clearance[deepest]:.0f} mm "
                    "into the crate")
    axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize="small", ncol=3)
    save(figure, picture)
    for label, result in (("with dampers", steered), ("without", unaware)):
        summary = result.summary()
        print(f"{label:>13}: least clearance {1e3 * summary['min_clearance']:6.1f} mm, "
              f"max tracking error {1e3 * summary['max_tracking_error']:.2f} mm")
    return steered, unaware


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else PICTURE)
