"""The rows under a declared model error: a payload mass, a centre of mass, a mass scale and a push.

A command the uncertain rows admit must meet the nominal rows of every robot in the declared
set; the sampled robots are the planner's own plant with its masses changed in the context.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import ControllerConfig, UncertaintyConfig
from stc_drake.config.robot import PayloadConfig
from stc_drake.config.scenario import Scenario
from stc_drake.config.simulation import FaultsConfig
from stc_drake.errors import UnstableStartWarning
from stc_drake.planning.ground_forces import shortfall
from stc_drake.planning.qp import CONSTRAINT_TOLERANCE, Qp
from stc_drake.planning.rows import Phase
from stc_drake.planning.rows.ground import GroundForceRows
from stc_drake.planning.rows.joint_torques import JointTorqueRows
from stc_drake.planning.rows.uncertainty import StateErrorBound
from stc_drake.planning.solvers import Program, SolverCascade
from stc_drake.planning.stc_qp import ControllerStatus, StcQp
from stc_drake.robots.model_files import load_robot
from stc_drake.simulation.faults import perturb_plant
from stc_drake.simulation.run import simulate

UNCERTAINTY = UncertaintyConfig(payload_mass=1.0, centre_of_mass=0.003, mass_scale=0.1)


@pytest.fixture(scope="module")
def carrying():
    """carry_payload's robot (2 kg in the hand) 13 mm from an edge, its arm moving towards it."""
    scenario = load_scenario("carry_payload")
    robot = load_robot(scenario)
    return robot, np.array([0.0, 0.0, 0.0, -1.12, -0.56, 0.38]), np.array([0.0, 0.0, 0.47, 0.27, 0.29])


def _fastest_arm(qp, robot, q, previous, drive=(0.0, 0.0, 1.0, 1.0, 1.0)):
    """The command that speeds the arm (or the joints `drive` weighs) on as much as the rows allow."""
    lin = qp.linearisation(q, previous)
    lower, upper = qp.limits.command_box(q, previous)
    program = Qp(1e-3 * np.eye(5), -np.asarray(drive), lower, upper, qp.blocks(lin, Phase.MOVING))
    solution = SolverCascade().solve(Program(program), np.zeros(program.size))
    assert solution is not None
    return solution[:5]


def _family(qp, kind):
    """The family of `qp`'s recipe of that kind."""
    return next(family for family in qp.recipe if isinstance(family, kind))


def _ground_misses(qp, lin, command):
    """How far each point of the period misses the ground's rows of `qp` at `command` with the best
    split (`shortfall`, ≤ 0 where one meets them)."""
    ground, loads = _family(qp, GroundForceRows), lin.points
    return [shortfall(ground.contacts, ground.limits, (A @ command + b)[:6], (A @ command + b)[6:8])
            for A, b in zip(loads.matrices, loads.offsets)]


@settings(max_examples=20, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=11, max_size=11), st.floats(0.2, 3.0))
def test_a_linearisation_with_a_payload_is_that_of_the_robot_carrying_it(values, mass):
    """with_payload(m) against the robot with a point mass m welded at its end effector's origin,
    linearised from rest (where the velocity products vanish): the same wrench and joint forces."""
    values = np.array(values)
    q = np.concatenate([values[:2], [np.pi * values[2]], 1.2 * values[3:6]])
    command = 0.05 * values[6:11]
    plain = load_robot(Scenario())
    carrying = load_robot(Scenario(payload=PayloadConfig(mass=mass)))
    config = ControllerConfig()
    rest = np.zeros(5)
    lin = StcQp(plain, config, 10.0).linearisation(q, rest).with_payload(mass)
    truth = StcQp(carrying, config, 10.0).linearisation(q, rest)
    for planned, actual in ((lin.command_wrench(), truth.command_wrench()),
                            (lin.command_joint_forces(), truth.command_joint_forces())):
        np.testing.assert_allclose(planned[0] @ command + planned[1], actual[0] @ command + actual[1], atol=1e-9)
    np.testing.assert_allclose(lin.static_rate, truth.static_rate, atol=1e-9)


