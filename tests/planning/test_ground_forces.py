"""The ground's forces at the supports: the balance, the traction rows against a brute-force
split, and the wheel motors' torque against the plant's inverse dynamics with those forces."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces
from pydrake.solvers import ClarabelSolver, MathematicalProgram

from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import ControllerConfig
from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.geometry.hull import clockwise_hull
from stc_drake.geometry.support_polygon import SupportPolygon
from stc_drake.planning.ground_forces import (
    FRICTION_CONE_FACES,
    GROUND_SLACK,
    GroundContacts,
    GroundLimits,
    GroundRows,
    split_rows,
)
from stc_drake.planning.linearisation import START
from stc_drake.planning.rows import Phase
from stc_drake.planning.rows.ground import GroundForceRows
from stc_drake.planning.stc_qp import StcQp
from stc_drake.robots.model_files import load_robot
from stc_drake.robots.synthetic import regular_support_polygon

FRICTION = 0.6


def _limits(robot, floor=0.0, friction=FRICTION, efforts=(np.inf, np.inf)):
    return GroundLimits(min_support_force=floor, friction=friction, wheel_efforts=efforts,
                        wheel_radius=robot.geometry.wheel_radius)


def _constant_point(wrench, nv, wheel_forces=(0.0, 0.0)):
    """One point's loads [f; τ; τ_w] that the command leaves be: (matrices, offsets) of `point_blocks`."""
    return np.zeros((1, 8, nv)), np.concatenate([wrench, wheel_forces])[np.newaxis].astype(float)


def test_the_reference_robot_has_three_supports_with_its_wheels_among_them(robot):
    contacts = GroundContacts.of(robot.polygon, robot.geometry)
    assert contacts.count == 3
    np.testing.assert_allclose(contacts.points[contacts.wheels[0]], [0.07, 0.12, -0.1])  # left, ROBOT.md p3
    np.testing.assert_allclose(contacts.points[contacts.wheels[1]], [0.07, -0.12, -0.1])  # right, p1
    assert contacts.freedom.shape == (7, 1)  # the lateral split, and nothing else


def test_wheels_off_the_polygon_are_supports_of_their_own(robot):
    """A polygon whose vertices miss the wheels (a ring of casters) gains the two wheel contacts;
    shared freely, the loads have n − 2 = 5 free directions, shared stiffly only the wheels'
    lateral split is free."""
    polygon = SupportPolygon(regular_support_polygon(5))
    contacts = GroundContacts.of(polygon, robot.geometry)
    assert contacts.count == 7
    assert set(contacts.wheels) == {5, 6}
    assert contacts.freedom.shape == (11, 5)
    np.testing.assert_allclose(contacts.balance @ contacts.freedom, 0.0, atol=1e-12)
    assert GroundContacts.of(polygon, robot.geometry, "stiff").freedom.shape == (11, 1)


@settings(max_examples=30, deadline=None)
@given(st.integers(4, 12), st.lists(st.floats(-30, 30), min_size=5, max_size=5))
def test_on_more_supports_the_loads_are_those_of_equally_stiff_ones(robot, vertices, values):
    """On n > 3 supports shared stiffly the split is the elastic one: it balances the wrench,
    its loads are affine in the supports' positions (a rigid body on equal springs), and the one
    free direction left, the wheels' lateral split, adds no wrench."""
    contacts = GroundContacts.of(SupportPolygon(regular_support_polygon(vertices)), robot.geometry, "stiff")
    wrench = np.array([values[0], values[1], 180.0, values[2] / 5, values[3] / 5, values[4] / 5])
    z = contacts.loads(wrench)
    np.testing.assert_allclose(contacts.balance @ z, wrench, atol=1e-9)
    n = contacts.count
    plane = np.column_stack([np.ones(n), contacts.points[:, :2]])
    coefficients, *_ = np.linalg.lstsq(plane, z[:n], rcond=None)
    np.testing.assert_allclose(plane @ coefficients, z[:n], atol=1e-9)
    np.testing.assert_allclose(contacts.balance @ contacts.freedom, 0.0, atol=1e-15)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-50, 50), min_size=7, max_size=7))
