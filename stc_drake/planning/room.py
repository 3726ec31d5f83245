"""How much of the ZMP's room at rest each entry of `controller.uncertainty` takes.

Pure numpy on a Linearisation at rest (v = v_prev = 0). The ZMP rows a stop holds (`rows.zmp`,
at the period's start) ask u_i + δ f_z ≤ 0 of every robot of the declared set: the ZMP δ inside
edge i. At rest the ZMP lies d_i = −u_i/f_z inside, and each model error tightens the row by
an amount that, over f_z, is the room it takes (m):

- payload_mass Δm: the lightest and heaviest robot are models of their own (`Uncertainty.models`),
  whose ZMPs lie nearer or farther than the nominal one, Δm (d_i(c) − d_i(p))/(m + Δm) nearer
  for the heavier, with m the robot's mass, c its centre of mass and p the end effector;
- centre_of_mass |Δc|: |Δc| (|ê_x| + |ê_y|), ê the edge's direction;
- push_force P: P h/W, h the end effector's height above the ground and W the model's weight;
- joint_angle_deg and joint_position δ_j: what the loads at q ± δ_j e_j differ by, joint by joint;
- mass_scale: none (a common scale moves no ZMP; it raises the floor and lowers the torque limits).

They add up (`Uncertainty.wrench_tightening`), so that d_i − δ − Σ costs is what the set leaves.
Where that is below zero at the start, the planner keeps the ZMP no nearer that edge than it is
(`uncertainty.kept_tightening`) while the rest rows give way and move it back into room.
"""

from dataclasses import dataclass, replace

import numpy as np

from stc_drake.planning.linearisation import FORCE_Z, START, Linearisation
from stc_drake.planning.rows import Phase
from stc_drake.planning.rows.uncertainty import StateChanges, Uncertainty
from stc_drake.planning.rows.zmp import ZmpRows

PAYLOAD_MASS, CENTRE_OF_MASS, PUSH_FORCE = "payload_mass", "centre_of_mass", "push_force"
JOINT_ANGLE, JOINT_POSITION = "joint_angle_deg", "joint_position"


@dataclass(frozen=True)
class RoomAtRest:
    """The ZMP's room at rest over the edge where the declared set leaves the least.

    Attributes:
        edge: The edge's index (0 for the first, from the first vertex to the second).
        distance: d_i (m): how far inside that edge the nominal robot's ZMP lies at rest.
        margin: δ (m), `controller.zmp_margin`.
        costs: The room (m) each declared entry of `controller.uncertainty` takes there, by its
            name (payload_mass, centre_of_mass, push_force, joint_angle_deg, joint_position), for
            the robot of the set that has least: for payload_mass, how much nearer the edge its
            ZMP lies than the nominal robot's (less than 0 if farther).
        payload_change: The mass (kg) that robot carries more than the nominal one (less than 0
            for less; 0 without a payload_mass).
    """

    edge: int
    distance: float
    margin: float
    costs: dict
    payload_change: float = 0.0

    @property
    def left(self) -> float:
        """d_i − δ − Σ costs (m): the room the set leaves; below 0 it has none."""
        return self.distance - self.margin - sum(self.costs.values())


@dataclass(frozen=True)
class RoomShares:
    """The ZMP's room at rest over every edge, for every robot model of the declared set, and
    what each entry takes of it (module docstring).

    Attributes:
        margin: δ (m), `controller.zmp_margin`.
        nominal: d_i (m) of the nominal robot, one per edge.
        distances: d_i (m) of each payload model (`Uncertainty.models`: the nominal robot alone,
            or the lightest then the heaviest), models × edges.
        costs: The room (m) each declared entry but payload_mass and mass_scale takes, by name,
            models × edges: its tightening of the rows u_i + δ f_z ≤ 0, over f_z.
        payload_changes: The mass (kg) each model carries more than the nominal robot.
    """

    margin: float
    nominal: np.ndarray
    distances: np.ndarray
    costs: dict
    payload_changes: tuple

    @property
    def left(self) -> np.ndarray:
        """d_i − δ − Σ costs (m) of each model over each edge: the room the set leaves."""
        return self.distances - self.margin - sum(self.costs.values(), np.zeros_like(self.distances))