def _sampled_linearisation(robot, q, previous, mass_scale, centre_shift, payload):
    """The Linearisation of the planner's robot with its bodies scaled, its centre of mass moved by
    `centre_shift` (m, trunk x and y) and `payload` kg at its end effector."""
    plant = robot.plant
    context = plant.CreateDefaultContext()
    trunk, total = robot.base_body.default_mass(), plant.CalcTotalMass(context)
    offset = np.array([*centre_shift, 0.0]) * total / trunk  # the trunk's shift that moves the robot's by it
    faults = FaultsConfig(mass_scale=mass_scale, centre_of_mass_offset=offset.tolist())
    instance = robot.base_body.model_instance()
    perturb_plant(plant, context, instance, robot.base_body.name(), faults)
    qp = StcQp(robot, ControllerConfig(), 10.0)
    return qp.linearisation(q, previous).with_payload(payload), qp


@pytest.mark.parametrize("seed", range(4))
def test_a_command_the_uncertain_rows_admit_is_safe_for_every_sampled_robot(carrying, stability_rows, seed):
    """Payload 2 ± 1 kg, centre of mass ± 3 mm, masses ± 10 %: sampled robots within the set."""
    robot, q, previous = carrying
    rng = np.random.default_rng(seed)
    command = _fastest_arm(StcQp(robot, ControllerConfig(uncertainty=UNCERTAINTY), 10.0), robot, q, previous)
    for _ in range(10):
        sampled, nominal = _sampled_linearisation(
            robot, q, previous, 1.0 + rng.uniform(-0.1, 0.1), rng.uniform(-0.003, 0.003, 2), rng.uniform(-1.0, 1.0))
        G, h = stability_rows(nominal, sampled)
        assert np.all(G @ command <= h + CONSTRAINT_TOLERANCE)
        assert max(_ground_misses(nominal, sampled, command)) <= 1e-6


def test_the_nominal_rows_alone_admit_a_command_a_robot_of_the_set_refuses(carrying, stability_rows):
    """Without the declared uncertainty the arm speeds on further than the lightest robot with
    its centre of mass 3 mm off allows: the tightening is not vacuous."""
    robot, q, previous = carrying
    command = _fastest_arm(StcQp(robot, ControllerConfig(), 10.0), robot, q, previous)
    worst = []
    for payload in (-1.0, 1.0):
        for shift in ([0.003, 0.003], [-0.003, -0.003], [0.003, -0.003], [-0.003, 0.003]):
            sampled, nominal = _sampled_linearisation(robot, q, previous, 0.9, shift, payload)
            G, h = stability_rows(nominal, sampled)
            worst.append(np.max(G @ command - h))
    assert max(worst) > 0.1  # N·m


PUSH = 2.0  # N: what the carrying robot, 13 mm from an edge, has room for


def _pushed_rows_hold(robot, q, previous, command, force, stability_rows):
    """The largest miss (N·m or N) of the nominal rows of the robot pushed at the hand by `force`."""
    nominal = StcQp(robot, ControllerConfig(), 10.0)
    pushed = nominal.linearisation(q, previous, external_force=[0.0, 0.0, 0.0, *force, 0.0])
    G, h = stability_rows(nominal, pushed)
    misses = [np.max(G @ command - h), *_ground_misses(nominal, pushed, command)]
    torques, = _family(nominal, JointTorqueRows).blocks(pushed, Phase.MOVING)
    misses.append(np.max(torques.matrix @ command - torques.bound))
    return max(misses)


@pytest.mark.parametrize("seed, drive", [(0, "arm"), (1, "arm"), (2, "wheels"), (3, "wheels")])
def test_a_command_the_push_rows_admit_is_safe_under_every_sampled_push(carrying, stability_rows, seed, drive):
    """Pushes of up to 2 N at the hand, on the circle and inside it, each as a known external force
    (the planner's own path for one, `external_support_terms`): every row of the pushed robot holds,
    with the arm driven on against the ZMP rows, or the wheels against the ground's."""
    robot, q, previous = carrying
    rng = np.random.default_rng(seed)
    qp = StcQp(robot, ControllerConfig(uncertainty=UncertaintyConfig(push_force=PUSH)), 10.0)
    weights = {"arm": (0.0, 0.0, 1.0, 1.0, 1.0), "wheels": (1.0, -1.0, 0.0, 0.0, 0.0)}[drive]
    command = _fastest_arm(qp, robot, q, previous, weights)
    angles = rng.uniform(0, 2 * np.pi, 8)
    sizes = np.concatenate([np.full(4, PUSH), rng.uniform(0, PUSH, 4)])
    for angle, size in zip(angles, sizes):
        force = size * np.array([np.cos(angle), np.sin(angle)])
        assert _pushed_rows_hold(robot, q, previous, command, force, stability_rows) <= 1e-6


