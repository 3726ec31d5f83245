"""Meshcat: the robot, its support polygon, the ZMP and the end-effector paths.

Watch live in a browser, or record the run into one self-contained HTML file
that replays offline. Meshcat listens on localhost only.
"""

import logging

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams, Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import InputPort, LeafSystem

ROOT = "/stc"
SUPPORT = f"{ROOT}/support"
DESIRED_PATH_COLOUR = Rgba(0.1, 0.1, 0.1, 1.0)
ACTUAL_PATH_COLOUR = Rgba(0.85, 0.1, 0.1, 1.0)
POLYGON_COLOUR = Rgba(0.1, 0.4, 0.9, 1.0)
ZMP_COLOUR = Rgba(0.9, 0.1, 0.6, 1.0)
ZMP_RADIUS = 0.008  # m
LIFT_OFF_GROUND = 0.001  # m, draws the polygon and ZMP just above the ground


def start_meshcat():
    """A Meshcat server on localhost, on a free port (its address: `web_url()`).

    Returns:
        The Meshcat.
    """
    drake_log = logging.getLogger("drake")
    previous = drake_log.level
    drake_log.setLevel(logging.WARNING)  # Drake announces every server at info level
    try:
        return Meshcat(MeshcatParams(host="localhost", port=0))
    finally:
        drake_log.setLevel(previous)


def draw_path(meshcat, name, points, colour):
    """A polyline through `points` (k × 3, world frame, m) at /stc/NAME.

    Args:
        meshcat: The Meshcat to draw in.
        name: The path's name under /stc.
        points: k × 3 points (world frame, m).
        colour: The line's Rgba.
    """
    meshcat.SetLine(f"{ROOT}/{name}", np.asarray(points, dtype=float).T, 2.0, colour)


class StabilityVisualizer(LeafSystem):
    """Shows the support polygon under the trunk and the ZMP inside it.

    Inputs: `configuration` q (m, rad) and `zmp` (x, y) in the trunk frame (m).
    Publishes every `period` seconds; while Meshcat records, into the recording.

    Args:
        meshcat: The Meshcat to draw in.
        robot: The RobotModel, with its support polygon.
        period: The publishing period (s).

    .. pydrake_system::

        name: StabilityVisualizer
        input_ports:
        - configuration
        - zmp
    """

    def __init__(self, meshcat, robot, period):
        super().__init__()
        self._meshcat = meshcat
        self._robot = robot
        self._configuration_input = self.DeclareVectorInputPort("configuration", robot.configuration_size)
        self._zmp_input = self.DeclareVectorInputPort("zmp", 2)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)
        self.DeclareInitializationPublishEvent(self._publish)
        polygon = robot.polygon.vertices.copy()
        polygon[:, 2] += LIFT_OFF_GROUND
        meshcat.SetLine(f"{SUPPORT}/polygon", np.vstack([polygon, polygon[:1]]).T, 3.0, POLYGON_COLOUR)
        meshcat.SetObject(f"{SUPPORT}/zmp", Sphere(ZMP_RADIUS), ZMP_COLOUR)

    def get_configuration_input_port(self) -> InputPort:
        return self._configuration_input

    def get_zmp_input_port(self) -> InputPort:
        return self._zmp_input

    def _publish(self, context):
        q = self._configuration_input.Eval(context)
        x, y = self._zmp_input.Eval(context)
        t = context.get_time()
        self._meshcat.SetTransform(SUPPORT, self._robot.trunk_pose(q), t)
        self._meshcat.SetTransform(
            f"{SUPPORT}/zmp", RigidTransform([x, y, self._robot.polygon.height + LIFT_OFF_GROUND]), t)


def write_recording(meshcat, path):
    """Ends the recording and writes it as one HTML file that replays offline.

    Args:
        meshcat: The Meshcat that records.
        path: The HTML file to write.
    """
    meshcat.StopRecording()
    meshcat.PublishRecording()
    with open(path, "w", encoding="utf-8") as file:
        file.write(meshcat.StaticHtml())