def test_the_balance_is_the_sum_of_the_point_forces(robot, forces):
    """E z against Σ p × F, the forces placed one by one with numpy's cross product."""
    contacts = GroundContacts.of(robot.polygon, robot.geometry)
    z = np.array(forces)
    n = contacts.count
    total_force, total_moment = np.zeros(3), np.zeros(3)
    for i, point in enumerate(contacts.points):
        force = np.array([0.0, 0.0, z[i]])
        for j, wheel in enumerate(contacts.wheels):
            if wheel == i:
                force[:2] = z[n + 2 * j:n + 2 * j + 2]
        total_force += force
        total_moment += np.cross(point, force)
    np.testing.assert_allclose(contacts.balance @ z, np.concatenate([total_force, total_moment]), atol=1e-12)


def _brute_force_violation(robot, wrench, limits, splits=4001):
    """The least, over a grid of lateral splits, of the largest violation of the floor and the
    friction octagons, with the loads and longitudinal forces solved by hand for three supports."""
    f, tau = wrench[:3], wrench[3:]
    (xr, yr, h), (xc, yc, _), (xl, yl, _) = robot.polygon.vertices  # right wheel, caster, left wheel
    # Σ N = f_z, Σ y N = τ_x + h f_y, Σ x N = h f_x − τ_y (the horizontal forces act at height h).
    loads = np.linalg.solve(np.array([[1.0, 1.0, 1.0], [yr, yc, yl], [xr, xc, xl]]),
                            [f[2], tau[0] + h * f[1], h * f[0] - tau[1]])
    d, b = robot.geometry.axle_offset, robot.geometry.half_track
    # τ_z = d (t_Ly + t_Ry) − b t_Lx + b t_Rx and t_Lx + t_Rx = f_x.
    difference = (d * f[1] - tau[2]) / b
    t_left_x, t_right_x = 0.5 * (f[0] + difference), 0.5 * (f[0] - difference)
    grip = limits.friction * np.cos(np.pi / FRICTION_CONE_FACES)
    angles = 2 * np.pi * np.arange(FRICTION_CONE_FACES) / FRICTION_CONE_FACES
    normals = np.column_stack([np.cos(angles), np.sin(angles)])
    best = np.inf
    for lateral in np.linspace(-abs(f[1]) - 100.0, abs(f[1]) + 100.0, splits):
        left, right = np.array([t_left_x, lateral]), np.array([t_right_x, f[1] - lateral])
        worst = max(np.max(limits.min_support_force - loads),
                    np.max(normals @ left) - grip * loads[2], np.max(normals @ right) - grip * loads[0])
        best = min(best, worst)
    return best, loads


@settings(max_examples=60, deadline=None)
@given(st.floats(-30, 30), st.floats(-30, 30), st.floats(100, 250), st.floats(-8, 8), st.floats(-8, 8),
       st.floats(-8, 8), st.floats(0.0, 10.0))
def test_traction_rows_agree_with_a_brute_force_split(robot, fx, fy, fz, tx, ty, tz, floor):
    wrench = np.array([fx, fy, fz, tx, ty, tz])
    limits = _limits(robot, floor=floor)
    contacts = GroundContacts.of(robot.polygon, robot.geometry)
    block, = GroundRows.of(contacts, limits).point_blocks(*_constant_point(wrench, 5))
    # One free variable, the lateral split: its rows a w ≤ b meet where the interval is not empty.
    a, b = block.auxiliary[:, 0], block.bound
    low = np.max((b / a)[a < 0], initial=-np.inf)
    high = np.min((b / a)[a > 0], initial=np.inf)
    violation, loads = _brute_force_violation(robot, wrench, limits)
    fixed = np.abs(a) < 1e-12
    feasible = low <= high and np.all(b[fixed] >= 0)
    np.testing.assert_allclose(contacts.loads(wrench)[:3], loads, atol=1e-9)
    if violation < -0.05:
        assert feasible
    elif violation > 0.05:
        assert not feasible


def test_the_octagon_lies_inside_the_friction_circle(robot):
    contacts = GroundContacts.of(robot.polygon, robot.geometry)
    C, _, d, _ = split_rows(contacts, _limits(robot))
    n, left = contacts.count, contacts.wheels[0]
    z = np.zeros(n + 4)
    z[left] = 10.0
    rows = C[n:n + FRICTION_CONE_FACES]  # the left wheel's faces
    for angle in np.linspace(0, 2 * np.pi, 721):
        direction = np.array([np.cos(angle), np.sin(angle)])
        # The largest force along `direction` the octagon admits is within μN, and at least μN cos(π/M).
        along = rows[:, n:n + 2] @ direction
        reach = np.min((-(rows @ z))[along > 0] / along[along > 0])
        assert FRICTION * 10.0 * np.cos(np.pi / FRICTION_CONE_FACES) - 1e-9 <= reach <= FRICTION * 10.0 + 1e-9


