"""The rest rows: at the brake's rest configuration q + v T_b, where the ZMP is the centre of
mass, the centre of mass stays at least min(s, its distance now) inside each edge, so that a
robot nearer an edge than the static margin s is never moved nearer (s ≥ δ).

Pure numpy; wrenches [f; τ] in the trunk frame (`zmp`). The twists at rest are linear in the
arm's travel, so that the rows are linear in v; the relaxed program lets them give way, at
REST_SLACK, where the arm has moved faster than the linearisation of its rest can follow. The
same twists at rest make the variance term of the cost (`rest_twists`).
"""

import numpy as np

from stc_drake.planning.linearisation import REST, WRENCH
from stc_drake.planning.qp import RowBlock, SlackPrice
from stc_drake.planning.rows import Phase, RowFamily
from stc_drake.planning.rows.uncertainty import Uncertainty

REST_CENTRE_OF_MASS = "rest_centre_of_mass"  # the rows' family
# What giving way on the rest rows costs the relaxed program: (m/s)² per N·m and per (N·m)²;
# far above any tracking gain, so that σ > 0 only where needed.
REST_SLACK = SlackPrice(penalty=1e3, curvature=1e3)


def rest_twists(linearisation, polygon) -> tuple[np.ndarray, np.ndarray]:
    """(matrix, offset) of the twists ū at rest after the brake, affine in v (N·m).

    Args:
        linearisation: The Linearisation of this period.
        polygon: The SupportPolygon.

    Returns:
        (matrix, offset) with ū = matrix v + offset (N·m).
    """
    loads, twist_rows = linearisation.points, polygon.twist_matrix
    return twist_rows @ loads.matrices[REST, WRENCH], twist_rows @ loads.offsets[REST, WRENCH]


class RestRows(RowFamily):
    """The centre of mass at least min(s, its distance now) inside at the brake's rest (module
    docstring), for every payload model; a stop has none.

    Args:
        polygon: The SupportPolygon.
        static_margin: s (m).
        uncertainty: The Uncertainty the rows hold for.
    """

    name = REST_CENTRE_OF_MASS
    binding_names = (REST_CENTRE_OF_MASS,)

    def __init__(self, polygon, static_margin: float, uncertainty: Uncertainty = Uncertainty()):
        self.polygon = polygon
        self.static_margin = float(static_margin)
        self.uncertainty = uncertainty
        self._negated_transpose = -polygon.twist_matrix.T

    def blocks(self, linearisation, phase: Phase) -> list[RowBlock]:
        if phase is Phase.STOPPING:
            return []
        rows, blocks = self.polygon.twist_matrix, []
        for model in self.uncertainty.models(linearisation):
            loads = model.points
            # u_i now the twists at rest, the centre of mass −u_i/W inside edge i: the rows ask
            # −u_i(v) ≥ W min(s, −u_i/W).
            negated_twists = loads.offsets[REST, WRENCH] @ self._negated_transpose
            weight = model.weight
            bound = negated_twists - weight * np.minimum(self.static_margin, negated_twists / weight)
            if self.uncertainty.tightens:
                bound = bound - self.uncertainty.wrench_tightening(rows, model, slice(REST, REST + 1))[0]
            blocks.append(RowBlock(rows @ loads.matrices[REST, WRENCH], bound, REST_SLACK, family=REST_CENTRE_OF_MASS))
        return blocks