def room_shares(linearisation: Linearisation, polygon, zmp_margin: float, uncertainty: Uncertainty,
                revolute: np.ndarray) -> RoomShares:
    """The RoomShares of the declared set at the Linearisation's configuration.

    Args:
        linearisation: The robot at rest: its previous command 0.
        polygon: The SupportPolygon.
        zmp_margin: δ (m).
        uncertainty: The Uncertainty of `controller.uncertainty` (`recipe.planner_uncertainty`).
        revolute: Whether each arm joint is revolute (else prismatic), for the state's errors.

    Returns:
        The RoomShares.

    Raises:
        ValueError: If the Linearisation's previous command is not 0.
    """
    if np.any(linearisation.previous):
        raise ValueError("room_shares: the Linearisation must be at rest (its previous command 0)")
    payload = Uncertainty(payload_error=uncertainty.payload_error, payload_mass=uncertainty.payload_mass)
    kept = np.array(_distances(linearisation, polygon, zmp_margin, payload))  # d_i − δ
    costs = {name: kept - np.array(_distances(linearisation, polygon, zmp_margin, payload, entry))
             for name, entry in _entries(uncertainty, linearisation, revolute)}
    changes = ((0.0,) if not uncertainty.payload_error else
               (-min(uncertainty.payload_error, uncertainty.payload_mass), uncertainty.payload_error))
    nominal = _distances(linearisation, polygon, 0.0, Uncertainty())[0]
    return RoomShares(float(zmp_margin), nominal, kept + zmp_margin, costs, changes)


def room_at_rest(linearisation: Linearisation, polygon, zmp_margin: float, uncertainty: Uncertainty,
                 revolute: np.ndarray) -> RoomAtRest:
    """The RoomAtRest of the edge and robot of the declared set with the least room left at the
    Linearisation's configuration; the arguments and the error are `room_shares`'."""
    shares = room_shares(linearisation, polygon, zmp_margin, uncertainty, revolute)
    model, edge = np.unravel_index(np.argmin(shares.left), shares.distances.shape)
    nominal = shares.nominal[edge]
    taken = {PAYLOAD_MASS: float(nominal - shares.distances[model, edge])} if uncertainty.payload_error else {}
    taken.update({name: float(cost[model, edge]) for name, cost in shares.costs.items()})
    return RoomAtRest(int(edge), float(nominal), float(zmp_margin), taken, shares.payload_changes[model])


def _distances(linearisation, polygon, margin, payload, entry=None):
    """d_i − δ (m) of each of the payload's models, for δ = `margin`, less what `entry` (an
    Uncertainty's own fields and the Linearisation they need) tightens them by: one array of
    edges per model."""
    errors, lin = (payload, linearisation) if entry is None else entry
    rows = ZmpRows(polygon, margin, errors, keep_room=False)
    return [block.bound / model.points.offsets[START, FORCE_Z]
            for block, model in zip(rows.blocks(lin, Phase.STOPPING), errors.models(lin))]


def _entries(uncertainty, linearisation, revolute):
    """(name, (the Uncertainty of that entry alone with the payload's models, its Linearisation))
    of each declared entry but payload_mass and mass_scale; the state's errors split by joint kind."""
    payload = {"payload_error": uncertainty.payload_error, "payload_mass": uncertainty.payload_mass}
    if uncertainty.centre_of_mass:
        yield CENTRE_OF_MASS, (Uncertainty(centre_of_mass=uncertainty.centre_of_mass, **payload), linearisation)
    if uncertainty.push is not None:
        yield PUSH_FORCE, (Uncertainty(push=uncertainty.push, **payload), linearisation)
    if uncertainty.state is None:
        return
    error = uncertainty.state.joint_error[-revolute.size:]
    read_off = np.flatnonzero(error)  # the joints of the StateChanges, in their order
    changes = linearisation.state_changes
    for name, kind in ((JOINT_ANGLE, revolute), (JOINT_POSITION, ~revolute)):
        joints = kind[read_off]
        if joints.any():
            subset = StateChanges(changes.matrices[joints], changes.offsets[joints])
            yield name, (Uncertainty(state=uncertainty.state, **payload), replace(linearisation, state_changes=subset))
