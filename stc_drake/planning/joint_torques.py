"""The joints' torque rows: the planned motion within every actuator's effort limit.

Pure numpy. The generalized force a joint needs is affine in the command v
(`Linearisation.command_joint_forces`), so |τ_i(v)| ≤ e_i are two linear rows per
joint with a finite limit e_i (N·m, N for a prismatic joint). They hold over this
period and, for the brake that certifies v, at its start with and without the
velocity products (the brake's joint forces lie between them but for the change of
gravity as the arm travels v·T_b, which the rows leave out). The wheels' rows also
need the ground's force on the wheel, and live with it in `ground_forces`.
"""

import numpy as np

from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.planning.programs import RowBlock, SlackPrice

# What giving way on the torque rows costs the programs that may (relaxed, stops): per N·m and
# per (N·m)²; far above any tracking gain.
TORQUE_SLACK = SlackPrice(penalty=1e3, curvature=1e3)
JOINT_TORQUE = "joint_torque"  # the rows' family


def torque_block(linearisation, efforts, braking_time: float | None,
                 slack: SlackPrice | None = None, push=None) -> RowBlock | None:
    """The arm joints' torque rows as a RowBlock, or None when no arm joint has a limit.

    Args:
        linearisation: The Linearisation of this period.
        efforts: The torque limit per entry of q̇_v (N·m, N; inf for none); the wheels' are not used.
        braking_time: T_b (s), to hold the rows along the brake too; None for this period only.
        slack: The SlackPrice at which the block may give way (None: never).
        push: The PushBound the rows hold for (`pushes`), or None.

    Returns:
        The RowBlock, or None.
    """
    efforts = np.asarray(efforts, dtype=float)
    limited = np.flatnonzero(np.isfinite(efforts))
    limited = limited[limited >= WHEEL_COUNT]
    if not limited.size:
        return None
    lin = linearisation
    forces = [lin.command_joint_forces()]
    if braking_time is not None:
        forces += [lin.braking_joint_forces(braking_time), (-lin.joint_inertia / braking_time, lin.joint_static)]
    room = efforts[limited] - (0.0 if push is None else push.joint_tightening(lin, limited))
    A = np.array([A[limited] for A, _ in forces])  # one matrix per point, its limited joints' rows
    b = np.array([b[limited] for _, b in forces])
    # Each point's rows τ ≤ e, then −τ ≤ e.
    matrix = np.concatenate((A, -A), axis=1).reshape(-1, A.shape[2])
    bound = np.concatenate((room - b, room + b), axis=1).reshape(-1)
    return RowBlock(matrix, bound, slack, family=JOINT_TORQUE)