@pytest.mark.parametrize("seed", range(3))
def test_wheel_torque_is_the_plants_inverse_dynamics_with_the_ground_forces(robot, seed):
    """Start from rest (the linearisation is then exact) and apply a split z of the planned
    wrench as forces on the wheel and trunk bodies at their contacts: the plant's inverse
    dynamics needs no force on the free base any more, and at each wheel joint exactly
    τ_w + r t_x, the motor torque the rows bound."""
    rng = np.random.default_rng(seed)
    config = ControllerConfig()
    qp = StcQp(robot, config, 10.0)
    plant = robot.plant
    context = plant.CreateDefaultContext()
    q = np.concatenate([rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(-1.5, 1.5, 3)])
    command = rng.uniform(-0.05, 0.05, 5)
    lin = qp.linearisation(q, np.zeros(5))
    A, b = lin.points.matrices[START, :6], lin.points.offsets[START, :6]
    T, c = lin.points.matrices[START, 6:8], lin.points.offsets[START, 6:8]
    wrench = A @ command + b
    contacts = next(family for family in qp.recipe if isinstance(family, GroundForceRows)).contacts
    z = contacts.loads(wrench) + contacts.freedom @ rng.uniform(-5, 5, contacts.freedom.shape[1])
    np.testing.assert_allclose(contacts.balance @ z, wrench, atol=1e-9)
    robot.set_state(context, q, np.zeros(5))
    X_WT = robot.trunk_pose(q)
    n = contacts.count
    ground = np.zeros(plant.num_velocities())  # the generalized forces of the ground's: Σ J_pᵀ F
    for i, point_T in enumerate(contacts.points):
        force_T = np.array([0.0, 0.0, z[i]])
        body = robot.base_body
        for j, wheel in enumerate(contacts.wheels):
            if wheel == i:
                force_T[:2] = z[n + 2 * j:n + 2 * j + 2]
                body = robot.wheel_joints[j].child_body()
        X_WB = plant.EvalBodyPoseInWorld(context, body)
        jacobian = plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, body.body_frame(), X_WB.inverse() @ (X_WT @ point_T),
            plant.world_frame(), plant.world_frame())
        ground += jacobian.T @ (X_WT.rotation() @ force_T)
    vdot = robot.velocity_map(q) @ (command / config.period)
    generalized = (plant.CalcInverseDynamics(context, vdot, MultibodyForces(plant))
                   - plant.CalcGravityGeneralizedForces(context) - ground)
    start = robot.base_body.floating_velocities_start_in_v()
    np.testing.assert_allclose(generalized[start:start + 6], 0.0, atol=1e-8)
    wheel_motor = T @ command + c + robot.geometry.wheel_radius * z[[n, n + 2]]
    np.testing.assert_allclose(robot.joint_generalized_forces(generalized)[:WHEEL_COUNT], wheel_motor, atol=1e-9)


def _split_form(contacts, limits):
    """The split rows themselves, C (E⁺ F + Z w) + D τ_w ≤ d, with every load a variable."""
    C, D, d, families = split_rows(contacts, limits)
    on_wrench = C @ contacts.particular
    return GroundRows(on_wrench, d, on_wrench, C @ contacts.freedom, D, None, families, contacts.count)


def _largest_step(rows, start, step, wheel_forces, margins):
    """The largest s in [0, 100] for which start + s·step has a split meeting `rows` (an LP)."""
    matrices = np.concatenate([step, np.zeros(WHEEL_COUNT)])[np.newaxis, :, np.newaxis]
    offsets = np.concatenate([start, wheel_forces])[np.newaxis]
    block, = rows.point_blocks(matrices, offsets, tightenings=margins[np.newaxis])
    program = MathematicalProgram()
    x = program.NewContinuousVariables(1 + block.own_variables, "x")
    program.AddLinearCost(-x[0])
    program.AddBoundingBoxConstraint(0.0, 100.0, x[0])
    program.AddLinearConstraint(np.hstack([block.matrix, block.auxiliary]), np.full(block.count, -np.inf),
                                block.bound, x)
    result = ClarabelSolver().Solve(program)
    return float(result.GetSolution(x[0])) if result.is_success() else None


