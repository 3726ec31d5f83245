"""The ground's rows: every support keeps its floor, every wheel's ground force stays in its
friction cone and every wheel motor within its torque, over the period and along the brake.

Pure numpy; the balance, the split rows and their elimination are `ground_forces`'. While
moving, the rows hold at each of the period's points (`LoadPoints`), each point with its own
split of the ground's forces and its own slack (so that a point already out of reach, a push
the wheels cannot take at the start, does not hold back the others from giving way less); a
support below the floor is never unloaded further (`kept_floors`), and the floor itself holds
at the brake's rest, at the steep price of GROUND_SLACK, which the relaxed program reaches
first. A stop holds them at the period's start where a braking command meets them.
"""

import numpy as np

from stc_drake.planning.ground_forces import (
    GROUND_SLACK,
    SUPPORT_FLOOR,
    TRACTION,
    WHEEL_TORQUE,
    GroundContacts,
    GroundLimits,
    GroundRows,
    kept_floors,
)
from stc_drake.planning.linearisation import REST, START
from stc_drake.planning.qp import RowBlock
from stc_drake.planning.rows import Phase, RowFamily
from stc_drake.planning.rows.uncertainty import Uncertainty

GROUND_LOADS = slice(0, 8)  # a point's support wrench [f; τ] and wheel joints' forces τ_w


class GroundForceRows(RowFamily):
    """The ground's floor, traction and wheel-motor rows (module docstring), for every payload
    model; none without a floor, a friction cone or a wheel's torque limit (the loads' N ≥ 0 is
    then the ZMP rows' own).

    Args:
        contacts: The GroundContacts.
        limits: The GroundLimits.
        uncertainty: The Uncertainty the rows hold for.
        keep_floors: Keep a support below the floor no worse off (`kept_floors`); without, every
            support's floor is the limits' own.
    """

    name = "ground"
    binding_names = (SUPPORT_FLOOR, TRACTION, WHEEL_TORQUE)

    def __init__(self, contacts: GroundContacts, limits: GroundLimits, uncertainty: Uncertainty = Uncertainty(), *,
                 keep_floors: bool = True):
        self.contacts, self.limits, self.uncertainty, self.keep_floors = contacts, limits, uncertainty, keep_floors
        self.rows = GroundRows.of(contacts, limits)
        self.active = bool(limits.min_support_force or limits.friction is not None
                           or np.any(np.isfinite(limits.wheel_efforts)))

    def blocks(self, linearisation, phase: Phase) -> list[RowBlock]:
        if not self.active:
            return []
        moving = phase is Phase.MOVING
        points = slice(START, REST + 1) if moving else slice(START, START + 1)
        slack = GROUND_SLACK if moving else None
        blocks = []
        for model in self.uncertainty.models(linearisation):
            loads = model.points
            matrices, offsets = loads.matrices[points, GROUND_LOADS], loads.offsets[points, GROUND_LOADS]
            floors = kept_floors(self.contacts, self.limits, model.static) if self.keep_floors else None
            tightenings = self.uncertainty.wrench_tightening(self.rows.split_on_wrench, model, points)
            blocks += self.rows.point_blocks(matrices, offsets, slack, tightenings, floors)
            if moving and floors is not None and (floors < self.limits.min_support_force).any():
                blocks += self.rows.point_blocks(matrices[-1:], offsets[-1:], slack,
                                                 None if tightenings is None else tightenings[-1:])
        return blocks
