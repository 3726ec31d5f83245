"""Quicker routes to the same dynamics, each checked against the plant when it is built.

Gravity as the base accelerating up at g (v̇_g, one entry per plant velocity: the base's
[ω; v] in the world frame, m/s²), so that one inverse-dynamics call includes it; and copies
of the robot's dynamics in one plant, of the plant with its welded bodies merged where it
has any, for the linearisation's velocity products in one call.
"""

from functools import cached_property

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces

from stc_drake.robots.dynamics_checks import require_same_term
from stc_drake.robots.plant_copies import PlantCopies


def gravity_as_base_acceleration(plant: MultibodyPlant, base_body, no_forces: MultibodyForces) -> np.ndarray | None:
    """v̇_g, the plant's v̇ of the base accelerating up at g, or None where another body floats.

    Where every moving body hangs from the base, every body then accelerates up at g with no
    turn, so M v̇_g = −τ_g, and one inverse-dynamics call of v̇ + v̇_g gives M v̇ + C v − τ_g
    (`RobotModel.inverse_dynamics`). Checked against the plant's own gravity forces at its
    default state (`check_gravity_route`).

    Args:
        plant: The robot's finalized MultibodyPlant.
        base_body: Its floating base body.
        no_forces: MultibodyForces of the plant, all zero.

    Returns:
        v̇_g (one entry per plant velocity), or None.

    Raises:
        RuntimeError: If the plant's inverse dynamics of v̇_g is not −τ_g (`check_gravity_route`).
    """
    if plant.GetFloatingBaseBodies() != {base_body.index()}:
        return None
    vdot = np.zeros(plant.num_velocities())
    start = base_body.floating_velocities_start_in_v() + 3  # a floating body moves at [ω; v]: v, in the world
    vdot[start:start + 3] = -plant.gravity_field().gravity_vector()
    check_gravity_route(plant, vdot, no_forces)
    return vdot


def check_gravity_route(plant: MultibodyPlant, vdot: np.ndarray, no_forces: MultibodyForces) -> None:
    """Checks that the plant's inverse dynamics of `vdot` (at rest, at its default state) is
    −τ_g, its gravity forces negated (`require_same_term`).

    Raises:
        RuntimeError: Naming the entry that differs most and both values, if they differ.
    """
    context = plant.CreateDefaultContext()
    require_same_term("gravity forces negated, −τ_g", -plant.CalcGravityGeneralizedForces(context),
                      plant.CalcInverseDynamics(context, vdot, no_forces),
                      "the inverse dynamics of the base accelerating up at g")


class FastRoutes:
    """The model's copies of its dynamics; its v̇_g is `gravity_as_base_acceleration`'s, kept
    at construction as `_gravity_as_base_acceleration` for `RobotDynamics.inverse_dynamics`.

    One of the classes `RobotModel` is assembled from. It relies on the model's `plant`,
    `merged` (a `MergedPlant`, or None) and `reduced_velocity_count`.
    """

    @cached_property
    def copies(self) -> PlantCopies | None:
        """2 nv copies of the robot's dynamics in one plant (of `merged`, where there is one), for
        the linearisation's products' rate in one call (`PlantCopies`); None where a joint is of a
        kind they cannot copy. Built, and checked against the plant, when first asked for."""
        count = 2 * self.reduced_velocity_count
        if self.merged is None:
            return PlantCopies.of(self.plant, count)
        return PlantCopies.of(self.plant, count, self.merged.plant, self.merged.positions, self.merged.velocities)
