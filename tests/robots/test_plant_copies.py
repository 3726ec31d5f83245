"""Copies of the robot's dynamics in one plant: many inverse-dynamics calls in one."""

import warnings

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    MultibodyForces,
    PlanarJoint,
    QuaternionFloatingJoint,
    RevoluteJoint,
    SpatialInertia,
    WeldJoint,
)

from stc_drake.config.loading import load_scenario
from stc_drake.planning.linearising import Linearising
from stc_drake.robots.merged_plant import MergedPlant
from stc_drake.robots.model_files import load_robot
from stc_drake.robots.plant_copies import PlantCopies

TOLERANCE = 1e-12  # of each term's largest entry: a merged plant sums TIAGo's terms in another order


def _robot(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # TIAGo's URDF's own warnings, tested in test_tiago
        return load_robot(load_scenario(name))


@pytest.fixture(scope="module")
def robots():
    """The reference robot, TIAGo with its torso and held head, and TIAGo carrying a payload."""
    return [_robot("paper_sim2"), _robot("tiago_reach"), _robot("tiago_fast_reach_payload")]


def _agree(expected, got):
    np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE * max(1.0, float(np.max(np.abs(expected)))))


def test_each_copy_at_its_own_velocity_and_acceleration_is_the_robot(robots):
    """On random states, copy c's generalized forces at its own velocities and accelerations are
    the plant's inverse dynamics at those, every copy at the same configuration: 2 nv copies
    of the plant (the reference robot, nothing welded) or of the merged plant (TIAGo)."""
    rng = np.random.default_rng(1)
    for robot in robots:
        plant, copies = robot.plant, robot.copies
        assert copies.count == 2 * robot.reduced_velocity_count
        source = plant if robot.merged is None else robot.merged.plant
        assert copies.plant.num_bodies() == 1 + copies.count * (source.num_bodies() - 1)
        context, copies_context = plant.CreateDefaultContext(), copies.plant.CreateDefaultContext()
        nv = plant.num_velocities()
        for _ in range(5):
            q = np.concatenate([rng.uniform(-1, 1, 2), [rng.uniform(-np.pi, np.pi)],
                                rng.uniform(-0.5, 0.5, robot.arm_joint_count)])
            positions = robot.plant_positions(q, rng.uniform(-3, 3, 2))
            velocities, accelerations = rng.normal(size=(copies.count, nv)), rng.normal(size=(copies.count, nv))
            copies.set_state(copies_context, positions, velocities)
            forces = copies.inverse_dynamics(copies_context, accelerations, MultibodyForces(copies.plant))
            for number in range(copies.count):
                plant.SetPositionsAndVelocities(context, np.concatenate([positions, velocities[number]]))
                _agree(plant.CalcInverseDynamics(context, accelerations[number], MultibodyForces(plant)),
                       forces[number])


def _central_difference(robot, q, previous):
    """The velocity products' rate written out: column k is half the difference of the inverse
    dynamics at v = K q̇_v ± K e_k, each with the K̇ q̇_v of q̇_v ± e_k as the acceleration, one
    call at a time on the plant the copies copy (the merged plant for TIAGo), in the plant's
    order."""
    source = robot.plant if robot.merged is None else robot.merged.plant
    order = np.arange(robot.plant.num_velocities()) if robot.merged is None else robot.merged.velocities
    positions = robot.plant_positions(q)
    if robot.merged is not None:
        positions = positions[robot.merged.positions]
    context, forces = source.CreateDefaultContext(), MultibodyForces(source)
    source.SetPositions(context, positions)
    K = robot.velocity_map(q)
    rate = np.empty((robot.plant.num_velocities(), robot.reduced_velocity_count))
    for k, step in enumerate(np.eye(robot.reduced_velocity_count)):
        ends = []
        for command, velocity in ((previous + step, K @ previous + K[:, k]), (previous - step, K @ previous - K[:, k])):
            source.SetVelocities(context, velocity[order])
            ends.append(source.CalcInverseDynamics(context, robot.velocity_map_bias(q, command)[order], forces))
        rate[order, k] = 0.5 * (ends[0] - ends[1])
    return rate


