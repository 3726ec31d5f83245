"""Pushes on contact physics: the pivot's energy against the contact plant, the tilt the IMU
measures, the recovery, and a push declared by its impulse."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.analysis import Simulator

from stc_drake.config.loading import load_scenario
from stc_drake.planning.pivot import pivot_terms, rise_energy
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.planning.tilt import LIFTED_HEIGHT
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
    largest tilt, its tilt at the end, the largest tilt that energy reaches by hand, the tilt α at
    which the centre of mass stands over the edge) (rad)."""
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
    across = np.cross([0.0, 0.0, 1.0], axis)  # the horizontal from the edge inwards
    distance = float((centre - start) @ across)
    energy = energy_share * rise_energy(weight, distance, terms.height)
    rate = math.sqrt(2.0 * energy / terms.inertias[FRONT_EDGE])
    body = plant.GetBodyByName(scenario.robot.base_body)
    pose = plant.EvalBodyPoseInWorld(plant_context, body)
    velocity = rate * axis
    plant.SetFreeBodySpatialVelocity(plant_context, body,
                                     SpatialVelocity(velocity, np.cross(velocity, pose.translation() - start)))
    tilts = []
    for t in np.arange(SETTLING_TIME, SETTLING_TIME + FALL_TIME, 0.01):
        simulator.AdvanceTo(t)
        tilts.append(robot.trunk_tilt_from_plant(plant.GetPositions(plant_context)))
    # The tilt at which the pivot's energy is all potential: W r (cos(α − θ) − cos α) = E.
    radius, over = math.hypot(distance, terms.height), math.atan2(distance, terms.height)
    highest = over - math.acos(min(1.0, math.cos(over) + energy / (weight * radius)))
    return max(tilts), tilts[-1], highest, over


@pytest.mark.parametrize("arm_deg", [[0.0, 30.0, 20.0], [0.0, 50.0, -20.0]])
def test_the_contact_plants_pivot_rises_over_the_edge_exactly_when_the_hand_computed_energy_says(arm_deg):
    """Set turning about its front edge with 80 % of W (√(d² + h²) − h) in ½ I_e ω² (I_e, d and h of
    the planner's model), the contact robot rises to the tilt that energy reaches, within 15 %, and
    falls back to stand; with 125 %, it rises past α, the centre of mass over the edge (beyond, the
    trunk's front leans on the ground). The contact's compliance, the held joints' give and the
    wheels' roll are what the margins cover."""
    highest, last, expected, over = pivoting_robot(arm_deg, 0.8)
    assert highest == pytest.approx(expected, rel=0.15) and last < math.radians(1.0), (highest, last, expected)
    highest, _, _, over = pivoting_robot(arm_deg, 1.25)
    assert highest > over, (highest, over)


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
    plant.SetFreeBodySpatialVelocity(context, body, SpatialVelocity(omega, np.zeros(3)))
    imu = TrunkImu(robot, math.radians(0.1), math.radians(0.5), 0.02, seed=3)
    reading = imu.true_tilt(np.concatenate([plant.GetPositions(context), plant.GetVelocities(context)]))
    np.testing.assert_allclose(reading[:2], np.radians([3.0, -2.0]), atol=1e-12)
    np.testing.assert_allclose(reading[2:], (rotation.matrix().T @ omega)[:2], atol=1e-12)
    noise = np.array([imu.noise(k) for k in range(4000)])
    np.testing.assert_allclose(noise.std(axis=0), np.radians([0.1, 0.1, 0.5, 0.5]), rtol=0.04)
    assert np.all(imu.noise(7) == imu.noise(7)) and not np.allclose(imu.noise(7), imu.noise(8))
    assert not TrunkImu(robot).noise(5).any()


def pushed(name, arm_deg, force, direction_deg, duration, *overrides, at=0.5, path=()):
    """A contact run of bundled scenario `name` from `arm_deg`, pushed at the hand at `at` s by `force`
    N for `duration` s towards world heading `direction_deg`; without `path` overrides the robot
    is asked to hold still for 1 s, then 2 s more."""
    heading = math.radians(direction_deg)
    push = [force * math.cos(heading), force * math.sin(heading), 0.0]
    still = ["path.displacement=[0.0, 0.0, 0.0]", "path.lift=0.0", "path.duration=1.0", "simulation.hold=2.0"]
    return simulate(load_scenario(name, overrides=[
        'simulation.mode="contact"', f"initial_arm_deg={arm_deg}", f"simulation.faults.push.force={push}",
        f"simulation.faults.push.duration={duration}", f"simulation.faults.push.time={at}",
        *(path or still), *overrides]))


