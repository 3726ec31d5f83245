"""A planner's rows as a recipe of families: a variant is another list, with no edit of StcQp."""

import copy

import numpy as np
import pytest

from stc_drake import ControllerConfig, Phase, RowBlock, RowFamily, StcQp, StcQpController, stc_recipe
from stc_drake.planning.qp import CONSTRAINT_TOLERANCE
from stc_drake.planning.rows.ground import GroundForceRows
from stc_drake.planning.rows.joint_torques import JointTorqueRows
from stc_drake.planning.rows.obstacles import ObstacleRows
from stc_drake.planning.rows.rest import REST_CENTRE_OF_MASS, RestRows
from stc_drake.planning.rows.static import STATIC_CENTRE_OF_MASS, StaticRows
from stc_drake.planning.rows.zmp import ZmpRows
from stc_drake.planning.solvers import Program, SolverCascade
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.planning.workspace import MAIN

Q = np.array([0.0, 0.0, 0.3, np.radians(60), np.radians(-30), np.radians(-100)])
PREVIOUS = np.array([0.4, 0.2, 0.1, -0.05, 0.02])


def _moving(robot, **config):
    """An StcQp of the reference robot and a Linearisation of it moving (PREVIOUS)."""
    qp = StcQp(robot, ControllerConfig(**config), 10.0)
    return qp, qp.linearisation(Q, PREVIOUS)


def test_the_default_recipe_follows_the_configuration(robot):
    kinds = [type(family) for family in stc_recipe(robot, ControllerConfig(), StcQp(robot, ControllerConfig(),
                                                                                    10.0).uncertainty)]
    assert kinds == [ZmpRows, RestRows, GroundForceRows, JointTorqueRows, ObstacleRows]
    without_stc = StcQp(robot, ControllerConfig(enforce_stc=False), 10.0)
    assert [type(family) for family in without_stc.recipe] == [JointTorqueRows, ObstacleRows]
    assert without_stc.binding_families == ("joint_torque", "obstacle", "joint_limits")
    no_torques = StcQp(robot, ControllerConfig(enforce_torque_limits=False), 10.0)
    assert JointTorqueRows not in [type(family) for family in no_torques.recipe]


def test_a_recipe_without_a_family_has_none_of_its_rows_and_the_others_unchanged(robot):
    """The default planner and one without the brake's rest rows, at the same period: the
    variant's rows are the default's without the rest block, number for number, and its binding
    names lack the family's; its command meets every row it has."""
    default, lin = _moving(robot)
    variant = StcQp(robot, default.config, 10.0, [f for f in default.recipe if not isinstance(f, RestRows)])
    assert REST_CENTRE_OF_MASS in default.binding_families and REST_CENTRE_OF_MASS not in variant.binding_families
    for phase in (Phase.STOPPING, Phase.MOVING):
        kept = [block for block in default.blocks(lin, phase) if block.family != REST_CENTRE_OF_MASS]
        blocks = variant.blocks(lin, phase)
        assert len(blocks) == len(kept)
        for ours, theirs in zip(blocks, kept):
            np.testing.assert_array_equal(ours.matrix, theirs.matrix)
            np.testing.assert_array_equal(ours.bound, theirs.bound)
            assert ours.families() == theirs.families()
    rest_rows = sum(block.count for block in default.blocks(lin, Phase.MOVING) if block.family == REST_CENTRE_OF_MASS)
    assert rest_rows == robot.polygon.vertex_count
    workspace, at_rest = variant.new_workspace(), np.zeros(5)
    result = variant.solve(1.0, Q, at_rest, robot.end_effector_position_at(Q), np.array([0.01, 0.0, 0.005]),
                           workspace=workspace)
    assert result.status == ControllerStatus.OK
    assert workspace.last[MAIN].qp.row_count == sum(block.count for block in variant.blocks(result.linearisation,
                                                                                             Phase.MOVING))
    # Every row it has, the ground's with their split, holds: the reference path's optimum of the
    # same program is this command, and meets them all.
    program = copy.deepcopy(workspace.last[MAIN].qp)
    reference = SolverCascade("osqp").reference(Program(program), np.zeros(program.size))
    assert reference is not None and program.met_by(reference)
    np.testing.assert_allclose(reference[:5], result.command, atol=1e-6)


class WheelSpeedCap(RowFamily):
    """A family of one's own: the left wheel no faster than `cap` (rad/s), while moving."""

    name = "left_wheel_cap"
    binding_names = ("left_wheel_cap",)

    def __init__(self, cap):
        self.cap = cap

    def blocks(self, linearisation, phase):
        if phase is Phase.STOPPING:
            return []
        row = np.zeros((1, linearisation.previous.size))
        row[0, 0] = 1.0
        return [RowBlock(row, np.array([self.cap]), family=self.name)]


@pytest.mark.parametrize("cap", [0.3, 0.45])
def test_a_family_of_ones_own_joins_the_recipe_and_binds(robot, cap):
    """A recipe with one more family, through the controller as a user would build it: its rows
    hold, its name is counted, and it binds where the task asks the wheel for more."""
    qp = StcQp(robot, ControllerConfig(), 10.0)
    controller = StcQpController(robot, ControllerConfig(), 10.0, recipe=[*qp.recipe, WheelSpeedCap(cap)])
    assert controller.qp.binding_families[-2:] == ("left_wheel_cap", "joint_limits")
    context = controller.CreateDefaultContext()
    here = qp.linearisation(Q, PREVIOUS).end_effector
    controller.get_configuration_input_port().FixValue(context, Q)
    controller.get_end_effector_desired_position_input_port().FixValue(context, here)
    controller.get_end_effector_desired_velocity_input_port().FixValue(context, [0.05, 0.0, 0.0])
    controller.set_previous_command(context, PREVIOUS)
    update = controller.EvalUniquePeriodicDiscreteUpdate(context)
    command = controller.update_of(update).command
    assert command[0] <= cap + CONSTRAINT_TOLERANCE
    context.get_mutable_discrete_state().SetFrom(update)
    counts = controller.get_periods_by_binding_output_port().Eval(context)
    free = StcQp(robot, ControllerConfig(), 10.0).solve(0.0, Q, PREVIOUS, here, np.array([0.05, 0.0, 0.0]))
    assert free.command[0] > cap  # without the cap the wheel would go faster: the cap binds
    assert counts[controller.qp.binding_families.index("left_wheel_cap")] == 1.0