def test_the_products_rate_in_one_call_is_the_central_difference_call_by_call(robots):
    """The linearisation's products' rate on the copies is the central difference written out
    call by call on the plant they copy, to the last bit (each copy does the same arithmetic);
    and the linearisation's own call-by-call route on the plant gives it to TOLERANCE. The
    plant's context keeps its state."""
    rng = np.random.default_rng(2)
    for robot in robots:
        linearising = Linearising(robot, 0.02, 1.0)
        context = robot.plant.CreateDefaultContext()
        copies_context = robot.copies.plant.CreateDefaultContext()
        for _ in range(5):
            q = np.concatenate([rng.uniform(-1, 1, 2), [rng.uniform(-np.pi, np.pi)],
                                rng.uniform(-0.5, 0.5, robot.arm_joint_count)])
            previous = rng.uniform(-2, 2, robot.reduced_velocity_count)
            in_one = linearising(context, q, previous, copies_context=copies_context)
            state = robot.plant.GetPositionsAndVelocities(context)
            on_the_plant = linearising(context, q, previous)
            np.testing.assert_array_equal(robot.plant.GetPositionsAndVelocities(context), state)
            np.testing.assert_array_equal(in_one.products_rate,
                                          robot.trunk_wrench_matrix(q, _central_difference(robot, q, previous)))
            _agree(on_the_plant.products_rate, in_one.products_rate)
            _agree(on_the_plant.joint_products_rate, in_one.joint_products_rate)
            assert np.abs(in_one.products_rate).max() > 1e-3  # the velocity products do change with q̇_v


def test_a_copies_context_for_a_robot_without_copies_is_refused(robots):
    """A robot with a joint the copies cannot copy has none, and a copies context given for it
    is refused by name."""
    robot = _robot("paper_sim2")
    robot.__dict__["copies"] = None  # as a robot with, say, a planar joint has
    with pytest.raises(ValueError, match="copies_context: this robot has no plant copies"):
        Linearising(robot, 0.02, 1.0)(robot.plant.CreateDefaultContext(), np.zeros(robot.configuration_size),
                                 np.zeros(robot.reduced_velocity_count),
                                 copies_context=robots[0].copies.plant.CreateDefaultContext())


def test_copies_of_another_robot_are_refused_by_the_term_and_copy(robots):
    """Copies of TIAGo's merged plant without its payload are not TIAGo with it: the build check
    names the copy, the term and both values."""
    reach, payload = robots[1], robots[2]
    merged = reach.merged
    with pytest.raises(RuntimeError, match=r"copy 0 of the robot's plant does not give the plant's mass matrix: "
                                           r"at \(\d+, \d+\) the plant's is"):
        PlantCopies.of(payload.plant, 2, merged.plant, merged.positions, merged.velocities)


def test_a_count_that_is_not_a_positive_whole_number_is_refused(robots):
    for count in (0, -2, 2.5):
        with pytest.raises(ValueError, match=r"count: a positive whole number of copies"):
            PlantCopies.of(robots[0].plant, count)


def test_a_plant_with_a_joint_they_cannot_copy_has_no_copies():
    """A planar joint is none of COPIED_JOINTS: no copies, and the linearisation keeps its
    call-by-call route."""
    plant = MultibodyPlant(time_step=0.0)
    body = plant.AddRigidBody("body", SpatialInertia.SolidSphereWithMass(1.0, 0.1))
    plant.AddJoint(PlanarJoint("planar", plant.world_frame(), body.body_frame()))
    plant.Finalize()
    assert PlantCopies.of(plant, 2) is None


def _two_arms_on_one_frame(weld_a_link=False):
    """A floating body with two revolute links, both joints on the body's own frame (as a
    URDF's joints at the parent's origin are); optionally a link welded to the first arm."""
    plant = MultibodyPlant(time_step=0.0)
    base = plant.AddRigidBody("base", SpatialInertia.SolidSphereWithMass(2.0, 0.2))
    plant.AddJoint(QuaternionFloatingJoint("float", plant.world_frame(), base.body_frame()))
    for name, axis in (("left", [0.0, 1.0, 0.0]), ("right", [1.0, 0.0, 0.0])):
        link = plant.AddRigidBody(name, SpatialInertia.SolidBoxWithMass(0.5, 0.3, 0.05, 0.05))
        plant.AddJoint(RevoluteJoint(name, base.body_frame(), link.body_frame(), axis))
    if weld_a_link:
        tip = plant.AddRigidBody("tip", SpatialInertia.SolidSphereWithMass(0.3, 0.05))
        plant.AddJoint(WeldJoint("tip", plant.GetBodyByName("left").body_frame(), tip.body_frame(),
                                 RigidTransform([0.2, 0.0, 0.0])))
    plant.Finalize()
    return plant


def test_joints_that_share_a_frame_are_copied_and_merged():
    """Two joints on one frame of their parent: each copy (and the merged plant) gets that frame
    once, and its dynamics are the plant's."""
    plant = _two_arms_on_one_frame()
    copies = PlantCopies.of(plant, 3)
    assert copies.plant.num_velocities() == 3 * plant.num_velocities()
    welded = _two_arms_on_one_frame(weld_a_link=True)
    merged = MergedPlant.of(welded)
    assert merged.plant.num_bodies() == welded.num_bodies() - 1
    assert PlantCopies.of(welded, 2, merged.plant, merged.positions, merged.velocities).count == 2