def test_a_push_of_the_declared_force_and_duration_in_any_direction_leaves_the_robot_standing():
    """carry_payload held where it has each edge's room for 20 N for 0.3 s (the room the declared
    impulse asks, `pivot.push_room`): pushed by just that from eight headings, the robot stays on
    its supports, the recovery off; twice as long a push from the heading that lifts it most does
    take it over. The bound is for the worst direction; a horizontal push has the hand's height
    for its lever, no more."""
    declared = ('controller.uncertainty.push={"force": 20.0, "duration": 0.3}', "controller.recovery.enabled=false")
    tilts = {heading: pushed("carry_payload", [0.0, 0.0, -90.0], 20.0, heading, 0.3, *declared)
             for heading in range(0, 360, 45)}
    assert not any(result.tipped for result in tilts.values())
    worst = max(tilts, key=lambda heading: np.max(tilts[heading].tilt))
    assert np.max(tilts[worst].tilt[-20:]) < math.radians(0.5)
    assert pushed("carry_payload", [0.0, 0.0, -90.0], 20.0, worst, 0.6, *declared).tipped


def test_a_pushed_robot_off_its_supports_recovers_then_resumes_its_path():
    """Simulation 2 from a raised arm, pushed by 20 N for 0.3 s at 3 s: off a support, the planner
    says TILTED with the recovery off, and RECOVERING with it on, from within 0.3 s of the push; the
    recovery ends, the path resumes and the run does its task; the tilt is at least a fifth lower
    than without it, and the monitor's support heights say a support was off the ground as it began,
    none at the end."""
    runs = {enabled: pushed("paper_sim2", [60.0, 20.0, -60.0], 20.0, 45.0, 0.3,
                            f"controller.recovery.enabled={str(enabled).lower()}", at=3.0,
                            path=["simulation.hold=1.0"])
            for enabled in (False, True)}
    off, on = runs[False], runs[True]
    assert np.any(off.status == ControllerStatus.TILTED) and not np.any(off.status == ControllerStatus.RECOVERING)
    assert not np.any(on.status == ControllerStatus.TILTED)
    (start, length), = on.recoveries()
    assert 3.0 < start < 3.3 and 0.0 < length < 2.0
    assert not np.any(on.status[on.t > start + length] == ControllerStatus.RECOVERING)
    assert on.done() and off.done() and not on.tipped
    assert np.max(on.tilt) < 0.8 * np.max(off.tilt)
    lifted = on.support_heights > LIFTED_HEIGHT
    assert lifted[np.flatnonzero(on.status == ControllerStatus.RECOVERING)[0]].any() and not lifted[-1].any()
    np.testing.assert_allclose(on.measured_tilt, on.tilt, atol=1e-9)  # no IMU noise: the tilt itself


def test_a_start_short_of_the_declared_pushs_room_is_warned_of_with_both_distances():
    """carry_payload starts with its centre of mass as far inside edge 1 as its static margin says; a
    declared 20 N for 0.3 s needs more there, `push_room` at the start says how much: both named."""
    from stc_drake.errors import UnstableStartWarning
    from stc_drake.planning.pivot import push_room
    from stc_drake.simulation.resolve import resolve
    declared = 'controller.uncertainty.push={"force": 20.0, "duration": 0.3}'
    scenario = load_scenario("carry_payload", overrides=[declared])
    with pytest.warns(UnstableStartWarning) as caught:
        resolved = resolve(scenario)
    robot, q = resolved.robot, resolved.initial_configuration
    context = robot.plant.CreateDefaultContext()
    robot.plant.SetPositions(context, robot.plant_positions(q))
    terms = pivot_terms(robot.plant, context, robot.polygon, robot.trunk_pose(q), robot.end_effector_position(context))
    weight = -robot.plant.CalcTotalMass(context) * robot.plant.gravity_field().gravity_vector()[2]
    room = push_room(20.0, 0.3, terms.levers, terms.inertias, weight, terms.height)
    message = " ".join(str(warning.message) for warning in caught)
    assert (f"starts {1e3 * robot.static_margin(context, q):.1f} mm inside edge 1, short of the {1e3 * room[0]:.1f} mm"
            in message)
