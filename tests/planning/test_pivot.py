"""The robot about an edge of its polygon: the stance a tilt says, the inertia about the edge,
the energy to rise over it and the most a push gives, each against an independent computation."""

import math

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.tree import BodyIndex

from stc_drake.config.planner import RecoveryConfig
from stc_drake.planning.pivot import (
    ROOM_SEARCH,
    ROOM_STEPS,
    exact_push_work,
    exact_room,
    pivot_terms,
    push_energy,
    push_room,
    rise_energy,
)
from stc_drake.planning.recovery import Recovery
from stc_drake.planning.tilt import LIFTED_HEIGHT, stance

GRAVITY = 9.81


def tipped_about(polygon, edge, angle, rate=0.0):
    """The IMU's (φ, ϑ, ω_x, ω_y) of the trunk turned by `angle` (rad) about −ê_edge, turning at `rate`."""
    axis = -polygon.unit_edges[edge]
    rotation = RotationMatrix(AngleAxis(angle, axis))
    angles = RollPitchYaw(rotation)
    omega = rotation.matrix().T @ (rate * axis)  # in the trunk frame
    return np.array([angles.roll_angle(), angles.pitch_angle(), omega[0], omega[1]])


def test_a_tilt_about_each_edge_lifts_the_supports_off_it(robot):
    """Turned by 3° about edge i (its outward fall), the pivot is i, its ends stay lowest and every other
    support rises by its distance from the edge's line times sin 3°; the rate about the pivot is the turn's."""
    polygon = robot.polygon
    for edge in range(polygon.vertex_count):
        found = stance(polygon, tipped_about(polygon, edge, math.radians(3.0), rate=0.4))
        ends = [edge, (edge + 1) % polygon.vertex_count]
        start, direction = polygon.vertices[edge], polygon.unit_edges[edge]
        offsets = polygon.vertices - start
        distances = np.linalg.norm(offsets - np.outer(offsets @ direction, direction), axis=1)
        assert found.pivot == edge
        assert found.tilt == pytest.approx(math.radians(3.0), abs=1e-12)
        np.testing.assert_allclose(found.heights, distances * math.sin(math.radians(3.0)), atol=1e-12)
        assert not found.lifted[ends].any() and found.lifted[np.setdiff1d(range(polygon.vertex_count), ends)].all()
        assert found.rate == pytest.approx(0.4, abs=1e-9)
    level = stance(polygon, np.zeros(4))
    assert level.tilt == 0.0 and not level.lifted.any() and LIFTED_HEIGHT > 0


def test_the_recovery_starts_past_its_tilt_and_ends_only_when_the_robot_is_back():
    """Hysteresis: it starts past tilt_deg, goes on between the two tilts or at a rate, and ends under
    resume_tilt_deg at a rate under resume_rate_deg_s; it never starts without a tilt or when off."""
    recovery = Recovery(RecoveryConfig(enabled=True, tilt_deg=1.0, resume_tilt_deg=0.25, resume_rate_deg_s=2.0))

    def at(tilt_deg, rate_deg_s=0.0):
        return type("Stance", (), {"tilt": math.radians(tilt_deg), "rate": math.radians(rate_deg_s)})()

    assert recovery.recovering(at(1.1), was_recovering=False)
    assert not recovery.recovering(at(0.9), was_recovering=False)
    assert recovery.recovering(at(0.5), was_recovering=True)
    assert recovery.recovering(at(0.2, rate_deg_s=-3.0), was_recovering=True)
    assert not recovery.recovering(at(0.2, rate_deg_s=-1.0), was_recovering=True)
    assert not recovery.recovering(None, was_recovering=True)
    assert not Recovery(RecoveryConfig()).recovering(at(5.0), was_recovering=False)  # off by default
    assert not Recovery(RecoveryConfig(enabled=True), enabled=False).recovering(at(5.0), was_recovering=True)
    # The twist asked for turns a tilt, and a tilt that grows, back: negative, and more so for either.
    assert Recovery.twist(2.0, 0.02, 0.0) < 0 and Recovery.twist(2.0, 0.02, 0.1) < Recovery.twist(2.0, 0.02, 0.0)


