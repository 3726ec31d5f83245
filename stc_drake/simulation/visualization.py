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


# The recording's camera: it looks down on the run at this elevation, from this bearing off
# the world's −y axis, far enough that a view of this field (three.js's 75°) holds the run.
CAMERA_ELEVATION = np.radians(30.0)
CAMERA_BEARING = np.radians(-15.0)
CAMERA_FIELD = np.radians(75.0)
VIEW_FILL = 0.8  # of the view's height that the run's extent fills
ARM_HEIGHT = 0.3  # m: where the camera aims above the ground
MINIMUM_RADIUS = 0.5  # m: a run that barely moves is framed as one of this radius


def recording_camera(trunk_path, end_effector_path) -> tuple[np.ndarray, np.ndarray]:
    """(camera position, target) (m, world frame) that frame a run: the target at the middle of
    the trunk's and the end effector's paths, ARM_HEIGHT up, the distance such that the sphere
    about it that holds them fills VIEW_FILL of the view.

    Args:
        trunk_path: The trunk origin's (x, y) over the run (k × 2, world frame, m).
        end_effector_path: The end effector's positions (k × 3, world frame, m).

    Returns:
        (position, target).
    """
    trunk_path = np.asarray(trunk_path, dtype=float)
    points = np.vstack([np.column_stack([trunk_path, np.zeros(len(trunk_path))]),
                        np.asarray(end_effector_path, dtype=float)])
    low, high = points.min(axis=0), points.max(axis=0)
    target = np.array([0.5 * (low[0] + high[0]), 0.5 * (low[1] + high[1]), ARM_HEIGHT])
    # Every point lies within the sphere of this radius about the target, which the view holds
    # whole from this distance: VIEW_FILL of the field's half-angle.
    radius = max(float(np.max(np.linalg.norm(points - target, axis=1))), MINIMUM_RADIUS)
    distance = radius / np.sin(VIEW_FILL * 0.5 * CAMERA_FIELD)
    direction = np.array([np.sin(CAMERA_BEARING) * np.cos(CAMERA_ELEVATION),
                          -np.cos(CAMERA_BEARING) * np.cos(CAMERA_ELEVATION), np.sin(CAMERA_ELEVATION)])
    return target + distance * direction, target


def write_recording(meshcat, path, camera: tuple | None = None):
    """Ends the recording and writes it as one HTML file that replays offline.

    Args:
        meshcat: The Meshcat that records.
        path: The HTML file to write.
        camera: (position, target) (m, world frame) the page opens looking from and at
            (`recording_camera`); None keeps the view Meshcat has.
    """
    meshcat.StopRecording()
    meshcat.PublishRecording()
    if camera is not None:
        aim_camera(meshcat, *camera)
    with open(path, "w", encoding="utf-8") as file:
        file.write(meshcat.StaticHtml())


def aim_camera(meshcat, position, target):
    """Puts Meshcat's camera at `position`, looking at `target` (m, world frame), in a way its
    static page keeps: the camera's frame moved to the target, and the camera, which looks at
    that frame's origin, placed off it (in its frame, whose y is up: world (x, y, z) is (x, z, −y)).
    `Meshcat.SetCameraPose` sends the target as a command that the page does not keep.

    Args:
        meshcat: The Meshcat.
        position: The camera's position (m, world frame).
        target: The point it looks at (m, world frame).
    """
    offset = np.asarray(position, dtype=float) - np.asarray(target, dtype=float)
    meshcat.SetTransform("/Cameras/default", RigidTransform(np.asarray(target, dtype=float)))
    meshcat.SetProperty("/Cameras/default/rotated/<object>", "position", [offset[0], offset[2], -offset[1]])
