"""Figures of a run: the panels of the paper's Fig. 3/4, and two runs overlaid.

Importing this module leaves matplotlib's backend alone (a notebook keeps its
own); the command line chooses Agg, since it only writes files.
"""

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.textpath import TextToPath

from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.robots.obstacles import OBSTACLE_COLOUR, footprint
from stc_drake.simulation.run import SLIP_SPEED

FIGURE_SIZE = (12.0, 13.5)  # inches
CONTACT_ROWS_HEIGHT = 4.5  # inches added for the contact panels
DPI = 100
SNAPSHOT_COUNT = 6
TITLE_WIDTH = 0.95  # of the figure's width, the longest line of a title


def run_figure(result, robot, *, title="", obstacles=()):
    """The figure of one run: (a)–(e) of the paper's Fig. 3/4 and the ZMP's path.

    A contact-mode run adds (f) the normal forces, (g) the trunk's tilt, (h) the wheels' slip
    and (i) the actuators' torques against their limits.

    Args:
        result: The run's SimulationResult.
        robot: Its RobotModel.
        title: The figure's title, if any.
        obstacles: ObstacleConfigs whose ground shadows the top view (e) draws.

    Returns:
        The matplotlib figure.
    """
    figure, axes = _panels(result.contact)
    (wheels, arm), (twists, zmp), (snapshots, zmp_path) = axes[:3]
    runs = [(result, "", "-")]
    _wheel_panel(wheels, robot, runs)
    _arm_panel(arm, robot, runs)
    _twist_panel(twists, runs)
    _zmp_time_panel(zmp, runs)
    _snapshot_panel(snapshots, result, robot, obstacles)
    _zmp_path_panel(zmp_path, robot, runs)
    if result.contact:
        _contact_panels(axes[3], robot, runs)
        _grip_and_torque_panels(axes[4], robot, runs)
    if title:
        _suptitle(figure, title)
    return figure


def top_view_figure(result, robot, *, title="", obstacles=()):
    """The top view (e) of one run on its own: base, support polygon, arm and `obstacles`.

    Args:
        result: The run's SimulationResult.
        robot: Its RobotModel.
        title: The axes' title, if any.
        obstacles: ObstacleConfigs whose ground shadows it draws.

    Returns:
        The matplotlib figure.
    """
    figure, ax = plt.subplots(figsize=(9.0, 5.5), dpi=DPI, layout="constrained")
    _snapshot_panel(ax, result, robot, obstacles)
    if title:
        heading = ax.set_title(title)
        heading.set_text(wrapped(title, heading.get_fontproperties(), TITLE_WIDTH * figure.get_figwidth()))
    return figure


def comparison_figure(runs, robot, title=""):
    """Several runs overlaid.

    The contact panels are drawn when every run is a contact-mode one.

    Args:
        runs: Maps a label to a SimulationResult.
        robot: Their RobotModel.
        title: The figure's title, if any.

    Returns:
        The matplotlib figure.
    """
    styles = ["-", "--", ":", "-."]
    labelled = [(result, label, styles[i % len(styles)]) for i, (label, result) in enumerate(runs.items())]
    contact = all(result.contact for result in runs.values())
    figure, axes = _panels(contact)
    (wheels, arm), (twists, zmp), (margin, zmp_path) = axes[:3]
    _wheel_panel(wheels, robot, labelled)
    _arm_panel(arm, robot, labelled)
    _twist_panel(twists, labelled)
    _zmp_time_panel(zmp, labelled)
    for result, label, style in labelled:
        margin.plot(result.t, 1e3 * result.margin, style, label=label)
    margin.axhline(0.0, color="k", lw=0.8)
    margin.set(title="(e) stability margin (ZMP to nearest edge)", xlabel="t (s)", ylabel="margin (mm)")
    margin.legend(loc="best", fontsize="small")
    _zmp_path_panel(zmp_path, robot, labelled)
    if contact:
        _contact_panels(axes[3], robot, labelled)
        _grip_and_torque_panels(axes[4], robot, labelled)
    if title:
        _suptitle(figure, title)
    return figure


def wrapped(text: str, font, width: float) -> str:
    """`text` broken at its spaces into lines no wider than `width` in `font`; a word wider than
    that has a line of its own.

    Args:
        text: The text.
        font: Its matplotlib FontProperties.
        width: The widest line (inches).

    Returns:
        The text, its lines joined by newlines.
    """
    measure = TextToPath()
    widest = 72.0 * width  # points

    def fits(line):
        return measure.get_text_width_height_descent(line, font, ismath=False)[0] <= widest

    lines = []
    for word in text.split(" "):
        if lines and fits(f"{lines[-1]} {word}"):
            lines[-1] = f"{lines[-1]} {word}"
        else:
            lines.append(word)
    return "\n".join(lines)


def _suptitle(figure, title):
    """Gives `figure` the title `title`, its lines wrapped to the figure's width."""
    text = figure.suptitle(title)
    text.set_text(wrapped(title, text.get_fontproperties(), TITLE_WIDTH * figure.get_figwidth()))


