"""The push-energy rows: the static room over each edge that a push declared by its force and
duration (`controller.uncertainty.push`) cannot take the robot over (`pivot.push_room`).

Pure numpy; wrenches [f; τ] in the trunk frame (`zmp`). As the rest rows do, they hold at the
brake's rest configuration q + v T_b, where the twist u_i = −W d_i places the centre of mass d_i
inside edge i: −u_i(v) ≥ W min(d_min,i, d_i now), so that a robot with less room than the push
needs is never moved nearer that edge, and every configuration from q to the rest (the twists
are affine in the arm's travel) keeps the room the rest keeps. The room follows from the robot's
inertia about each edge, the end effector's distance from it and the centre of mass's height at
q (`Linearisation.pivots`), for each payload model's weight; the relaxed program lets the rows
give way at the rest rows' price.
"""

import numpy as np

from stc_drake.config.planner import PushImpulseConfig
from stc_drake.planning.linearisation import REST, WRENCH
from stc_drake.planning.pivot import push_room
from stc_drake.planning.qp import RowBlock
from stc_drake.planning.rows import Phase, RowFamily
from stc_drake.planning.rows.rest import REST_SLACK
from stc_drake.planning.rows.uncertainty import Uncertainty

PUSH_ENERGY = "push_energy"  # the rows' family


class PushEnergyRows(RowFamily):
    """Each edge's static room against the declared push (module docstring); a stop has none.

    Args:
        polygon: The SupportPolygon.
        push: The PushImpulseConfig, declared.
        uncertainty: The Uncertainty the rows hold for.
    """

    name = PUSH_ENERGY
    binding_names = (PUSH_ENERGY,)

    def __init__(self, polygon, push: PushImpulseConfig, uncertainty: Uncertainty = Uncertainty()):
        self.polygon = polygon
        self.force, self.duration = float(push.force), float(push.duration)
        self.uncertainty = uncertainty
        self._negated_transpose = -polygon.twist_matrix.T

    def room(self, linearisation, weight: float) -> np.ndarray:
        """d_min per edge (m; inf where no room is enough) at the Linearisation's configuration,
        for a robot of `weight` (N).

        Raises:
            ValueError: If the Linearisation has no `pivots`.
        """
        pivots = linearisation.pivots
        if pivots is None:
            raise ValueError("PushEnergyRows: the Linearisation has no pivots; a planner linearises them where its "
                             "controller.uncertainty.push is declared (Linearising(..., pivot_terms=True))")
        return push_room(self.force, self.duration, pivots.levers, pivots.inertias, weight, pivots.height)

    def distances(self, linearisation) -> np.ndarray:
        """d_i now (m): how far inside each edge the centre of mass lies at the Linearisation's
        configuration (its twist at rest is −W d_i)."""
        return linearisation.points.offsets[REST, WRENCH] @ self._negated_transpose / linearisation.weight

    def blocks(self, linearisation, phase: Phase) -> list[RowBlock]:
        if phase is Phase.STOPPING:
            return []
        rows, blocks = self.polygon.twist_matrix, []
        for model in self.uncertainty.models(linearisation):
            loads, weight, distances = model.points, model.weight, self.distances(model)
            bound = weight * (distances - np.minimum(self.room(linearisation, weight), distances))
            if self.uncertainty.tightens:
                bound = bound - self.uncertainty.wrench_tightening(rows, model, slice(REST, REST + 1))[0]
            blocks.append(RowBlock(rows @ loads.matrices[REST, WRENCH], bound, REST_SLACK, family=PUSH_ENERGY))
        return blocks
