"""The robot's plant with its welded bodies merged: the same dynamics in fewer bodies."""

import warnings

import numpy as np
import pytest
from pydrake.multibody.tree import MultibodyForces

from stc_drake.config.loading import load_scenario
from stc_drake.robots.merged_plant import MergedPlant, check_merged_plant
from stc_drake.robots.model_files import load_robot

TOLERANCE = 1e-12  # of each term's largest entry: the two plants sum the same terms in another order


def _tiago(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the URDF's own warnings, tested in test_tiago
        return load_robot(load_scenario(name))


@pytest.fixture(scope="module")
def tiagos():
    """TIAGo with its torso and held head (tiago_reach), and carrying a payload."""
    return [_tiago("tiago_reach"), _tiago("tiago_fast_reach_payload")]


def _random_configuration(robot, rng):
    """q of a random base pose and arm joints within ±0.5 (rad, m) of zero."""
    return np.concatenate([rng.uniform(-1.0, 1.0, 2), [rng.uniform(-np.pi, np.pi)],
                           rng.uniform(-0.5, 0.5, robot.arm_joint_count)])


def _random_state(robot, rng):
    """Plant positions of a random configuration, and random velocities and accelerations."""
    nv = robot.plant.num_velocities()
    return robot.plant_positions(_random_configuration(robot, rng)), rng.normal(size=nv), rng.normal(size=nv)


def _agree(expected, got):
    np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE * max(1.0, float(np.max(np.abs(expected)))))


def test_tiagos_welded_bodies_merge_into_twelve_with_the_same_dynamics(tiagos):
    """TIAGo's 39 bodies (40 with the payload), 27 welded, merge into the 11 that move and the
    world; on random states the merged plant's mass matrix, inverse dynamics (velocity
    products and inertia) and gravity forces are the plant's."""
    rng = np.random.default_rng(0)
    for robot in tiagos:
        merged = robot.merged
        assert robot.plant.num_bodies() in (39, 40) and merged.plant.num_bodies() == 12
        context, merged_context = robot.plant.CreateDefaultContext(), merged.plant.CreateDefaultContext()
        forces, merged_forces = MultibodyForces(robot.plant), MultibodyForces(merged.plant)
        for _ in range(10):
            positions, velocities, accelerations = _random_state(robot, rng)
            robot.plant.SetPositionsAndVelocities(context, np.concatenate([positions, velocities]))
            merged.set_state(merged_context, positions, velocities)
            mass_matrix = robot.plant.CalcMassMatrix(context)
            merged_mass = merged.plant.CalcMassMatrix(merged_context)
            _agree(mass_matrix[np.ix_(merged.velocities, merged.velocities)], merged_mass)
            _agree(robot.plant.CalcInverseDynamics(context, accelerations, forces), merged.generalized_forces(
                merged.plant.CalcInverseDynamics(merged_context, accelerations[merged.velocities], merged_forces)))
            _agree(robot.plant.CalcGravityGeneralizedForces(context),
                   merged.generalized_forces(merged.plant.CalcGravityGeneralizedForces(merged_context)))


def test_a_plant_with_nothing_welded_has_no_merged_plant(robot):
    """The reference robot's 7 bodies all move: it has no merged plant."""
    assert robot.plant.num_bodies() == 7 and robot.merged is None


def test_a_merged_plant_of_another_robot_is_refused(tiagos):
    """The payload's 1 kg at the end effector is missing from the merged plant of TIAGo without
    it: the check names the term and both values."""
    plain, carrying = tiagos
    with pytest.raises(RuntimeError, match=r"welded bodies merged does not give the plant's mass matrix: at "
                                           r"\(\d+, \d+\) the plant's is [-0-9.e]+ and the route's [-0-9.e]+; "
                                           r"the plant's is \[\[.*, the route's \[\["):
        check_merged_plant(carrying.plant, plain.merged)
    check_merged_plant(carrying.plant, MergedPlant.of(carrying.plant))
