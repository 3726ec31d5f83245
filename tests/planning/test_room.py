"""What each entry of controller.uncertainty costs the ZMP in room at rest (docs/physical_limits.md):
each formula worked from the plant, against the planner's own rows (`planning.room`)."""

import warnings

import numpy as np
import pytest

from stc_drake import load_robot, load_scenario
from stc_drake.errors import UnstableStartWarning
from stc_drake.planning.ground_forces import block_shortfall
from stc_drake.planning.linearisation import FORCE_Z, START
from stc_drake.planning.recipe import ground_limits, planned_efforts
from stc_drake.planning.room import CENTRE_OF_MASS, JOINT_ANGLE, PUSH_FORCE, room_at_rest, room_shares
from stc_drake.planning.rows import Phase
from stc_drake.planning.rows.ground import GroundForceRows
from stc_drake.planning.rows.rest import RestRows
from stc_drake.planning.rows.uncertainty import PushBound, StateErrorBound, Uncertainty
from stc_drake.planning.rows.zmp import ZmpRows
from stc_drake.planning.stc_qp import StcQp
from stc_drake.simulation.run import simulate

GRAVITY = 9.81  # m/s², the plant's


class AtRest:
    """carry_payload's start with `uncertainty`, at rest: its StcQp and Linearisation, and what
    the plant says there (the robot's mass with its 2 kg load, its centre of mass, the hand, the
    ground's height; world frame, the trunk at the origin heading along x)."""

    def __init__(self, uncertainty="{}"):
        self.scenario = load_scenario("carry_payload", overrides=[f"controller.uncertainty={uncertainty}"])
        self.robot = robot = load_robot(self.scenario)
        self.q = q = self.scenario.initial_configuration(robot)
        self.qp = StcQp(robot, self.scenario.controller, self.scenario.path.duration)
        rest = np.zeros(robot.reduced_velocity_count)
        self.lin = self.qp.linearisation(q, rest)
        context = self.context = robot.plant.CreateDefaultContext()
        robot.set_state(context, q, rest)
        self.mass = robot.plant.CalcTotalMass(context)
        self.centre = robot.plant.CalcCenterOfMassPositionInWorld(context)
        self.hand = robot.end_effector_position(context)
        self.ground = robot.trunk_pose(q).translation()[2] + robot.polygon.height
        self.revolute = robot.arm_scenario_scale != 1.0

    def inside(self, point):
        """How far inside each edge a ground point (x, y) lies (m)."""
        return self.robot.polygon.edge_distances(point[:2])

    def shares(self, uncertainty=None):
        return room_shares(self.lin, self.robot.polygon, self.scenario.controller.zmp_margin,
                           uncertainty or self.qp.uncertainty, self.revolute)


def test_a_push_costs_p_h_over_w():
    """18 N at the hand, 0.60 m above the ground, on a robot of 196 N: 54.8 mm on every edge, the
    force's moment about any edge's line being P h at most."""
    at = AtRest("{push_force: 18.0}")
    cost = at.shares().costs[PUSH_FORCE][0]
    height, weight = at.hand[2] - at.ground, at.mass * GRAVITY
    np.testing.assert_allclose(cost, 18.0 * height / weight, rtol=1e-9)
    assert (round(height, 2), round(weight), round(1e3 * cost[0], 1)) == (0.60, 196, 54.8)


def test_a_push_costs_the_brake_s_rest_a_little_more():
    """The rest rows hold where the brake stops, which one period's step of the arm moves within T_b:
    3.4 mm per N on carry_payload against the stop's 3.0."""
    at = AtRest("{push_force: 1.0}")
    weight = at.lin.weight
    plain = RestRows(at.robot.polygon, 0.01).blocks(at.lin, Phase.MOVING)[0].bound
    pushed = RestRows(at.robot.polygon, 0.01, at.qp.uncertainty).blocks(at.lin, Phase.MOVING)[0].bound
    assert np.round(1e3 * (plain - pushed) / weight, 1).tolist() == [3.4, 3.4, 3.3]
    assert np.all(plain - pushed > 1.05 * at.shares().costs[PUSH_FORCE][0] * weight)


