"""The static rows of a quasi-static planner: the centre of mass's ground projection δ inside the
polygon at the period's end, in place of the ZMP's rows (the `static` planner).

Pure numpy; wrenches [f; τ] in the trunk frame (`zmp`). At rest the support wrench is the robot's
weight through its centre of mass, so u_i + δ f_z ≤ 0 of the wrench at rest at q + vΔt places the
centre of mass's projection δ or more inside edge i. The wrench at rest is affine in the arm's
travel: at q + vΔt it is the brake's rest's (`LoadPoints`, at q + v T_b) with its matrix scaled by
Δt/T_b. What the motion adds (the inertia, the velocity products) is left out, as
static-stability planners leave it out. A stop has no such rows: it brakes within its box.
"""

import numpy as np

from stc_drake.planning.linearisation import END, REST, WRENCH
from stc_drake.planning.qp import RowBlock
from stc_drake.planning.rows import Phase, RowFamily
from stc_drake.planning.rows.uncertainty import Uncertainty
from stc_drake.planning.rows.zmp import margin_twist_matrix

STATIC_CENTRE_OF_MASS = "static_centre_of_mass"  # the rows' family


class StaticRows(RowFamily):
    """The centre of mass δ inside at the period's end (module docstring), for every payload
    model; the rows never give way.

    Args:
        polygon: The SupportPolygon.
        margin: δ (m).
        uncertainty: The Uncertainty the rows hold for.
    """

    name = STATIC_CENTRE_OF_MASS
    binding_names = (STATIC_CENTRE_OF_MASS,)

    def __init__(self, polygon, margin: float, uncertainty: Uncertainty = Uncertainty()):
        self.rows = margin_twist_matrix(polygon, margin)
        self.uncertainty = uncertainty

    def blocks(self, linearisation, phase: Phase) -> list[RowBlock]:
        if phase is Phase.STOPPING:
            return []
        rows, blocks = self.rows, []
        travel = linearisation.period / linearisation.braking_time  # the period's share of the rest's travel
        for model in self.uncertainty.models(linearisation):
            loads = model.points
            bound = -(rows @ loads.offsets[REST, WRENCH])
            if self.uncertainty.tightens:
                # A push held over the period, Δt.
                bound = bound - self.uncertainty.wrench_tightening(rows, model, slice(END, END + 1))[0]
            blocks.append(RowBlock(travel * (rows @ loads.matrices[REST, WRENCH]), np.asarray(bound),
                                   family=STATIC_CENTRE_OF_MASS))
        return blocks