def _ends_of(q, command, period):
    """q after `command` (rad/s) for one period: the arm joints moved by q̇_m Δt (the base's pose
    leaves the centre of mass in the trunk frame where it is)."""
    moved = np.array(q, dtype=float)
    moved[3:] += command[2:] * period
    return moved


@pytest.mark.parametrize("vertices, period", [(3, 0.02), (3, 0.005), (6, 0.05), (8, 0.005)])
def test_the_static_planner_keeps_the_centre_of_mass_inside_at_the_period_end(robot, vertices, period, tmp_path):
    """The static rows at a command equal W (δ − d_i), d_i the centre of mass's distance inside
    edge i at the period's end, as the plant gives it at q + vΔt, within the linearisation's
    second order in vΔt: on the reference triangle and on the caster robots' hexagon and octagon,
    at periods of 5 to 50 ms."""
    if vertices != 3:
        from stc_drake.robots.model_files import load_robot
        from stc_drake.tools.benchmark_scenarios import caster_robot
        robot = load_robot(caster_robot(tmp_path, vertices))
    assert robot.polygon.vertex_count == vertices
    qp = StcQp(robot, ControllerConfig(planner="static", period=period), 10.0)
    assert [type(family) for family in qp.recipe][:2] == [StaticRows, GroundForceRows]
    assert STATIC_CENTRE_OF_MASS in qp.binding_families and "zmp" not in qp.binding_families
    lin = qp.linearisation(Q, PREVIOUS)
    (block,) = qp.recipe[0].blocks(lin, Phase.MOVING)
    assert qp.recipe[0].blocks(lin, Phase.STOPPING) == []  # a stop only brakes
    context = robot.plant.CreateDefaultContext()
    delta, weight = qp.config.zmp_margin, lin.weight
    for command in (PREVIOUS, np.array([1.0, -0.5, 0.8, -0.6, 0.9])):
        end = _ends_of(Q, command, qp.config.period)
        robot.set_state(context, end, np.zeros(5))
        centre = robot.centre_of_mass_in_trunk(context, end)
        expected = weight * (delta - robot.polygon.edge_distances(centre[:2]))
        travel = np.linalg.norm(command[2:] * qp.config.period)  # rad
        np.testing.assert_allclose(block.matrix @ command - block.bound, expected, atol=weight * travel ** 2)


def test_the_one_step_planner_holds_the_zmp_at_the_period_end_alone(robot):
    """one_step: the paper's STC, the viable planner's ZMP rows at the period's end (the same
    numbers, without the room kept from the previous command), no rest rows, the same stop."""
    viable, lin = _moving(robot)
    one_step = StcQp(robot, ControllerConfig(planner="one_step"), 10.0)
    assert [type(family) for family in one_step.recipe][:2] == [ZmpRows, GroundForceRows]
    (ours,) = one_step.recipe[0].blocks(lin, Phase.MOVING)
    (theirs,) = ZmpRows(robot.polygon, viable.config.zmp_margin, keep_room=False).blocks(lin, Phase.MOVING)
    n = robot.polygon.vertex_count
    np.testing.assert_array_equal(ours.matrix, theirs.matrix[n:2 * n])  # END is the second point
    np.testing.assert_array_equal(ours.bound, theirs.bound[n:2 * n])
    for a, b in zip(one_step.blocks(lin, Phase.STOPPING), viable.blocks(lin, Phase.STOPPING)):
        np.testing.assert_array_equal(a.matrix, b.matrix)


def test_the_none_planner_has_no_stability_rows_and_no_variance_term(robot):
    none = StcQp(robot, ControllerConfig(planner="none"), 10.0)
    assert [type(family) for family in none.recipe] == [JointTorqueRows, ObstacleRows]
    assert none.stability_weight(5.0) == 0.0 and StcQp(robot, ControllerConfig(), 10.0).stability_weight(5.0) > 0
    lin = none.linearisation(Q, PREVIOUS)
    hessian, _ = none.nominal_cost(lin, none.stability_weight(5.0))
    np.testing.assert_allclose(hessian, 2.0 * lin.mass_matrix)  # the kinetic energy alone


@pytest.mark.parametrize("planner", ["bogus", "viable ", "module:", ":function", "a.b:c d"])
def test_an_unknown_planner_is_named(planner):
    from stc_drake.config.checks import check_controller_config
    with pytest.raises(ValueError, match="controller.planner must be one of viable, one_step, static, none"):
        check_controller_config(ControllerConfig(planner=planner), 5)
    check_controller_config(ControllerConfig(planner="my_package.planners:add_planner"), 5)
    from stc_drake.config.planner import PLANNER_NAMES
    from stc_drake.planning.recipe import PLANNERS
    assert tuple(PLANNERS) == PLANNER_NAMES  # the names the checks take are the recipes there are