def _panels(contact):
    """The figure and its 3 × 2 axes, or 5 × 2 with the contact panels."""
    rows = 5 if contact else 3
    size = (FIGURE_SIZE[0], FIGURE_SIZE[1] + (2 * CONTACT_ROWS_HEIGHT if contact else 0.0))
    return plt.subplots(rows, 2, figsize=size, dpi=DPI, constrained_layout=True)


def _contact_panels(axes, robot, runs):
    """(f) the ground's normal force on each support, (g) the trunk's tilt: contact mode."""
    forces, tilt = axes
    names = _support_names(robot)
    for result, label, style in runs:
        for i, name in enumerate(names):
            forces.plot(result.t, result.normal_forces[:, i], style, color=f"C{i}", label=_label(label, name))
        tilt.plot(result.t, np.degrees(result.tilt), style, color="k", label=_label(label, "tilt"))
    forces.axhline(0.0, color="r", lw=0.8)
    weight = max(float(np.sum(result.normal_forces[0])) for result, _, _ in runs)
    forces.set_ylim(-0.05 * weight, 1.05 * weight)  # a fall's impacts go off the top
    forces.set(title="(f) normal force on each support (0: lifted off; up to the weight)",
               xlabel="t (s)", ylabel="N")
    forces.legend(loc="upper left", fontsize="x-small", ncol=2)
    tilt.set(title="(g) trunk tilt from the vertical", xlabel="t (s)", ylabel="deg")
    tilt.legend(loc="best", fontsize="small")


def _grip_and_torque_panels(axes, robot, runs):
    """(h) each wheel's slip speed, (i) each limited actuator's torque over its limit: contact mode."""
    slip, torque = axes
    joints = [joint.name() for joint in robot.wheel_joints + robot.arm_joints]
    for result, label, style in runs:
        for j, side in enumerate(("left", "right")):
            slip.plot(result.t, 1e3 * result.wheel_slip[:, j], style, color=f"C{j}", label=_label(label, side))
        for i, name in enumerate(joints):
            if np.isfinite(result.effort_limits[i]):
                torque.plot(result.t, np.abs(result.joint_torques[:, i]) / result.effort_limits[i], style,
                            color=f"C{i}", lw=0.8, label=_label(label, name))
    slip.axhline(1e3 * SLIP_SPEED, color="r", lw=0.8, ls="--")
    slip.set(title=f"(h) wheel slip (a slip past {1e3 * SLIP_SPEED:g} mm/s, dashed, is warned of)", xlabel="t (s)",
             ylabel="mm/s")
    slip.legend(loc="upper left", fontsize="x-small")
    torque.axhline(1.0, color="r", lw=0.8)
    torque.set_ylim(0.0, 1.1)
    torque.set(title="(i) actuator torque over its effort limit", xlabel="t (s)", ylabel="|τ| / limit")
    torque.legend(loc="upper left", fontsize="xx-small", ncol=3)


def _support_names(robot):
    return [f"p{i + 1} ({x:+.2f}, {y:+.2f}) m" for i, (x, y) in enumerate(robot.polygon.vertices[:, :2])]


def save(figure, path):
    """Writes `figure` to `path` and closes it.

    Args:
        figure: A matplotlib figure.
        path: The picture's file; its suffix gives the format.
    """
    figure.savefig(path, dpi=DPI)
    plt.close(figure)


def _label(run_label, name):
    return f"{name} ({run_label})" if run_label else name


def _limit_lines(ax, lower, upper, color):
    for value in (lower, upper):
        if np.isfinite(value):
            ax.axhline(value, color=color, ls="--", lw=0.8)


def _wheel_panel(ax, robot, runs):
    lower, upper = robot.velocity_limits()
    for result, label, style in runs:
        for i, name in enumerate(["ω_L", "ω_R"]):
            ax.plot(result.t, result.velocity_command[:, i], style, color=f"C{i}", label=_label(label, name))
    _limit_lines(ax, lower[0], upper[0], "grey")
    ax.set(title="(a) wheel rotation velocities (limits dashed)", xlabel="t (s)", ylabel="rad/s")
    ax.legend(loc="best", fontsize="small")


def _arm_panel(ax, robot, runs):
    lower, upper = robot.velocity_limits()
    names = robot.description.arm_joints
    for k, (result, label, style) in enumerate(runs):
        for j, name in enumerate(names):  # one legend entry a joint; the line style tells the runs apart
            ax.plot(result.t, result.velocity_command[:, WHEEL_COUNT + j], style, color=f"C{j}",
                    label=name if k == 0 else None)
        if len(runs) > 1:
            ax.plot([], [], style, color="grey", label=label)
    for j in range(len(names)):
        _limit_lines(ax, lower[WHEEL_COUNT + j], upper[WHEEL_COUNT + j], f"C{j}")
    prismatic = [name for name, scale in zip(names, robot.arm_scenario_scale) if scale == 1.0]
    ax.set(title="(b) arm joint velocities (limits dashed)", xlabel="t (s)",
           ylabel="rad/s" + (f", m/s ({', '.join(prismatic)})" if prismatic else ""))
    ax.legend(loc="best", fontsize="small", ncol=2)