def test_the_nominal_rows_alone_admit_a_command_a_pushed_robot_refuses(carrying, stability_rows):
    """Without the declared push the arm speeds on further than some 2 N push allows."""
    robot, q, previous = carrying
    command = _fastest_arm(StcQp(robot, ControllerConfig(), 10.0), robot, q, previous)
    worst = max(_pushed_rows_hold(robot, q, previous, command, PUSH * np.array([np.cos(a), np.sin(a)]), stability_rows)
                for a in np.linspace(0, 2 * np.pi, 16, endpoint=False))
    assert worst > 0.1  # N·m


def test_a_declared_push_tightens_a_torque_row_by_its_lever():
    """An arm joint's torque rows lose P ‖(J_v)_xy,j‖: the push's moment about it at the hand."""
    robot = load_robot(Scenario())
    q = np.array([0.0, 0.0, 0.3, 0.4, -0.6, 0.9])
    plain = StcQp(robot, ControllerConfig(), 10.0)
    pushed = StcQp(robot, ControllerConfig(uncertainty=UncertaintyConfig(push_force=10.0)), 10.0)
    lin = pushed.linearisation(q, np.zeros(5))
    (loose,), (tight,) = (_family(qp, JointTorqueRows).blocks(lin, Phase.STOPPING) for qp in (plain, pushed))
    levers = np.linalg.norm(lin.task_jacobian[:2, 2:], axis=0)  # m: the hand's horizontal speed per joint rate
    np.testing.assert_allclose(loose.bound - tight.bound, 10.0 * np.concatenate([levers, levers]), rtol=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=22, max_size=22), st.sampled_from([0.0, 0.02, 4 / 3]))
def test_a_push_tightening_bounds_the_push_on_any_row_for_any_command_within_a_step(values, rest_time):
    """PushBound.wrench_tightening against the push's own share and rate (`external_support_terms`),
    for a random row, a push on the circle |F| = P and a command within one step of the last; and
    without a rate (τ = 0) the push along the row's own direction meets the bound exactly."""
    values = np.array(values)
    robot = load_robot(Scenario())
    q = np.concatenate([values[:2], [np.pi * values[2]], 1.2 * values[3:6]])
    previous = values[6:11]
    qp = StcQp(robot, ControllerConfig(uncertainty=UncertaintyConfig(push_force=PUSH)), 10.0)
    context = robot.plant.CreateDefaultContext()
    robot.set_state(context, q, previous)
    lin = qp.linearisation(q, previous)
    row = values[11:17]
    push = qp.uncertainty.push
    command = previous + values[17:22] * push.steps
    bound = push.wrench_tightening(row[np.newaxis], lin, rest_time)[0]
    for angle in np.linspace(0.0, 2 * np.pi, 72, endpoint=False):  # every 5°
        force = PUSH * np.array([np.cos(angle), np.sin(angle)])
        share, rate = robot.external_support_terms(context, q, lin.task_jacobian, [0.0, 0.0, 0.0, *force, 0.0])
        assert row @ (share + rest_time * rate @ command) <= bound + 1e-9
    lever = row @ lin.push.share
    if rest_time == 0.0 and np.linalg.norm(lever) > 1e-9:
        aligned = PUSH * lever / np.linalg.norm(lever)
        worst, _ = robot.external_support_terms(context, q, lin.task_jacobian, [0.0, 0.0, 0.0, *aligned, 0.0])
        assert row @ worst == pytest.approx(bound, rel=1e-12)


@pytest.mark.slow
def test_a_start_short_of_a_declared_push_s_room_is_warned_of_and_moved_back_into_it():
    """carry_payload starts 19 mm inside; 8 N at the hand, 0.6 m up, needs 24 mm more on a robot
    of 196 N. Warned of, the robot is never taken nearer an edge than it starts, and ends with
    the room the push needs."""
    scenario = load_scenario("carry_payload", overrides=["controller.uncertainty.push_force=8"])
    with pytest.warns(UnstableStartWarning, match="moves it back into room"):
        result = simulate(scenario)
    assert result.periods_by_status[ControllerStatus.TASK_RELAXED] > 0
    assert np.min(result.margin) >= result.margin[0] - 1e-4  # m: the monitor's exact ZMP, the rows linearised
    robot = load_robot(scenario)
    context = robot.plant.CreateDefaultContext()
    robot.set_state(context, result.configuration[-1], np.zeros(robot.reduced_velocity_count))
    hand_height = robot.end_effector_position(context)[2]
    weight = robot.plant.CalcTotalMass(context) * 9.81
    assert result.static_margin[-1] >= 8.0 * hand_height / weight