def test_the_inertia_about_each_edge_is_the_parallel_axis_sum_of_the_bodies(robot):
    """I_e = Σ_b (ûᵀ I_b,cm û + m_b |r_⊥|²) over every body, the end effector's distance from each
    edge's line and the centre of mass's height, by hand from the plant's bodies, at a random pose."""
    plant, polygon = robot.plant, robot.polygon
    context = plant.CreateDefaultContext()
    q = np.array([0.3, -0.2, 0.7, 0.4, 0.3, -1.1])
    plant.SetPositions(context, robot.plant_positions(q))
    trunk = robot.trunk_pose(q)
    end_effector = robot.end_effector_position(context)
    terms = pivot_terms(plant, context, polygon, trunk, end_effector)
    starts = (trunk @ polygon.vertices.T).T
    directions = polygon.unit_edges @ trunk.rotation().matrix().T
    mass, moment = 0.0, np.zeros(3)
    inertias = np.zeros(polygon.vertex_count)
    for index in range(1, plant.num_bodies()):
        body = plant.get_body(BodyIndex(index))
        inertia = body.CalcSpatialInertiaInBodyFrame(context)
        if inertia.get_mass() == 0.0:
            continue
        pose = plant.EvalBodyPoseInWorld(context, body)
        R = pose.rotation().matrix()
        centre = pose @ inertia.get_com()
        about_centre = R @ inertia.Shift(inertia.get_com()).CalcRotationalInertia().CopyToFullMatrix3() @ R.T
        for edge, (start, direction) in enumerate(zip(starts, directions)):
            offset = centre - start
            perpendicular = offset - (offset @ direction) * direction
            inertias[edge] += direction @ about_centre @ direction + inertia.get_mass() * perpendicular @ perpendicular
        mass += inertia.get_mass()
        moment += inertia.get_mass() * centre
    np.testing.assert_allclose(terms.inertias, inertias, rtol=1e-12)
    offsets = end_effector - starts
    levers = np.linalg.norm(np.cross(offsets, directions), axis=1)
    np.testing.assert_allclose(terms.levers, levers, rtol=1e-12)
    assert terms.height == pytest.approx(moment[2] / mass, rel=1e-12)


@pytest.mark.parametrize("force, duration, lever, distance", [
    (20.0, 0.3, 0.7, 0.06), (15.0, 0.2, 0.6, 0.04), (10.0, 0.1, 0.8, 0.03), (20.0, 0.3, 0.9, 0.09),
    (20.0, 0.1, 0.5, 0.02), (12.0, 0.25, 0.7, 0.05)])
def test_the_push_energy_bounds_the_exact_pivot_of_the_worst_push(force, duration, lever, distance):
    """The closed-form bound is never below the exact pivot's work (nor says safe where the exact
    pivot goes over), and a robot of the bound's room, pushed exactly, never rises over the edge."""
    weight, height, inertia = 18.0 * GRAVITY, 0.32, 3.5
    bound = push_energy(force, duration, lever, inertia, weight, distance, height)
    work, over = exact_push_work(force, duration, lever, inertia, weight, distance, height)
    assert bound >= work * (1 - 1e-6)
    assert not (over and np.isfinite(bound))
    room = push_room(force, duration, [lever], [inertia], weight, height)[0]
    assert np.isfinite(room)
    work, over = exact_push_work(force, duration, lever, inertia, weight, room, height)
    assert not over and work < rise_energy(weight, room, height)


def test_the_room_is_the_least_distance_the_exact_pivot_needs_within_the_bounds_slack():
    """The exact threshold (bisection on the exact pivot) lies at or below the room, and the room
    exceeds it by no more than the bound's small-angle terms and its search step allow."""
    weight, height, inertia, lever = 18.0 * GRAVITY, 0.32, 3.5, 0.7
    for force, duration in ((20.0, 0.3), (15.0, 0.2), (10.0, 0.2)):
        exact = exact_room(force, duration, lever, inertia, weight, height)
        room = push_room(force, duration, [lever], [inertia], weight, height)[0]
        assert exact <= room + 1e-9
        assert room <= 1.1 * exact + ROOM_SEARCH / ROOM_STEPS, (force, duration, exact, room)


def test_no_push_needs_no_room_and_a_push_the_weight_holds_gives_no_energy():
    """F ℓ ≤ W d: the robot never leaves the ground (0 J); no force: room 0."""
    assert push_energy(10.0, 0.3, 0.5, 3.0, 180.0, 0.05, 0.3) == 0.0
    assert push_room(0.0, 0.3, [0.5, 0.6], [3.0, 3.0], 180.0, 0.3).tolist() == [0.0, 0.0]
    assert rise_energy(180.0, 0.05, 0.3) == pytest.approx(180.0 * (math.hypot(0.05, 0.3) - 0.3))
