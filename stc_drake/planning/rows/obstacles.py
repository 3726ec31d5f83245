"""The obstacle rows: the velocity dampers of `clearance`, which the linearisation carries
where the planner has a geometry query.

They hold in the main, the relaxed and the first stop program; the plain stop and the stop of
least tipping, where no braking command meets them (a row that jumped by more than one period's
braking takes off: a new pair, or closest features that switched), let them give way at
CLEARANCE_SLACK, a price steep enough that they brake first.
"""

from stc_drake.planning.qp import RowBlock, SlackPrice
from stc_drake.planning.rows import Phase, RowFamily

OBSTACLE = "obstacle"  # the rows' family
# What giving way on the obstacle rows costs the stops that may, where no braking command meets
# them: (m/s)² per m/s and per (m/s)²; far above any braking cost, as for the rest rows.
CLEARANCE_SLACK = SlackPrice(penalty=1e3, curvature=1e3)


class ObstacleRows(RowFamily):
    """The obstacle dampers' rows of a Linearisation (module docstring); none without them."""

    name = OBSTACLE
    binding_names = (OBSTACLE,)
    essential = True
    stop_slack = CLEARANCE_SLACK

    def blocks(self, linearisation, phase: Phase) -> list[RowBlock]:
        if linearisation.clearance is None:
            return []
        return [RowBlock(*linearisation.clearance, family=OBSTACLE)]