def test_a_payload_error_moves_the_heavier_and_the_lighter_robot_s_zmp():
    """1 kg more at the hand's origin moves the centre of mass towards the hand by 1/(m + 1) of the
    way; 3 kg less is the load's 2 kg less, no payload at all."""
    at = AtRest("{payload_mass: 3.0}")
    shares = at.shares()
    assert shares.payload_changes == (-2.0, 3.0)
    for model, change in enumerate(shares.payload_changes):
        moved = (at.mass * at.centre + change * at.hand) / (at.mass + change)
        np.testing.assert_allclose(shares.distances[model], at.inside(moved), rtol=0, atol=1e-9)
    d_c, d_p = at.inside(at.centre), at.inside(at.hand)
    np.testing.assert_allclose(shares.nominal - shares.distances[1], 3.0 * (d_c - d_p) / (at.mass + 3.0), atol=1e-9)
    one = AtRest("{payload_mass: 1.0}")
    room = room_at_rest(one.lin, one.robot.polygon, 0.002, one.qp.uncertainty, one.revolute)
    assert (room.edge, round(1e3 * room.costs["payload_mass"], 1), room.payload_change) == (0, 11.7, 1.0)


def test_a_centre_of_mass_error_costs_the_corner_of_its_square():
    """|Δc| along x and along y: the worst shift towards edge i is |Δc| (|ê_x| + |ê_y|); 13.6 mm per
    cm on carry_payload's edge 1, which runs 0.21 m back and 0.12 m across."""
    at = AtRest("{centre_of_mass: 0.01}")
    edges = at.robot.polygon.unit_edges
    cost = at.shares().costs[CENTRE_OF_MASS][0]
    np.testing.assert_allclose(cost, 0.01 * (np.abs(edges[:, 0]) + np.abs(edges[:, 1])), rtol=1e-9)
    assert round(1e3 * cost[0], 1) == 13.6


def test_a_joint_error_costs_the_centre_of_mass_s_move_and_that_of_a_step_s_inertia():
    """Each arm joint read 1° off moves the centre of mass, Σ_j max± |d_i(q ± δ e_j) − d_i(q)| (what
    the rows take with no step); the step's acceleration adds what the error changes in its
    inertial wrench: 2.3 mm on carry_payload's edge 1, 1.6 of it the centre of mass's."""
    at = AtRest("{joint_angle_deg: 1.0}")
    moves = np.zeros(at.robot.polygon.vertex_count)
    for joint in range(at.robot.arm_joint_count):
        off = []
        for sign in (1.0, -1.0):
            q = at.q.copy()
            q[3 + joint] += sign * np.radians(1.0)
            at.robot.set_state(at.context, q, np.zeros(at.robot.reduced_velocity_count))
            off.append(np.abs(at.inside(at.robot.plant.CalcCenterOfMassPositionInWorld(at.context)) -
                              at.inside(at.centre)))
        moves += np.max(off, axis=0)
    state = at.qp.uncertainty.state
    without_step = Uncertainty(state=StateErrorBound(state.joint_error, np.zeros_like(state.steps)))
    np.testing.assert_allclose(at.shares(without_step).costs[JOINT_ANGLE][0], moves, rtol=1e-6)
    cost = at.shares().costs[JOINT_ANGLE][0]
    assert np.all(cost > moves) and (round(1e3 * cost[0], 1), round(1e3 * moves[0], 1)) == (2.3, 1.6)


