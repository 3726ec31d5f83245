"""The ZMP rows: a command leaves the zero-moment point δ inside the polygon over this period
and along the brake after it.

Pure numpy. Everything is affine in the command v = q̇_v that the controller holds over the
next period Δt, linearised at the configuration q where the period starts. Wrenches are
support wrenches [f; τ] in the trunk frame (N, and N·m about the trunk origin), as in
`stc_drake.geometry.support_polygon`; u_i + δ f_z ≤ 0 holds exactly when the ZMP is δ or more
inside edge i.

The backup that certifies a command is a *geometric brake*: after v, every joint rate
shrinks by the factor γ = 1 − Δt/T_b each period, a deceleration of |v|/T_b with the time
constant T_b (s). In its k-th period (k ≥ 1) the rate is ρv with ρ = γ^k, the joints have
moved by v·T_b·(1 − ρ), and the support wrench is, with the wrench at rest S linear in the
arm's displacement,

    f^S(ρ) = −ρ M_K v/T_b + S(q + v T_b (1 − ρ)) + ρ² P
           = ρ·[−M_K v/T_b + S(q) + ρP] + (1 − ρ)·S(q + v T_b)

with M_K the wrench per unit q̈_v and P the velocity products (Coriolis, centripetal,
K̇ q̇_v). Since ρP lies between 0 and P, f^S stays in the convex hull of three wrenches:
−M_K v/T_b + S(q) with and without P, and the wrench at rest at q + v T_b. The ZMP conditions
are linear in the wrench, so the whole brake keeps them when those three do. The brake moves
each joint by v·T_b in all, and it is the same brake from every state it passes through, so a
command it certifies leaves braking certified a period later.

While moving, the rows hold at the period's start and end (the paper's STC, backed off by δ)
and at the brake's start with and without the products; the brake's rest is the centre of
mass's (`rest`). A stop holds them at the period's start. A model error's tightening of them
is capped at the room the previous command leaves (`uncertainty.kept_tightening`), and while
moving so is the margin δ itself: where the previous command leaves the ZMP less than δ inside
an edge (a start at the edge, a state read off), the row asks that the ZMP get no nearer that
edge than the previous command has it, and never past it; the brake's rest rows, which the
relaxed program lets give way, then lead it back into room. Elsewhere the rows are as they
were, and a stop's are always δ inside (a SAFE_STOP keeps the ZMP δ inside).
"""

import numpy as np

from stc_drake.planning.linearisation import BRAKING_WITHOUT_PRODUCTS, FORCE_Z, START, WRENCH
from stc_drake.planning.qp import RowBlock
from stc_drake.planning.rows import Phase, RowFamily
from stc_drake.planning.rows.uncertainty import Uncertainty, kept_tightening

ZMP = "zmp"  # the rows' family
MOVING_POINTS = slice(START, BRAKING_WITHOUT_PRODUCTS + 1)  # START, END, BRAKING, BRAKING_WITHOUT_PRODUCTS


def margin_twist_matrix(polygon, margin) -> np.ndarray:
    """(n × 6) rows of u_i + δ·f_z: ≤ 0 exactly when the ZMP is δ or more inside edge i.

    Args:
        polygon: The SupportPolygon, with n edges.
        margin: δ (m).

    Returns:
        The rows, acting on a support wrench [f; τ] (N, N·m).
    """
    rows = np.array(polygon.twist_matrix)
    rows[:, FORCE_Z] += margin
    return rows


def geometric_brake(command, period, braking_time, steps) -> np.ndarray:
    """The commands of the brake after `command`: v (1 − Δt/T_b)^k for k = 1 … steps (rad/s).

    Args:
        command: v (rad/s).
        period: Δt (s).
        braking_time: T_b (s).
        steps: How many periods of the brake.

    Returns:
        steps × nv commands, one row per period (rad/s).
    """
    factors = (1.0 - period / braking_time) ** np.arange(1, steps + 1)
    return factors[:, np.newaxis] * np.asarray(command, dtype=float)[np.newaxis, :]


class ZmpRows(RowFamily):
    """The ZMP δ inside (module docstring): n rows per point, for every payload model; they
    never give way, the plain stop keeps them, and the stop of least tipping minimises their largest.

    Args:
        polygon: The SupportPolygon, with n edges.
        zmp_margin: δ (m).
        uncertainty: The Uncertainty the rows hold for.
        points: The points of a moving period the rows hold at (a slice of LoadPoints', or a
            list of its indices); the default is the brake's certificate.
        keep_room: Cap a model error's tightening at the room the previous command leaves
            (`kept_tightening`); without, the rows are those of the worst robot of the set.
    """

    name = ZMP
    binding_names = (ZMP,)
    essential = True
    least_tipping = True

    def __init__(self, polygon, zmp_margin: float, uncertainty: Uncertainty = Uncertainty(),
                 points: slice | list = MOVING_POINTS, *, keep_room: bool = True):
        self._twist_rows = np.array(polygon.twist_matrix)  # u_i alone
        self.rows = margin_twist_matrix(polygon, zmp_margin)
        self._negated_transpose = -self.rows.T  # h = −(rows · offset) for every point at once
        self.uncertainty = uncertainty
        self.keep_room = keep_room
        self.points = {Phase.MOVING: points, Phase.STOPPING: slice(START, START + 1)}

    def blocks(self, linearisation, phase: Phase) -> list[RowBlock]:
        points, rows, blocks = self.points[phase], self.rows, []
        for model in self.uncertainty.models(linearisation):
            loads = model.points
            G = rows @ loads.matrices[points, WRENCH]  # points × n × nv
            h = loads.offsets[points, WRENCH] @ self._negated_transpose  # points × n
            if self.keep_room and phase is Phase.MOVING:
                h = h + self._kept_margin(G, h, loads, points, model.previous)
            if self.uncertainty.tightens:
                tightening = self.uncertainty.wrench_tightening(rows, model, points)
                h = h - (kept_tightening(G, h, tightening, model.previous) if self.keep_room else tightening)
            blocks.append(RowBlock(G.reshape(-1, G.shape[2]), h.reshape(-1), family=ZMP))
        return blocks

    def _kept_margin(self, G, h, loads, points, previous):
        """How far each row's bound moves out where the previous command leaves the ZMP within δ of
        its edge: by what the previous command misses it by, up to δ f_z there (where the row
        without the margin would bind). Zero wherever the previous command meets the row."""
        missed = np.maximum(G @ previous - h, 0.0)
        if not missed.any():
            return missed
        vertical = loads.matrices[points, FORCE_Z] @ previous + loads.offsets[points, FORCE_Z]  # f_z at v_prev (N)
        margin = self.rows[:, FORCE_Z] - self._twist_rows[:, FORCE_Z]  # δ per row
        return np.minimum(missed, np.asarray(vertical)[..., np.newaxis] * margin)
