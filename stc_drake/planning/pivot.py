"""The robot pivoting about an edge of its support polygon: its inertia about the edge, the
energy it takes to rise over it, and the most a push of a force for a time can give it.

A robot on its supports that a push turns about edge e is one rigid body hinged on the edge
(its joints held), its tilt θ about it (rad, > 0 tipping further) obeying

    I_e θ̈ = M(t) − G(θ),     G(θ) = W r sin(α − θ),

with I_e its moment of inertia about the edge (kg·m²), W its weight (N), the centre of mass d
inside the edge and h above the ground (m), r = √(d² + h²), α = atan(d/h) the tilt at which
the centre of mass stands over the edge, and M the push's moment about the edge. Rising over
the edge takes the energy

    E_rise = W (r − h).

A push of up to F (N) in any direction at a point ℓ from the edge's line has a moment of at
most F ℓ, whatever the tilt (a turn about the edge keeps ℓ). From standing, the worst push
turns the robot at θ̇ ≥ 0 while it lasts, so that over its duration τ it gives the work
F ℓ θ_τ, θ_τ the tilt reached, and nothing where F ℓ ≤ W d (the robot never leaves its
supports). `push_energy` bounds θ_τ with G's lower bound W (d (1 − θ_b²/2) − h θ) up to a tilt
θ_b, whose pivot is in closed form (a cosh). After the push the energy is kept: the robot
cannot go over the edge while E_push = F ℓ θ_τ < E_rise. `push_room` is the least d for which
that holds, each edge's static room.
"""

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from pydrake.multibody.tree import BodyIndex

BOUND_ITERATIONS = 4  # raises of θ_b to the pivot of its own bound (the θ² term is small: 2 or 3 do)
BOUND_GROWTH = 1e-9  # each raise a hair more, so that the last one holds where it has converged
ROOM_STEPS = 512  # the room is searched on this many distances, rounded up to the next
ROOM_SEARCH = 1.0  # m: the largest room searched; more is reported as inf


@dataclass(frozen=True)
class PivotTerms:
    """The robot about each edge of its polygon at a configuration.

    Attributes:
        inertias: I_e per edge (kg·m²).
        levers: ℓ_e per edge: the end effector's distance from the edge's line (m).
        height: h, the centre of mass's height above the ground (m).
    """

    inertias: np.ndarray
    levers: np.ndarray
    height: float


def pivot_terms(plant, plant_context, polygon, trunk_pose, end_effector, ground_height: float = 0.0) -> PivotTerms:
    """The PivotTerms of the plant's robot at the configuration in `plant_context`.

    Args:
        plant: The planner's MultibodyPlant (every body but the world is the robot's).
        plant_context: Its context at the configuration.
        polygon: The SupportPolygon (trunk frame).
        trunk_pose: The trunk frame's pose in the world (RigidTransform).
        end_effector: The end effector's world position (m).
        ground_height: The ground's z in the world (m).

    Returns:
        The PivotTerms.
    """
    bodies = [BodyIndex(index) for index in range(1, plant.num_bodies())]
    about_origin = plant.CalcSpatialInertia(plant_context, plant.world_frame(), bodies)
    starts = (trunk_pose @ polygon.vertices.T).T
    directions = polygon.unit_edges @ trunk_pose.rotation().matrix().T
    inertias = np.array([direction @ about_origin.Shift(start).CalcRotationalInertia().CopyToFullMatrix3()
                         @ direction for start, direction in zip(starts, directions)])
    offsets = np.asarray(end_effector, dtype=float) - starts
    along = np.sum(offsets * directions, axis=1)
    levers = np.linalg.norm(offsets - along[:, np.newaxis] * directions, axis=1)
    height = float(plant.CalcCenterOfMassPositionInWorld(plant_context)[2] - ground_height)
    return PivotTerms(inertias=inertias, levers=levers, height=height)


def rise_energy(weight, distance, height):
    """E_rise = W (√(d² + h²) − h) (J): the work that lifts the centre of mass over the edge.

    Args:
        weight: W (N).
        distance: d, the centre of mass's distance inside the edge (m); arrays broadcast.
        height: h, its height above the ground (m).
    """
    return weight * (np.hypot(distance, height) - height)