JOINT_ERROR_DEG = 0.5  # what the estimate may have each arm joint off by


def _state_read_misses(robot, q_true, previous, command, stability_rows):
    """The largest miss (N·m, N) of every nominal row (ZMP, rest, ground, torques) of the robot at
    its true configuration, for a command planned from another."""
    nominal = StcQp(robot, ControllerConfig(), 10.0)
    lin = nominal.linearisation(q_true, previous)
    G, h = stability_rows(nominal, lin)
    torques, = _family(nominal, JointTorqueRows).blocks(lin, Phase.MOVING)
    return max(np.max(G @ command - h), *_ground_misses(nominal, lin, command),
               np.max(torques.matrix @ command - torques.bound))


@pytest.mark.parametrize("seed", range(3))
def test_a_command_planned_from_a_state_read_off_is_safe_for_every_sampled_true_state(carrying, stability_rows,
                                                                                     seed):
    """Planned from the read state with the arm joints declared up to 0.5° off: every row of the
    true robot holds at sampled true states, the box's corners among them (where the weight's
    lever moves most), with the arm driven on against the rows."""
    robot, q, previous = carrying
    rng = np.random.default_rng(seed)
    declared = UncertaintyConfig(joint_angle_deg=JOINT_ERROR_DEG)
    command = _fastest_arm(StcQp(robot, ControllerConfig(uncertainty=declared), 10.0), robot, q, previous)
    bound = np.radians(JOINT_ERROR_DEG)
    corners = [np.array(signs) for signs in np.ndindex(2, 2, 2)]
    offsets = [bound * (2 * corner - 1) for corner in corners] + list(rng.uniform(-bound, bound, (6, 3)))
    for offset in offsets:
        q_true = q + np.concatenate([np.zeros(3), offset])
        assert _state_read_misses(robot, q_true, previous, command, stability_rows) <= 1e-6


def test_the_nominal_rows_alone_admit_a_command_some_true_state_refuses(carrying, stability_rows):
    """Without the declared state error the arm speeds on further than a true state 0.5° off allows."""
    robot, q, previous = carrying
    command = _fastest_arm(StcQp(robot, ControllerConfig(), 10.0), robot, q, previous)
    bound = np.radians(JOINT_ERROR_DEG)
    worst = max(_state_read_misses(robot, q + np.concatenate([np.zeros(3), bound * (2 * np.array(corner) - 1)]),
                                   previous, command, stability_rows) for corner in np.ndindex(2, 2, 2))
    assert worst > 0.1  # N·m


def test_a_state_error_tightens_a_row_by_its_loads_at_the_joints_read_off():
    """At the previous command (where the step's reach is all that a command adds) a row tightens
    by Σ_j max± |r (L(q ± δ_j e_j) − L(q))|, the loads of the robot linearised there by hand."""
    robot = load_robot(Scenario())
    q, previous = np.array([0.0, 0.0, 0.3, 0.4, -0.6, 0.9]), np.array([0.5, 0.2, 0.3, -0.2, 0.1])
    declared = UncertaintyConfig(joint_angle_deg=0.4)
    qp, plain = StcQp(robot, ControllerConfig(uncertainty=declared), 10.0), StcQp(robot, ControllerConfig(), 10.0)
    lin = qp.linearisation(q, previous)
    rows = np.random.default_rng(1).standard_normal((4, 6))
    at_q = plain.linearisation(q, previous).points
    expected = np.zeros((5, 4))
    for joint in range(3):
        changes = []
        for sign in (1.0, -1.0):
            moved = q.copy()
            moved[3 + joint] += sign * np.radians(0.4)
            loads = plain.linearisation(moved, previous).points
            changes.append(np.abs(np.einsum("kl,plv->pkv", rows, loads.matrices[:, :6] - at_q.matrices[:, :6])
                                  @ previous + (loads.offsets[:, :6] - at_q.offsets[:, :6]) @ rows.T))
        expected += np.maximum(*changes)
    state = qp.uncertainty.state
    without_reach = StateErrorBound(state.joint_error, np.zeros(5))
    np.testing.assert_allclose(without_reach.load_tightenings(rows, lin, slice(None), slice(0, 6)), expected,
                               rtol=1e-9, atol=1e-12)
    assert np.all(state.load_tightenings(rows, lin, slice(None), slice(0, 6)) > expected)  # and the step's reach