def _least_slack(rows, wrench, wheel_forces, margins):
    """The least σ (negative inside) by which every row must give way for `wrench` to have a
    split meeting `rows`: the measure the programs that may give way pay for (an LP)."""
    block, = rows.point_blocks(*_constant_point(wrench, 1, wheel_forces), tightenings=margins[np.newaxis])
    program = MathematicalProgram()
    x = program.NewContinuousVariables(block.own_variables + 1, "x")
    program.AddLinearCost(x[-1])
    program.AddLinearConstraint(np.hstack([block.auxiliary, -np.ones((block.count, 1))]),
                                np.full(block.count, -np.inf), block.bound, x)
    result = ClarabelSolver().Solve(program)
    assert result.is_success()
    return float(result.GetSolution(x[-1]))


def _ring_polygon(robot, rng, casters, wheels_on_hull):
    """A support polygon of `casters` random points on a ring, with the wheels' contacts among its
    vertices or inside it."""
    radius = 0.25 if not wheels_on_hull else rng.uniform(0.1, 0.16)
    angles = np.sort(rng.uniform(0.6, 2 * np.pi - 0.6, casters)) if wheels_on_hull else np.sort(
        rng.uniform(0, 2 * np.pi, casters))
    points = np.column_stack([-0.05 + radius * np.cos(angles), radius * np.sin(angles)])
    if wheels_on_hull:
        g = robot.geometry
        points = np.vstack([points, [[g.axle_offset, g.half_track], [g.axle_offset, -g.half_track]]])
    hull = clockwise_hull(points)
    return SupportPolygon(np.column_stack([hull, np.full(len(hull), -0.1)]))


@pytest.mark.parametrize("seed", range(12))
def test_eliminating_the_other_loads_keeps_the_wrenches_that_have_a_split(robot, seed):
    """On many supports shared freely the imposed rows leave 3 variables per point, not n − 2,
    and still admit exactly the wrenches the split rows do: along a random line from the robot's
    weight, the largest step either admits agrees to the LP's accuracy, with random floors, a
    torque limit and a random margin on every split row; and beyond it both need the same slack
    on every row to admit the wrench."""
    rng = np.random.default_rng(seed)
    polygon = _ring_polygon(robot, rng, int(rng.integers(8, 30)), wheels_on_hull=seed % 2 == 0)
    contacts = GroundContacts.of(polygon, robot.geometry)
    limits = _limits(robot, floor=rng.uniform(0.0, 4.0, contacts.count), efforts=(6.0, 5.0))
    rows = GroundRows.of(contacts, limits)
    assert contacts.freedom.shape[1] == contacts.count - 2 >= 6
    assert rows.on_split.shape[1] == 3 and rows.from_split is not None
    split = _split_form(contacts, limits)
    margins = rng.uniform(0.0, 1.0, split.split_bound.size)
    centre = polygon.chebyshev_centre()
    weight = 200.0
    start = np.array([0.0, 0.0, weight, weight * centre[1], -weight * centre[0], 0.0])
    for _ in range(5):
        step = rng.normal(size=6) * [20, 20, 20, 5, 5, 3]
        wheel_forces = rng.uniform(-1.0, 1.0, 2)
        reference = _largest_step(split, start, step, wheel_forces, margins)
        assert reference is not None and reference < 100.0
        assert _largest_step(rows, start, step, wheel_forces, margins) == pytest.approx(reference, rel=1e-6,
                                                                                          abs=1e-6)
        # Far along the line, where the rows must give way: as much slack on either.
        beyond = start + 2.0 * reference * step
        assert _least_slack(rows, beyond, wheel_forces, margins) == pytest.approx(
            _least_slack(split, beyond, wheel_forces, margins), rel=1e-6, abs=1e-6)


def test_few_supports_keep_the_split_rows(robot):
    """Three supports (the reference robot), TIAGo's six (four free directions, against the
    three elimination leaves), or loads shared stiffly: the split rows stay."""
    tiago = load_robot(load_scenario("tiago_reach"))
    cases = [(GroundContacts.of(robot.polygon, robot.geometry), 1),
             (GroundContacts.of(tiago.polygon, tiago.geometry), 4),
             (GroundContacts.of(SupportPolygon(regular_support_polygon(12)), robot.geometry, "stiff"), 1)]
    for contacts, free in cases:
        rows = GroundRows.of(contacts, _limits(robot))
        assert rows.from_split is None
        assert rows.on_split.shape[1] == contacts.freedom.shape[1] == free


