"""Pushes on contact physics: the pivot's energy against the contact plant, the tilt the IMU
measures, the recovery, and a push declared by its impulse."""

import json
import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialVelocity
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.systems.analysis import Simulator

from stc_drake.config.loading import load_scenario
from stc_drake.planning.pivot import pivot_terms, rise_energy
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.planning.tilt import tilt_rotation
from stc_drake.robots.model_files import load_robot
from stc_drake.simulation.contact import SETTLING_TIME
from stc_drake.simulation.contact_robot import held_robot
from stc_drake.simulation.imu import TrunkImu
from stc_drake.simulation.run import simulate

pytestmark = pytest.mark.slow

FRONT_EDGE = 2  # the reference polygon's edge from the left wheel to the right: falling forward
FALL_TIME = 1.5  # s: long enough for a pivot to come back or to go over


def pivoting_robot(arm_deg, energy_share):
    """The held contact robot, settled at arm pose `arm_deg` (degrees), set turning about its front
    edge with `energy_share` of the energy that rises over it, then left alone for FALL_TIME: (its
    largest tilt (rad), its tilt at the end (rad))."""
    scenario = load_scenario("paper_sim2", overrides=['simulation.mode="contact"', f"initial_arm_deg={arm_deg}"])
    model = load_robot(scenario)
    diagram, context, robot = held_robot(scenario, model)
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(SETTLING_TIME)
    plant = robot.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    q = robot.configuration_from_plant(plant.GetPositions(plant_context))
    model_context = model.plant.CreateDefaultContext()
    model.plant.SetPositions(model_context, model.plant_positions(q))
    trunk = model.trunk_pose(q)
    terms = pivot_terms(model.plant, model_context, model.polygon, trunk, model.end_effector_position(model_context))
    weight = -model.plant.CalcTotalMass(model_context) * model.plant.gravity_field().gravity_vector()[2]
    start = trunk @ model.polygon.vertices[FRONT_EDGE]
    axis = -(trunk.rotation().matrix() @ model.polygon.unit_edges[FRONT_EDGE])  # tipping over it
    centre = model.plant.CalcCenterOfMassPositionInWorld(model_context)
    across = np.cross(axis, [0.0, 0.0, 1.0])  # the horizontal from the edge inwards
    distance = float((centre - start) @ across)
    energy = energy_share * rise_energy(weight, distance, terms.height)
    rate = math.sqrt(2.0 * energy / terms.inertias[FRONT_EDGE])
    body = plant.GetBodyByName(scenario.robot.base_body)
    pose = plant.EvalBodyPoseInWorld(plant_context, body)
    velocity = rate * axis
    plant.SetFreeBodySpatialVelocity(body, SpatialVelocity(velocity, np.cross(velocity, pose.translation() - start)),
                                     plant_context)
    tilts = []
    for t in np.arange(SETTLING_TIME, SETTLING_TIME + FALL_TIME, 0.01):
        simulator.AdvanceTo(t)
        tilts.append(robot.trunk_tilt_from_plant(plant.GetPositions(plant_context)))
    return max(tilts), tilts[-1], distance


@pytest.mark.parametrize("arm_deg", [[0.0, 30.0, 20.0], [0.0, 50.0, -20.0]])
def test_the_contact_plants_pivot_rises_over_the_edge_exactly_when_the_hand_computed_energy_says(arm_deg):
    """Set turning about its front edge with 80 % of W (√(d² + h²) − h) in ½ I_e ω² (I_e, d and h of
    the planner's model), the contact robot rises and falls back to stand; with 125 %, it goes over.
    The contact's compliance, the held joints' give and the wheels' roll are what the 20 % covers."""
    highest, last, distance = pivoting_robot(arm_deg, 0.8)
    over = math.atan2(distance, 0.3)
    assert math.radians(2.0) < highest < over and last < math.radians(1.0), (highest, last, over)
    highest, last, _ = pivoting_robot(arm_deg, 1.25)
    assert last > math.radians(45.0), last


def test_the_imu_reads_the_trunks_roll_pitch_and_body_rates_and_its_noise_has_the_declared_spread():
    """A plant state of roll 3°, pitch −2°, yaw 40° turning at ω (world) reads (φ, ϑ, R_WTᵀ ω), and
    the noise over 4000 periods has the declared deviations (their estimate's spread is ~1 %)."""
    scenario = load_scenario("paper_sim2", overrides=['simulation.mode="contact"'])
    model = load_robot(scenario)
    _, _, robot = held_robot(scenario, model)
    plant = robot.plant
    context = plant.CreateDefaultContext()
    rotation = RotationMatrix(RollPitchYaw(math.radians(3.0), math.radians(-2.0), math.radians(40.0)))
    body = plant.GetBodyByName(scenario.robot.base_body)
    plant.SetFreeBodyPose(context, body, RigidTransform(rotation, [0.2, 0.1, 0.1]))
    omega = np.array([0.3, -0.2, 0.5])
    plant.SetFreeBodySpatialVelocity(body, SpatialVelocity(omega, np.zeros(3)), context)
    imu = TrunkImu(robot, math.radians(0.1), math.radians(0.5), 0.02, seed=3)
    reading = imu.true_tilt(np.concatenate([plant.GetPositions(context), plant.GetVelocities(context)]))
    np.testing.assert_allclose(reading[:2], np.radians([3.0, -2.0]), atol=1e-12)
    np.testing.assert_allclose(reading[2:], (rotation.matrix().T @ omega)[:2], atol=1e-12)
    noise = np.array([imu.noise(k) for k in range(4000)])
    np.testing.assert_allclose(noise.std(axis=0), np.radians([0.1, 0.1, 0.5, 0.5]), rtol=0.04)
    assert np.all(imu.noise(7) == imu.noise(7)) and not np.allclose(imu.noise(7), imu.noise(8))
    assert not TrunkImu(robot).noise(5).any()
