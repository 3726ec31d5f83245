"""Room in the rows for a push the planner is not told of: a horizontal force at the hand.

Pure numpy. A force F = (F_x, F_y, 0) (N, world frame) at the end effector's origin adds
Γ F + τ R(F) v to the support wrench of a point of the period (`PushTerms`), τ being how long
the rest wrench's rate acts there: 0 now and as the brake starts, Δt at the period's end, T_b
at the brake's rest. Over |F| ≤ P the worst case of a row w·F^S is

    P ‖w Γ + τ (w R_x v, w R_y v)‖,

which is not linear in v. With v within one period's acceleration step s of the previous
command v_p (every program's box is), it is at most

    P (‖w Γ + τ (w R_x v_p, w R_y v_p)‖ + τ ‖(|w R_x| s, |w R_y| s)‖),

the amount by which `PushBound` tightens the row's bound. An arm joint's torque changes by
−(J_vᵀ F)_j, at most P ‖(J_v)_xy,j‖.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PushTerms:
    """What a horizontal world force at the end effector adds to a Linearisation's wrenches.

    Attributes:
        share: Γ (6 × 2): the support wrench's change [f; τ] (trunk frame) per N of F_x and of F_y.
        rates: (R_x, R_y) (2 × 6 × nv): the rate of each column of Γ per unit q̇_v held for one second.
    """

    share: np.ndarray
    rates: np.ndarray


@dataclass(frozen=True)
class PushBound:
    """A push of up to `force` N at the end effector, horizontal and in any direction.

    Attributes:
        force: P (N).
        steps: s, the most each entry of q̇_v changes in one period (rad/s).
    """

    force: float
    steps: np.ndarray

    def wrench_tightening(self, rows, linearisation, rest_time: float) -> np.ndarray:
        """How much rows w·F^S ≤ b of a point of the period tighten (module docstring).

        Args:
            rows: The rows w (k × 6), on [f; τ] in the trunk frame.
            linearisation: The Linearisation, with its `push` terms.
            rest_time: τ (s) of the point.

        Returns:
            The k amounts (the rows' units).
        """
        push, previous = linearisation.push, linearisation.previous
        rows = np.asarray(rows)
        worst = rows @ push.share
        if not rest_time:
            return self.force * np.linalg.norm(worst, axis=1)
        rates = np.stack([rows @ rate for rate in push.rates])  # 2 × k × nv
        worst = worst + rest_time * (rates @ previous).T
        reach = rest_time * (np.abs(rates) @ self.steps).T
        return self.force * (np.linalg.norm(worst, axis=1) + np.linalg.norm(reach, axis=1))

    def joint_tightening(self, linearisation, joints) -> np.ndarray:
        """How much each of `joints`' torque rows ±τ_j ≤ e_j tightens: P ‖(J_v)_xy,j‖ (N·m, N).

        Args:
            linearisation: The Linearisation, whose task Jacobian J_v gives the arm joints' lever.
            joints: Indices into q̇_v of arm joints.

        Returns:
            One amount per joint.
        """
        return self.force * np.linalg.norm(linearisation.task_jacobian[:2, joints], axis=0)
