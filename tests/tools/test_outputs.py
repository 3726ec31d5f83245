"""What the command line writes: figures, the Meshcat recording, comparisons, diagram pictures."""

import base64
import io
import re
import struct

import matplotlib
import matplotlib.image
import numpy as np
import pytest

from stc_drake.config.loading import load_scenario
from stc_drake.robots.model_files import load_robot
from stc_drake.simulation.run import ProgressReport, SimulationResult, simulate
from stc_drake.simulation.visualization import recording_camera
from stc_drake.tools import cli, plotting

SHORT_SCENARIO = """
initial_heading_deg: 0.0
initial_arm_deg: [60.0, -30.0, -100.0]
path: {duration: 1.0, displacement: [0.05, 0.0, 0.0], lift: 0.01}
"""


@pytest.fixture
def short_scenario(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text(SHORT_SCENARIO)
    return path


def meshcat_commands(html):
    """The msgpack commands a StaticHtml page replays, concatenated."""
    blobs = re.findall(r"base64,([A-Za-z0-9+/=]+)", html)
    return b"".join(base64.b64decode(blob) for blob in blobs)


@pytest.mark.slow
def test_simulate_writes_result_figure_and_recording(short_scenario, tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["simulate", str(short_scenario), "--out", str(out)]) == 0
    printed = capsys.readouterr()
    assert "max u" in printed.out
    assert printed.err == ""  # a short run prints only its summary

    result = SimulationResult.load(out / "result.npz")
    assert result.t.size == 51

    image = matplotlib.image.imread(out / "figure.png")
    width, height = plotting.FIGURE_SIZE
    assert image.shape[:2] == (round(height * plotting.DPI), round(width * plotting.DPI))
    assert image[..., :3].std() > 0.05  # not a blank canvas

    commands = meshcat_commands((out / "recording.html").read_text())
    assert b"set_animation" in commands
    for path in [b"/stc/support/zmp", b"/stc/desired_path", b"/stc/end_effector_path", b"link3"]:
        assert path in commands
    # The page keeps the camera aimed at the run: its frame moved to the run's middle.
    marker = b"\xb0/Cameras/default\xa6matrix\xdc\x00\x10"  # msgpack: the path, then 16 doubles
    start = commands.rindex(marker) + len(marker)
    matrix = [struct.unpack(">d", commands[start + 9 * k + 1:start + 9 * k + 9])[0] for k in range(16)]
    _, target = recording_camera(result.configuration[:, :2], result.end_effector_position)
    np.testing.assert_allclose(matrix[12:15], target, atol=1e-9)  # column-major: the translation last


@pytest.mark.slow
def test_a_long_title_is_wrapped_within_the_figure(short_scenario):
    """Nine --set overrides make a title twice the figure's width: its lines, all of it, lie
    within the figure's edges."""
    sets = ["path.duration=1.0", "controller.period=0.01", "initial_arm_deg=[60.0, 20.0, -60.0]",
            "controller.stability_weight=0.05", "controller.zmp_margin=0.004", "external_force=[1.0, 0.0, 0.0]",
            "controller.enforce_stc=true", "log_period=0.02", "payload.mass=0.5"]
    args = cli._parser().parse_args(["simulate", str(short_scenario), "--out", "x",
                                     *(word for value in sets for word in ("--set", value))])
    scenario = cli.load_run(args.scenario, overrides=args.set)
    figure = plotting.run_figure(simulate(scenario), load_robot(scenario), title=cli.run_title(args))
    figure.canvas.draw()
    title = figure._suptitle
    box = title.get_window_extent(figure.canvas.get_renderer())
    assert 0.0 <= box.x0 < box.x1 <= figure.bbox.width
    assert "\n" in title.get_text() and title.get_text().replace("\n", " ") == cli.run_title(args)
    matplotlib.pyplot.close(figure)


def test_plotting_is_headless():
    assert matplotlib.get_backend().lower() == "agg"


@pytest.mark.slow
def test_compare_overlays_two_runs(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert cli.main(["compare", "paper_sim1", "paper_sim1_no_stc", "--out", str(out)]) == 0
    table = (out / "comparison.txt").read_text()
    assert table.strip() == capsys.readouterr().out.split("\nwrote")[0].strip()
    header, *rows = table.splitlines()
    assert "paper_sim1" in header and "paper_sim1_no_stc" in header
    max_u = next(row for row in rows if row.startswith("max u")).split()[-2:]
    assert float(max_u[0]) < 0 < float(max_u[1])  # STC keeps u ≤ 0, the baseline does not
    csv = (out / "comparison.csv").read_text().splitlines()
    assert csv[0] == "metric,unit,paper_sim1,paper_sim1_no_stc"
    assert matplotlib.image.imread(out / "comparison.png").shape[0] == round(plotting.FIGURE_SIZE[1] * plotting.DPI)


def test_compare_rejects_scenarios_of_different_robots(tmp_path, capsys):
    other = tmp_path / "other_robot.yaml"
    other.write_text("robot: {half_track: 0.15}\n")
    assert cli.main(["compare", "paper_sim1", str(other), "--out", str(tmp_path / "x")]) == 2
    message = capsys.readouterr().err
    assert "different robots" in message and "half_track" in message
    assert not (tmp_path / "x").exists()


def test_diagram_is_drawn_with_graphviz(tmp_path):
    if cli.shutil.which("dot") is None:
        pytest.skip("Graphviz is not installed")
    out = tmp_path / "paper_sim1.svg"
    assert cli.main(["diagram", "paper_sim1", "--out", str(out)]) == 0
    svg = out.read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    assert "stc_controller" in svg and "zmp_monitor" in svg


def test_diagram_without_graphviz_writes_the_dot_text(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cli.shutil, "which", lambda name: None)
    out = tmp_path / "paper_sim1.svg"
    assert cli.main(["diagram", "paper_sim1", "--out", str(out)]) == 1
    assert "install" in capsys.readouterr().err
    assert not out.exists()
    dot = (tmp_path / "paper_sim1.dot").read_text()
    assert dot.startswith("digraph") and "stc_controller" in dot


class FakeContext:
    def __init__(self, t):
        self.t = t

    def get_time(self):
        return self.t


def test_progress_is_reported_only_for_long_runs():
    clock = iter([0.0, 1.0, 9.0, 10.5, 12.0, 16.0]).__next__
    stream = io.StringIO()
    report = ProgressReport(10.0, delay=10.0, interval=5.0, stream=stream, clock=clock)
    for t in [1.0, 2.0, 3.0, 4.0, 5.0]:
        report(FakeContext(t))
    lines = stream.getvalue().splitlines()
    assert len(lines) == 2  # at 10.5 s and 16 s of wall time, not before
    assert "3.00 of 10.00 s (30 %)" in lines[0]
    assert "5.00 of 10.00 s (50 %)" in lines[1]


def test_snapshots_place_trunk_points_by_the_heading(robot):
    """A point 1 m ahead of a trunk at (1, 2) facing +y is at (1, 3) in the world."""
    q = np.array([1.0, 2.0, np.pi / 2, 0.0, 0.0, 0.0])
    points = plotting._trunk_to_world(robot, q, np.array([[1.0, 0.0], [0.0, 1.0]]))
    np.testing.assert_allclose(points, [[1.0, 3.0], [0.0, 2.0]], atol=1e-15)


@pytest.mark.slow
def test_importing_the_plots_leaves_the_backend_alone():
    """A notebook's interactive backend survives `import stc_drake.tools.plotting`; the CLI picks Agg."""
    import subprocess
    import sys
    code = ("import matplotlib; matplotlib.use('svg'); import stc_drake.tools.plotting; import stc_drake.tools.cli; "
            "print(matplotlib.get_backend())")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() \
        == "svg"


@pytest.mark.slow
def test_the_recording_and_the_figure_draw_obstacles_and_the_payload(tmp_path, capsys):
    out = tmp_path / "course"
    assert cli.main(["simulate", "obstacle_course:around", "--set", "path.duration=1", "--set", "payload.mass=1",
                     "--set", "payload.inertia=[0.001,0.001,0.001]", "--out", str(out)]) == 0
    assert "least obstacle clearance" in capsys.readouterr().out
    commands = meshcat_commands((out / "recording.html").read_text())
    assert b"visualizer/obstacle_crate" in commands and b"payload" in commands


def test_the_comparison_table_keeps_its_columns_in_line_past_long_row_names():
    from stc_drake.tools.report import comparison_table
    scenario = load_scenario("paper_sim1", overrides=["path.duration=0.4"])
    result = simulate(scenario)
    table = comparison_table({"first": result, "second run": result}, load_robot(scenario)).splitlines()
    assert any(len(line.split("  ")[0]) > 32 for line in table[1:])  # "periods with rest centre of mass …"
    assert len({len(line) for line in table}) == 1  # every cell right-aligned to the same columns


@pytest.mark.parametrize("extent", [0.1, 1.0, 4.0])
def test_the_recording_s_camera_frames_the_run(extent):
    """The camera aims at the middle of the run, 0.3 m up, and sees every point of it within the
    view: no further off its axis than VIEW_FILL of half the field, and no nearer than 0.5 m."""
    from stc_drake.simulation.visualization import CAMERA_FIELD, VIEW_FILL, recording_camera
    rng = np.random.default_rng(int(10 * extent))
    trunk = rng.uniform(-extent / 2, extent / 2, (50, 2)) + [3.0, -1.0]
    hand = np.column_stack([trunk + rng.uniform(-0.3, 0.3, (50, 2)), rng.uniform(0.2, 0.9, 50)])
    position, target = recording_camera(trunk, hand)
    points = np.vstack([np.column_stack([trunk, np.zeros(50)]), hand])
    middle = 0.5 * (points.min(axis=0) + points.max(axis=0))
    np.testing.assert_allclose(target, [middle[0], middle[1], 0.3])
    axis = (target - position) / np.linalg.norm(target - position)
    rays = points - position
    angles = np.arccos(rays @ axis / np.linalg.norm(rays, axis=1))
    assert np.max(angles) < 0.5 * CAMERA_FIELD
    assert np.linalg.norm(position - target) > 0.5
    assert position[2] > target[2] and position[1] < target[1]  # from above, on the −y side
    if extent >= 1.0:  # a large run fills the view: it reaches out over half of the field's half-angle
        assert np.max(angles) > 0.5 * VIEW_FILL * 0.5 * CAMERA_FIELD
