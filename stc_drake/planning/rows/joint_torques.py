"""The joints' torque rows: the planned motion within every actuator's effort limit.

Pure numpy. The generalized force a joint needs is affine in the command v (`LoadPoints`), so
that |τ_i(v)| ≤ e_i are two linear rows per joint with a finite limit e_i (N·m, N for a
prismatic joint). While moving they hold over this period and, for the brake that certifies
v, at its start with and without the velocity products (the brake's joint forces lie between
them but for the change of gravity as the arm travels v·T_b, which the rows leave out); a stop
holds them at the period's start. The wheels' rows also need the ground's force on the wheel,
and live with it in `ground`.
"""

import numpy as np

from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.planning.linearisation import BRAKING, BRAKING_WITHOUT_PRODUCTS, START
from stc_drake.planning.qp import RowBlock, SlackPrice
from stc_drake.planning.rows import Phase, RowFamily
from stc_drake.planning.rows.uncertainty import Uncertainty

# What giving way on the torque rows costs the relaxed program: per N·m and per (N·m)²; far above
# any tracking gain.
TORQUE_SLACK = SlackPrice(penalty=1e3, curvature=1e3)
JOINT_TORQUE = "joint_torque"  # the rows' family


class JointTorqueRows(RowFamily):
    """The arm joints' torque rows (module docstring), for every payload model; none where no
    arm joint has a limit.

    Args:
        efforts: The torque limit per entry of q̇_v (N·m, N; inf for none); the wheels' are not used.
        uncertainty: The Uncertainty the rows hold for.
    """

    name = JOINT_TORQUE
    binding_names = (JOINT_TORQUE,)

    def __init__(self, efforts, uncertainty: Uncertainty = Uncertainty()):
        efforts = np.asarray(efforts, dtype=float)
        limited = np.flatnonzero(np.isfinite(efforts))
        self.limited = limited[limited >= WHEEL_COUNT]
        self.uncertainty = uncertainty
        # Each point's rows τ ≤ e, then −τ ≤ e: ± the limited joints' rows of a load vector.
        count = self.limited.size
        self._signed = np.zeros((2 * count, 6 + efforts.size))
        self._signed[np.arange(count), 6 + self.limited] = 1.0
        self._signed[count + np.arange(count), 6 + self.limited] = -1.0
        self._efforts = np.tile(efforts[self.limited], 2)
        self._points = {Phase.MOVING: np.array([START, BRAKING, BRAKING_WITHOUT_PRODUCTS]), Phase.STOPPING: START}

    def blocks(self, linearisation, phase: Phase) -> list[RowBlock]:
        if not self.limited.size:
            return []
        points, uncertainty = np.atleast_1d(self._points[phase]), self.uncertainty
        slack = TORQUE_SLACK if phase is Phase.MOVING else None
        blocks = []
        for model in uncertainty.models(linearisation):
            loads = model.points
            tightening = uncertainty.load_tightening(self._signed, model, points)
            room = self._efforts if tightening is None else self._efforts - tightening  # (points ×) 2 limited
            matrix = self._signed @ loads.matrices[points]  # points × 2 limited × nv
            bound = room - loads.offsets[points] @ self._signed.T
            blocks.append(RowBlock(matrix.reshape(-1, matrix.shape[-1]), bound.reshape(-1), slack, family=JOINT_TORQUE))
        return blocks