@pytest.mark.parametrize("wheels_on_hull", [True, False])
def test_each_points_block_made_at_once_is_the_block_of_that_point(robot, wheels_on_hull):
    """`point_blocks` makes every point's rows in a few products over all points, with its own
    tightening (none, or one per split row) and the kept floors, on the reference robot's split
    rows and on a ring polygon's eliminated ones: each block is the imposed rows of its point's
    wrench and wheel forces (as by hand, point by point), on the command and on its own split,
    whose columns are the same array for every point and period."""
    rng = np.random.default_rng(int(wheels_on_hull))
    polygon = _ring_polygon(robot, rng, 12, wheels_on_hull)
    nv, count = 5, 5
    for contacts in (GroundContacts.of(robot.polygon, robot.geometry), GroundContacts.of(polygon, robot.geometry)):
        rows = GroundRows.of(contacts, _limits(robot, floor=2.0, efforts=(6.0, 5.0)))
        matrices = rng.normal(size=(count, 8, nv))
        offsets = np.concatenate([rng.normal(size=(count, 6)) * 50, rng.normal(size=(count, 2))], axis=1)
        floors = rng.uniform(0.0, 2.0, contacts.count)
        per_row = rng.uniform(0.0, 1.0, rows.split_bound.size)
        for tightenings in (None, np.array([0.0 * per_row, 0.3 + 0.0 * per_row, per_row, 0.0 * per_row,
                                            2.0 * per_row])):
            blocks = rows.point_blocks(matrices, offsets, GROUND_SLACK, tightenings, floors)
            assert len(blocks) == count
            split_bound = rows.split_bound.copy()
            split_bound[:contacts.count] = -floors
            for k, block in enumerate(blocks):
                A, T, b, c = matrices[k, :6], matrices[k, 6:], offsets[k, :6], offsets[k, 6:]
                margin = 0.0 if tightenings is None else tightenings[k]
                imposed = split_bound - margin if rows.from_split is None else rows.from_split @ (split_bound - margin)
                bound = imposed - rows.on_wrench @ b - rows.on_wheels @ c
                scale = max(1.0, float(np.max(np.abs(bound))))
                np.testing.assert_allclose(block.matrix, rows.on_wrench @ A + rows.on_wheels @ T, rtol=0,
                                           atol=1e-12 * scale)
                np.testing.assert_allclose(block.bound, bound, rtol=0, atol=1e-12 * scale)
                assert block.auxiliary is rows.on_split
                assert (block.families(), block.slack) == (rows.families, GROUND_SLACK)


def test_the_ground_family_holds_the_floor_at_rest_where_a_support_is_below_it(robot):
    """The ground's rows of a moving period: one block per point at GROUND_SLACK, each with its own
    split; with a support below the floor at rest a sixth, the floor itself at the brake's rest
    (the kept floors hold the others no lower than the load now); none of that for a stop, whose
    one block does not give way; and, with the floors not kept, the limits' own floor."""
    qp = StcQp(robot, ControllerConfig(min_support_force=30.0), 10.0)  # above the caster's load at rest
    ground = next(family for family in qp.recipe if isinstance(family, GroundForceRows))
    q = np.array([0.0, 0.0, 0.0, np.radians(60), np.radians(-30), np.radians(-100)])
    lin = qp.linearisation(q, np.zeros(5))
    loads = ground.contacts.loads(lin.static)[:ground.contacts.count]
    assert np.min(loads) < 30.0  # a support below the floor
    moving = ground.blocks(lin, Phase.MOVING)
    assert len(moving) == 6 and all(block.slack == GROUND_SLACK for block in moving)
    floors = [i for i, name in enumerate(moving[0].families()) if name == "support_floor"]
    at_rest = np.zeros(5)  # v = 0 from rest: each block's floor rows at v = 0 read −(floor − load at the split)
    kept = [block.bound[floors] for block in moving[:5]]
    rest_floor = moving[5].bound[floors]
    # The kept floors: the support below 30 N is held at its load now; the last block asks 30 N of every support.
    np.testing.assert_allclose(moving[4].matrix @ at_rest, moving[5].matrix @ at_rest)
    assert np.all(rest_floor <= kept[4] + 1e-9) and np.min(rest_floor - kept[4]) < -1.0
    stopping = ground.blocks(lin, Phase.STOPPING)
    assert len(stopping) == 1 and stopping[0].slack is None
    unkept = GroundForceRows(ground.contacts, ground.limits, keep_floors=False).blocks(lin, Phase.STOPPING)
    np.testing.assert_allclose(unkept[0].bound[floors] - stopping[0].bound[floors],
                               np.minimum(loads, 30.0) - 30.0, atol=1e-9)
