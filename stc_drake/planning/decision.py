"""What a control period decided: its ControllerStatus and its StcQpResult."""

import enum
from dataclasses import dataclass

import numpy as np

from stc_drake.planning.linearisation import Linearisation


class ControllerStatus(enum.IntEnum):
    """What the controller did in a control period."""

    OK = 0  # the QP solved: the command tracks the path within every limit, and can stop safely
    TASK_RELAXED = 1  # the path could not be tracked within the hard constraints: the command
    # follows it as closely as they allow, and can still stop safely (the centre of mass's rest
    # margin giving way as little as it can where the linearisation falls behind a fast arm)
    SAFE_STOP = 2  # no command keeps a safe stop in reach: the command brakes towards rest as
    # fast as the acceleration limits allow with the ZMP at least δ inside
    LEAST_TIPPING_STOP = 3  # not even that: the command brakes with the smallest largest twist
    TILTED = 4  # the trunk's measured tilt says the robot is off a support; the planner plans as
    # if it stood on all of them (controller.recovery off)
    RECOVERING = 5  # off a support: the recovery's program drives the tilt back (`recovery`)


@dataclass(frozen=True)
class StcQpResult:
    """One control period's decision.

    Attributes:
        command: The velocity command q̇_v (rad/s).
        acceleration: Its acceleration q̈_v = (command − previous)/Δt (rad/s²).
        predicted_stability_twists: The predicted stability twists ū (N·m).
        status: The ControllerStatus.
        linearisation: The Linearisation it was planned on (None when read back from a state).
        binding: The names (`StcQp.binding_families`) whose rows bind at the command (OK and
            TASK_RELAXED periods; empty for a stop).
        unmet: For a SAFE_STOP or LEAST_TIPPING_STOP period planned from the moving programs, the
            names whose moving rows its command misses, or JOINT_LIMITS where the box left no
            moving command (`stc_qp.unmet_families`): what kept the robot from moving on.
        within_noise: A TASK_RELAXED period whose task gave way by no more than the state's own
            error asks of it (`StcQp.noise_speed`): the noise's, not the path's.
    """

    command: np.ndarray
    acceleration: np.ndarray
    predicted_stability_twists: np.ndarray
    status: "ControllerStatus"
    linearisation: Linearisation | None = None
    binding: frozenset = frozenset()
    unmet: frozenset = frozenset()
    within_noise: bool = False