def test_a_mass_scale_costs_no_room_but_the_floor_and_the_torques():
    at = AtRest("{mass_scale: 0.1}")
    plain, scaled = [ZmpRows(at.robot.polygon, 0.002, errors, keep_room=False).blocks(at.lin, Phase.STOPPING)
                     for errors in (Uncertainty(), at.qp.uncertainty)]
    np.testing.assert_array_equal(plain[0].bound, scaled[0].bound)
    assert at.shares().costs == {}
    controller = at.scenario.controller
    assert ground_limits(at.robot, controller).min_support_force == pytest.approx(2.0 / 0.9)
    np.testing.assert_allclose(planned_efforts(at.robot, controller),
                               (1.0 - controller.torque_reserve) / 1.1 * at.robot.effort_limits())


def test_the_shares_add_up_to_the_rows_of_the_whole_set():
    """What the set leaves is the stop's ZMP rows' own bound at rest, over f_z, for every model and edge."""
    at = AtRest("{payload_mass: 1.5, centre_of_mass: 0.002, push_force: 4.0, joint_angle_deg: 0.5}")
    shares = at.shares()
    rows = ZmpRows(at.robot.polygon, 0.002, at.qp.uncertainty, keep_room=False).blocks(at.lin, Phase.STOPPING)
    models = at.qp.uncertainty.models(at.lin)
    whole = [block.bound / model.points.offsets[START, FORCE_Z] for block, model in zip(rows, models)]
    np.testing.assert_allclose(shares.left, whole, rtol=0, atol=1e-12)


def test_a_push_asks_the_wheels_grip_too():
    """On carry_payload at rest the traction rows hold for pushes of up to 4.3 N, the floors to
    5.6 N: the wheels carry the push and the turn it gives the base, and the least loaded
    support is a wheel, with 18 N on it."""
    at = AtRest("{push_force: 1.0}")
    family = next(family for family in at.qp.recipe if isinstance(family, GroundForceRows))
    steps = at.qp.uncertainty.push.steps

    def shortfall(force, which):
        rows = GroundForceRows(family.contacts, family.limits, Uncertainty(push=PushBound(force, steps)),
                               keep_floors=False)
        (block,) = rows.blocks(at.lin, Phase.STOPPING)
        chosen = np.array([name == which for name in block.families()])
        return block_shortfall(block._replace(matrix=block.matrix[chosen], bound=block.bound[chosen],
                                              auxiliary=block.auxiliary[chosen], family=which))

    def largest(which):
        low, high = 0.0, 100.0
        for _ in range(40):
            low, high = ((low + high) / 2, high) if shortfall((low + high) / 2, which) <= 0 else (low, (low + high) / 2)
        return low

    assert round(largest("traction"), 1) == 4.3 and round(largest("support_floor"), 1) == 5.6
    loads = family.contacts.loads(at.lin.static)[:family.contacts.count]
    assert round(float(np.min(loads)), 1) == 18.0 and int(np.argmin(loads)) in family.contacts.wheels


@pytest.mark.slow
def test_a_first_guess_that_takes_the_room_stops_the_robot_and_a_priced_one_moves_it():
    """The first guess of docs/physical_limits.md relaxes or stops in every period after the first
    and stops in most; the set priced to fit the start's room tracks the path."""
    guessed = load_scenario("carry_payload", overrides=[
        "controller.uncertainty={payload_mass: 1.5, mass_scale: 0.1, push_force: 18.0}"])
    with pytest.warns(UnstableStartWarning, match="leaves no room to move"):
        stuck = simulate(guessed)
    counts = stuck.periods_by_status
    assert counts[0] <= 1 and counts[2] > counts.sum() / 2 and counts[1] > counts.sum() / 3
    assert round(1e3 * stuck.margin[-1], 1) == 27.5  # mm inside edge 1, the set asking 70 mm at the start
    priced = load_scenario("carry_payload", overrides=[
        "controller.uncertainty={payload_mass: 0.5, mass_scale: 0.1, push_force: 3.0}"])
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnstableStartWarning)
        moving = simulate(priced)
    assert moving.periods_by_status[1] == 5 and moving.periods_by_status[0] == 495
    error = np.linalg.norm(moving.end_effector_position - moving.end_effector_desired_position, axis=1)
    assert round(1e3 * error.max(), 1) == 0.8  # mm