def push_energy(force, duration, lever, inertia, weight, distance, height):
    """The most energy (J) a push of up to `force` (N) for `duration` (s), `lever` (m) from the
    edge, gives the robot of `inertia` (kg·m²) and `weight` (N), its centre of mass `distance`
    inside the edge and `height` above the ground (m), about it (module docstring); inf where it
    can take it over the edge while it lasts. Arrays broadcast.

    Up to a tilt θ_b, G(θ) ≥ W (d_b − h θ) with d_b = d (1 − θ_b²/2) (d cos θ ≥ d (1 − θ²/2),
    h sin θ ≤ h θ), whose pivot from standing is θ(t) = (F ℓ − W d_b)/(W h) (cosh λt − 1),
    λ = √(W h / I_e): where θ(τ) ≤ θ_b for the θ_b it is taken at, θ_τ ≤ θ(τ). θ_b starts at the
    pivot of G's bound at θ = 0 and is raised to the pivot of its own until it holds.
    """
    lever, inertia, distance = np.broadcast_arrays(*(np.asarray(value, dtype=float)
                                                     for value in (lever, inertia, distance)))
    moment = force * lever
    growth = np.cosh(np.sqrt(weight * height / inertia) * duration) - 1.0

    def pivot(bound_tilt):
        return np.maximum(moment - weight * distance * (1.0 - 0.5 * bound_tilt ** 2), 0.0) / (weight * height) * growth

    bound_tilt = pivot(np.zeros_like(distance))
    for _ in range(BOUND_ITERATIONS):
        bound_tilt = pivot(bound_tilt) * (1.0 + BOUND_GROWTH)
    holds = pivot(bound_tilt) <= bound_tilt
    tilt = pivot(bound_tilt)
    safe = holds & (bound_tilt < np.arctan2(distance, height))
    return np.where(tilt == 0.0, 0.0, np.where(safe, moment * tilt, np.inf))


def exact_push_work(force: float, duration: float, lever: float, inertia: float, weight: float, distance: float,
                    height: float, step: float = 1e-5) -> tuple[float, bool]:
    """The hinged robot's exact pivot under the worst push, the reference `push_energy` bounds:
    RK4 of I_e θ̈ = F ℓ − W r sin(α − θ) from standing for `duration` (s), the ground holding
    θ ≥ 0, in steps of `step` (s); the arguments as `push_energy`'s, scalars.

    Returns:
        (the push's work F ℓ θ_τ (J; inf where it went over), whether it went over the edge while
        it lasted).
    """
    radius, over = math.hypot(distance, height), math.atan2(distance, height)
    moment = force * lever

    def acceleration(theta):
        return (moment - weight * radius * math.sin(over - theta)) / inertia

    theta = rate = 0.0
    for _ in range(int(round(duration / step))):
        if theta <= 0.0 and rate <= 0.0 and acceleration(0.0) <= 0.0:
            theta = rate = 0.0  # on the ground
            continue
        k1 = (rate, acceleration(theta))
        k2 = (rate + 0.5 * step * k1[1], acceleration(theta + 0.5 * step * k1[0]))
        k3 = (rate + 0.5 * step * k2[1], acceleration(theta + 0.5 * step * k2[0]))
        k4 = (rate + step * k3[1], acceleration(theta + step * k3[0]))
        theta += step / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        rate += step / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        if theta >= over:
            return math.inf, True
    return moment * theta, False


def exact_room(force: float, duration: float, lever: float, inertia: float, weight: float, height: float,
               step: float = 2e-5, high: float = ROOM_SEARCH, bisections: int = 30) -> float:
    """The least distance (m) from which `exact_push_work`'s pivot stays below E_rise, by bisection
    between 0 and `high`: the exact threshold `push_room` rounds up to."""
    low = 0.0
    for _ in range(bisections):
        middle = 0.5 * (low + high)
        work, over = exact_push_work(force, duration, lever, inertia, weight, middle, height, step)
        low, high = (middle, high) if over or work >= rise_energy(weight, middle, height) else (low, middle)
    return high


def push_room(force, duration, levers: ArrayLike, inertias: ArrayLike, weight, height) -> np.ndarray:
    """Each edge's static room (m): the least distance d of the centre of mass inside the edge at
    which a push of up to `force` (N) for `duration` (s) at `levers` (m) cannot take the robot of
    `inertias` (kg·m²), weight (N) and centre of mass `height` (m) over it (module docstring);
    found on ROOM_STEPS distances up to ROOM_SEARCH and rounded up to the next; inf beyond.

    Returns:
        The room per edge (m).
    """
    levers, inertias = np.asarray(levers, dtype=float), np.asarray(inertias, dtype=float)
    distances = np.linspace(0.0, ROOM_SEARCH, ROOM_STEPS + 1)
    safe = (push_energy(force, duration, levers[:, np.newaxis], inertias[:, np.newaxis], weight,
                        distances[np.newaxis, :], height)
            <= rise_energy(weight, distances[np.newaxis, :], height))
    # The room is the least distance from which every greater one is safe too.
    unsafe_beyond = np.flip(np.logical_or.accumulate(np.flip(~safe, axis=1), axis=1), axis=1)
    room = np.full(levers.shape, np.inf)
    for edge in range(levers.size):
        safe_from = np.flatnonzero(~unsafe_beyond[edge])
        if safe_from.size:
            room[edge] = distances[safe_from[0]]
    return room