def _twist_panel(ax, runs):
    for k, (result, label, style) in enumerate(runs):
        for i in range(result.stability_twists.shape[1]):  # one legend entry an edge; ‖u‖ tells the runs apart
            ax.plot(result.t, result.stability_twists[:, i], style, color=f"C{i}", lw=1.0,
                    label=f"u_{i + 1}" if k == 0 else None)
        ax.plot(result.t, np.linalg.norm(result.stability_twists, axis=1), style, color="k",
                label=_label(label, "‖u‖"))
    ax.axhline(0.0, color="r", lw=0.8)
    ax.set(title="(c) stability twists u_i (≤ 0: stable) and ‖u‖", xlabel="t (s)", ylabel="N·m")
    ax.legend(loc="best", fontsize="small", ncol=2)


def _zmp_time_panel(ax, runs):
    for result, label, style in runs:
        ax.plot(result.t, 1e3 * result.zmp[:, 0], style, color="C0", label=_label(label, "X"))
        ax.plot(result.t, 1e3 * result.zmp[:, 1], style, color="C1", label=_label(label, "Y"))
    ax.set(title="(d) ZMP in the trunk frame", xlabel="t (s)", ylabel="mm")
    ax.legend(loc="best", fontsize="small")


def _closed(points):
    return np.vstack([points, points[:1]])


def _zmp_path_panel(ax, robot, runs):
    polygon = robot.polygon
    ax.plot(*_closed(polygon.vertices[:, :2]).T * 1e3, "k-", label="support polygon")
    centre = polygon.chebyshev_centre()
    ax.plot(*centre * 1e3, "k+", ms=12, mew=2, label="incentre")
    for i, (result, label, style) in enumerate(runs):
        ax.plot(*result.zmp.T * 1e3, style, color=f"C{i}", label=_label(label, "ZMP"))
        ax.plot(*result.zmp[0] * 1e3, "o", color=f"C{i}", ms=5)
    ax.set(title="ZMP path in the support polygon (trunk frame, ● start)",
           xlabel="x (mm)", ylabel="y (mm)", aspect="equal")
    ax.legend(loc="best", fontsize="small")


def _trunk_to_world(robot, q, points_xy):
    """Ground-plane points from the trunk frame to the world (m)."""
    X_WT = robot.trunk_pose(q)
    return points_xy @ X_WT.rotation().matrix()[:2, :2].T + X_WT.translation()[:2]


def footprint_in_world(robot, q):
    """The outline of the robot's base seen from above (`RobotModel.footprint`) at configuration q.

    Args:
        robot: The RobotModel.
        q: Configuration (m, rad).

    Returns:
        (k, 2) outline (m, world x y).
    """
    return _trunk_to_world(robot, q, robot.footprint)


def _snapshot_panel(ax, result, robot, obstacles=()):
    for i, obstacle in enumerate(obstacles):
        ax.fill(*footprint(obstacle).T, color=OBSTACLE_COLOUR[:3], alpha=0.6,
                label="obstacle" if i == 0 else None)
    plant = robot.plant
    context = plant.CreateDefaultContext()
    frames = [joint.child_body().body_frame() for joint in robot.arm_joints] + [robot.end_effector_frame]
    ax.plot(*result.end_effector_desired_position[:, :2].T, "k--", lw=1.0, label="desired end-effector path")
    ax.plot(*result.end_effector_position[:, :2].T, "C3-", lw=1.0, label="end-effector path")
    ax.plot(*result.configuration[:, :2].T, "C0:", lw=1.0, label="trunk origin")
    indices = np.linspace(0, result.t.size - 1, SNAPSHOT_COUNT).astype(int)
    shades = plt.cm.viridis(np.linspace(0.0, 0.85, indices.size))
    for k, shade in zip(indices, shades):
        q = result.configuration[k]
        ax.fill(*footprint_in_world(robot, q).T, color=shade, alpha=0.15)
        ax.plot(*_closed(_trunk_to_world(robot, q, robot.polygon.vertices[:, :2])).T, color=shade, lw=1.0)
        heading = q[:2] + 0.15 * np.array([np.cos(q[2]), np.sin(q[2])])
        ax.annotate("", heading, q[:2], arrowprops=dict(arrowstyle="->", color=shade))
        plant.SetPositions(context, robot.plant_positions(q))
        arm = np.array([frame.CalcPoseInWorld(context).translation()[:2] for frame in frames])
        ax.plot(*np.vstack([q[:2], arm]).T, "o-", color=shade, ms=3, lw=2,
                label=f"t = {result.t[k]:.1f} s")
    ax.set(title="(e) top view: base, support polygon, arm", xlabel="x (m)", ylabel="y (m)",
           aspect="equal")
    ax.legend(loc="best", fontsize="x-small", ncol=2)

