"""The two LCM messages between the planner and a robot, and the checks a receiver makes.

`robot_status` (the robot → the planner, once per control period) and `robot_command` (the
planner → the robot) are `lcm-gen --python` output shipped in `lcmtypes/stc_lcm/`; they need
only the standard library. Times on the wire are integer microseconds (`utime`); joint values
are in the planner's order of q̇_v: the wheels (left, right), then the arm's joints.

Run `python -m stc_drake.hardware.messages` (with the `lcm` package for `lcm-gen`) to
regenerate the Python types from the `.lcm` files.
"""

import shutil
import struct
import subprocess
import sys
import zlib
from itertools import chain
from pathlib import Path

import numpy as np

from stc_drake.geometry.differential_drive import BASE_POSE_SIZE
from stc_drake.hardware.lcmtypes.stc_lcm import robot_command, robot_status
from stc_drake.planning.tilt import TILT_SIZE

__all__ = ["robot_status", "robot_command", "ReadableStatus", "ReadableCommand", "LCM_SOURCES", "APPLYING",
           "HOLDING", "BRAKING", "UNREADABLE", "to_utime", "to_seconds", "status_problem", "command_problem",
           "generate_python"]

LCM_DIRECTORY = Path(__file__).resolve().parent / "lcmtypes"
LCM_SOURCES = (LCM_DIRECTORY / "robot_status.lcm", LCM_DIRECTORY / "robot_command.lcm")  # lcm-gen's order
MICROSECONDS_PER_SECOND = 1_000_000
APPLYING, HOLDING, BRAKING = DRIVER_STATES = (0, 1, 2)  # a status's driver_state
UNREADABLE = -1  # the num_joints of what `Readable*.decode` makes of bytes it cannot read


HEADER = struct.Struct(">8sqq")  # every message's fingerprint, utime and sequence number


def header(data: bytes) -> tuple[int, int]:
    """(utime, sequence) of an encoded status or command, read without decoding the rest."""
    _, utime, sequence = HEADER.unpack_from(data)
    return utime, sequence


def answered_status(data: bytes) -> int:
    """The status sequence number an encoded robot_command answers, read without decoding it."""
    return struct.unpack_from(">q", data, HEADER.size)[0]


def to_utime(seconds: float) -> int:
    """A time (s) as the wire's microseconds, rounded to the nearest."""
    return int(round(seconds * MICROSECONDS_PER_SECOND))


def to_seconds(utime: int) -> float:
    """The wire's microseconds as seconds."""
    return utime / MICROSECONDS_PER_SECOND


def readable(lcm_type):
    """`lcm_type` with a `decode` that never raises: bytes it cannot read (another type, cut
    short) give a message with num_joints UNREADABLE and a negative sequence number of their
    own, which the receivers refuse and count. For an LcmSubscriberSystem, so that a bad packet
    is refused rather than stopping the run. A decoded message is a value that nothing changes
    (its arrays are tuples), so where Drake copies a Python value as it clones a context or
    updates its state, the copy is the message itself."""

    class Readable(lcm_type):
        __slots__ = ()

        @staticmethod
        def decode(data):
            try:
                message = lcm_type.decode(data)
            except (ValueError, struct.error, UnicodeDecodeError, IndexError):
                message = lcm_type()
                message.num_joints = UNREADABLE
                message.sequence = -1 - zlib.crc32(bytes(data))
            message.joint_name = tuple(message.joint_name)  # lcm-gen reads a list: nothing may change it
            message.__class__ = Readable
            return message

        def __deepcopy__(self, memo):
            return self

    Readable.__name__ = Readable.__qualname__ = f"readable_{lcm_type.__name__}"
    return Readable


ReadableStatus, ReadableCommand = readable(robot_status), readable(robot_command)


def _joint_problem(message, joint_names, kind: str) -> str | None:
    if message.num_joints == UNREADABLE:
        return f"bytes that do not decode as a {kind}"
    if message.num_joints != len(joint_names) or len(message.joint_name) != message.num_joints:
        return f"{message.num_joints} joints, where the planner has {len(joint_names)}"
    if list(message.joint_name) != list(joint_names):
        unknown = [name for name in message.joint_name if name not in joint_names]
        return (f"unknown joints {unknown}" if unknown else
                f"the joints in the order {list(message.joint_name)}, not {list(joint_names)}")
    return None


def _non_finite(message, fields) -> str | None:
    if np.isfinite(np.fromiter(chain.from_iterable(getattr(message, name) for name in fields), float)).all():
        return None
    name = next(name for name in fields if not np.isfinite(np.asarray(getattr(message, name), float)).all())
    return f"a non-finite value in {name}"


def status_problem(message: robot_status, joint_names) -> str | None:
    """What is wrong with a status for the planner's `joint_names`, or None if nothing: a wrong
    joint count or name, an array of the wrong size, or a value that is not finite."""
    problem = _joint_problem(message, joint_names, "robot_status")
    if problem:
        return problem
    for name, size in (("position", message.num_joints), ("velocity", message.num_joints),
                       ("effort", message.num_joints), ("applied_velocity", message.num_joints),
                       ("base_pose", BASE_POSE_SIZE), ("base_twist", BASE_POSE_SIZE), ("trunk_tilt", TILT_SIZE)):
        if len(getattr(message, name)) != size:
            return f"{len(getattr(message, name))} values in {name}, not {size}"
    if message.driver_state not in DRIVER_STATES:
        return f"driver_state {message.driver_state}, not one of {DRIVER_STATES}"
    return _non_finite(message, ("position", "velocity", "effort", "applied_velocity", "base_pose", "base_twist",
                                 "trunk_tilt"))


def command_problem(message: robot_command, joint_names) -> str | None:
    """What is wrong with a command for the robot's `joint_names`, or None if nothing: a wrong
    joint count or name, an array of the wrong size, or a value that is not finite."""
    problem = _joint_problem(message, joint_names, "robot_command")
    if problem:
        return problem
    for name in ("velocity", "position", "acceleration"):
        if len(getattr(message, name)) != message.num_joints:
            return f"{len(getattr(message, name))} values in {name}, not {message.num_joints}"
    return _non_finite(message, ("velocity", "position", "acceleration"))


def generate_python(directory: Path) -> Path:
    """Runs `lcm-gen --python` on LCM_SOURCES into `directory`; returns the package it wrote.

    Raises:
        FileNotFoundError: If `lcm-gen` (from the `lcm` package) is not installed.
    """
    lcm_gen = shutil.which("lcm-gen") or shutil.which("lcm-gen", path=str(Path(sys.executable).parent))
    if lcm_gen is None:
        raise FileNotFoundError("lcm-gen is not installed: pip install lcm (or 'stc-drake[test]')")
    subprocess.run([lcm_gen, "--python", "--ppath", str(directory), *map(str, LCM_SOURCES)], check=True)
    return Path(directory) / "stc_lcm"


if __name__ == "__main__":
    print(f"wrote {generate_python(LCM_DIRECTORY)}")
